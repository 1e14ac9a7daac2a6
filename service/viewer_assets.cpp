// Terrell service: the viewer's files by path (see viewer_assets.h).
#include "service/viewer_assets.h"

#include <string>
#include <utility>

namespace terrell::service {

namespace {

const char* content_type_of(std::string_view name) {
  const auto ends = [&](std::string_view ext) {
    return name.size() >= ext.size() && name.substr(name.size() - ext.size()) == ext;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

struct Assets {
  std::vector<std::pair<std::string, ViewerAsset>> files;
  const ViewerAsset* page = nullptr;
  Assets() {
    files.reserve(kViewerFileCount);
    for (std::size_t i = 0; i < kViewerFileCount; ++i) {
      const ViewerFile& f = kViewerFiles[i];
      files.emplace_back(f.name, ViewerAsset{content_type_of(f.name), f.text});
    }
    for (const auto& [name, asset] : files) {
      if (name == "index.html") page = &asset;
    }
  }
};

const Assets& assets() {
  static const Assets a;
  return a;
}

}  // namespace

const ViewerAsset* viewer_asset(const std::vector<std::string>& segments) {
  const Assets& a = assets();
  if (segments.empty() || (segments.size() == 1 && segments[0] == "viewer")) return a.page;
  if (segments.size() != 2 || segments[0] != "viewer") return nullptr;
  for (const auto& [name, asset] : a.files) {
    if (name == segments[1]) return &asset;
  }
  return nullptr;
}

}  // namespace terrell::service
