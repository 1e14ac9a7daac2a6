// Terrell service: the viewer's files (service/viewer/), built into the program, and the path
// each is served at: the page at / and /viewer, its script and styles at /viewer/<file>.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace terrell::service {

struct ViewerFile {
  const char* name;  // the file's name under service/viewer/
  const char* text;
};

// Every file, in service/CMakeLists.txt's order (the generated viewer_files.cpp).
extern const ViewerFile kViewerFiles[];
extern const std::size_t kViewerFileCount;

struct ViewerAsset {
  const char* content_type;
  std::string_view body;
};

// Whether the path's segments (path_segments.h) lie in the viewer's part of the URL space (/,
// /viewer, /viewer/...): open without a token, whether or not a file is there.
inline bool is_viewer_path(const std::vector<std::string>& segments) {
  return segments.empty() || segments[0] == "viewer";
}

// What the path's segments name: {} and {"viewer"} the page,
// {"viewer", "<file>"} a file; nullptr for anything else.
const ViewerAsset* viewer_asset(const std::vector<std::string>& segments);

}  // namespace terrell::service
