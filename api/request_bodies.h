// Terrell api: the v1 request bodies (render, scene upload, batch) as their readers return them,
// and the limits on reading them. The readers: render_request_json.h (render, scene upload),
// batch_request_json.h (batch) and multipart_request.h (their multipart/form-data forms).
//
// Their errors are Result errors whose Error::field is the JSON path of the offending field
// ("observer.velocity[1]"). *malformed is set to true when the body is not JSON at all, is nested
// too deep, has duplicate keys, or a field has the wrong JSON type or an unknown name (HTTP 400);
// it stays false for values of the right type that we cannot honour (|beta| >= 1, a zero image:
// 422 after validate()). Parsing does not run validate(): callers do, with their configured
// limits.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "api/render_request.h"
#include "renderer/scene/loader.h"

namespace terrell::api {

// Where a request's scene comes from.
struct SceneSpec {
  enum class Kind { builtin, id, files };
  Kind kind = Kind::builtin;  // absent "scene": the built-in box room
  std::string id;             // Kind::id: "sha256:..." from POST /v1/scenes
  scene::FileSet files;       // Kind::files: the glTF/GLB and what it names
  std::string main_file;      // Kind::files: key of the .gltf/.glb in files
};

struct RenderBody {
  SceneSpec scene;
  RenderRequest request;
};

// One frame of a batch: an observer and, optionally, its own image settings.
struct BatchBody {
  SceneSpec scene;
  std::vector<RenderRequest> frames;  // expanded (a path is turned into frames)
  std::string source_json;            // the body as received, kept with the batch on disk
};

struct JsonLimits {
  std::size_t max_depth = 64;                // nesting of arrays/objects
  std::size_t max_frames = 10000;            // frames per batch (listed or from a path)
  std::size_t max_scene_bytes = 256u << 20;  // decoded glb_base64 / inline gltf
};

}  // namespace terrell::api
