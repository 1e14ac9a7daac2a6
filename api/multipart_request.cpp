// Terrell api: multipart request bodies (see multipart_request.h): the parts sorted into the
// "request" part and the scene's files, the request part read as the JSON body.
#include "api/multipart_request.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "api/body_readers.h"
#include "api/json_document.h"
#include "api/json_reader.h"
#include "renderer/scene/file_names.h"

namespace terrell::api {

namespace {

struct SplitParts {
  const Part* request = nullptr;
  SceneSpec scene;  // builtin when no file parts
};

// Sorts parts into the "request" part and scene files. Structural problems are malformed.
Status split_parts(const std::vector<Part>& parts, bool allow_request, std::size_t max_bytes,
                   bool* malformed, SplitParts* out) {
  std::size_t total = 0;
  std::vector<std::string> mains;
  for (const Part& p : parts) {
    if (allow_request && p.name == "request") {
      if (out->request != nullptr) {
        set_flag(malformed, true);
        return make_error(ErrorCode::invalid_argument, "more than one part named \"request\"",
                          "request");
      }
      out->request = &p;
      continue;
    }
    if (p.filename.empty()) {
      set_flag(malformed, true);
      return make_error(ErrorCode::invalid_argument,
                        "unexpected part \"" + p.name + "\": only " +
                            (allow_request ? std::string("a \"request\" part and ") : "") +
                            "scene files (parts with a filename) are accepted",
                        p.name);
    }
    if (out->scene.files.count(p.filename) != 0) {
      set_flag(malformed, true);
      return make_error(ErrorCode::invalid_argument,
                        "scene file \"" + p.filename + "\" is sent more than once", p.filename);
    }
    total += p.bytes.size();
    if (total > max_bytes) {
      return make_error(ErrorCode::too_large,
                        "the scene files are more than " + std::to_string(max_bytes) + " bytes",
                        "scene");
    }
    if (scene::is_gltf_name(p.filename)) mains.push_back(p.filename);
    out->scene.files[p.filename] = p.bytes;
  }
  if (out->scene.files.empty()) return {};
  if (mains.size() != 1) {
    set_flag(malformed, true);
    return make_error(ErrorCode::invalid_argument,
                      mains.empty() ? std::string("the scene files include no .gltf or .glb file")
                                    : "the scene files include " + std::to_string(mains.size()) +
                                          " .gltf/.glb files (" + mains[0] + ", " + mains[1] +
                                          (mains.size() > 2 ? ", ..." : "") + "); send exactly one",
                      "scene");
  }
  out->scene.kind = SceneSpec::Kind::files;
  out->scene.main_file = mains.front();
  return {};
}

std::string text_of(const Part& p) { return std::string(p.bytes.begin(), p.bytes.end()); }

// scene.background.environment names an uploaded file: its bytes, shared by every request.
void attach_environment(const scene::FileSet& files, std::vector<RenderRequest*> requests) {
  std::shared_ptr<const std::vector<std::uint8_t>> bytes;
  for (RenderRequest* r : requests) {
    BackgroundRequest& bg = r->background;
    if (bg.kind != pipeline::Background::Kind::environment || bg.environment ||
        bg.environment_file.empty()) {
      continue;
    }
    const auto it = files.find(bg.environment_file);
    if (it == files.end()) continue;  // validate() names the missing file
    if (!bytes) bytes = std::make_shared<const std::vector<std::uint8_t>>(it->second);
    bg.environment = bytes;
  }
}

}  // namespace

Result<RenderBody> render_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                          bool* malformed) {
  set_flag(malformed, false);
  SplitParts split;
  if (auto st = split_parts(parts, true, limits.max_scene_bytes, malformed, &split); !st) {
    return st.error();
  }
  RenderBody out;
  if (split.request != nullptr) {
    set_flag(malformed, true);
    auto doc = parse_document(text_of(*split.request), limits.max_depth);
    if (!doc) return doc.error();
    Reader rd;
    if (auto st = read_render_body(rd, *doc, limits, false, &out); !st) {
      set_flag(malformed, rd.malformed);
      return st.error();
    }
    set_flag(malformed, false);
  }
  out.scene = std::move(split.scene);
  attach_environment(out.scene.files, {&out.request});
  return out;
}

Result<BatchBody> batch_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                        bool* malformed) {
  set_flag(malformed, false);
  SplitParts split;
  if (auto st = split_parts(parts, true, limits.max_scene_bytes, malformed, &split); !st) {
    return st.error();
  }
  if (split.request == nullptr) {
    set_flag(malformed, true);
    return make_error(ErrorCode::invalid_argument,
                      "a multipart batch needs a part named \"request\" with the batch JSON",
                      "request");
  }
  set_flag(malformed, true);
  const std::string text = text_of(*split.request);
  auto doc = parse_document(text, limits.max_depth);
  if (!doc) return doc.error();
  Reader rd;
  BatchBody out;
  if (auto st = read_batch_body(rd, *doc, limits, false, &out); !st) {
    set_flag(malformed, rd.malformed);
    return st.error();
  }
  set_flag(malformed, false);
  out.scene = std::move(split.scene);
  std::vector<RenderRequest*> requests;
  for (RenderRequest& r : out.frames) requests.push_back(&r);
  attach_environment(out.scene.files, requests);
  out.source_json = text;
  return out;
}

Result<SceneSpec> scene_from_parts(const std::vector<Part>& parts) {
  SplitParts split;
  if (auto st = split_parts(parts, false, std::numeric_limits<std::size_t>::max(), nullptr, &split);
      !st) {
    return st.error();
  }
  if (split.scene.files.empty()) {
    return make_error(ErrorCode::invalid_argument,
                      "a scene upload needs at least one part with a filename (a .glb, or a .gltf "
                      "and the files it names)",
                      "scene");
  }
  return std::move(split.scene);
}

}  // namespace terrell::api
