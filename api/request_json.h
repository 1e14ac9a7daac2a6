// Terrell api: the v1 JSON bodies (render, scene upload, batch) and multipart/form-data, parsed
// into typed requests. Errors are Result errors whose Error::field is the JSON path of the
// offending field ("observer.velocity[1]"). *malformed is set to true when the body is not
// JSON at all, is nested too deep, has duplicate keys, or a field has the wrong JSON type or an
// unknown name (HTTP 400); it stays false for values of the right type that we cannot honour
// (|beta| >= 1, a zero image: 422 after validate()). Parsing does not run validate(): callers
// do, with their configured limits.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "api/render_request.h"
#include "renderer/core/result.h"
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

// POST /v1/render with Content-Type application/json.
// {"scene": {"id"} | {"glb_base64"} | {"gltf": {...}}, "observer": {...}, "image": {...},
//  "render": {...}}; every member optional; unknown members are errors.
Result<RenderBody> parse_render_json(const std::string& body, const JsonLimits& limits,
                                     bool* malformed);

// POST /v1/scenes with application/json: {"glb_base64": "..."} or {"gltf": {...}}.
Result<SceneSpec> parse_scene_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed);

// POST /v1/batches with application/json: {"scene": ..., "frames": [{"observer", "image"?,
// "render"?}, ...]} or {"scene": ..., "image"?, "render"?, "path": {"keyframes": [{"position",
// "orientation" | "look_at" (+ "up"), "velocity"}, ...], "frames": N}}. A path interpolates
// position linearly, orientation by slerp and velocity by rapidity (see batch_path.h).
Result<BatchBody> parse_batch_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed);

// One part of a multipart/form-data body.
struct Part {
  std::string name;          // Content-Disposition name
  std::string filename;      // Content-Disposition filename (may be empty)
  std::string content_type;  // the part's Content-Type (may be empty)
  std::vector<std::uint8_t> bytes;
};

// Parses multipart/form-data given the Content-Type header value (which carries the boundary).
// Bounded: at most `max_parts` parts; malformed framing is an error.
Result<std::vector<Part>> parse_multipart(const std::string& content_type, const std::string& body,
                                          std::size_t max_parts = 1000);

// multipart bodies: a part named "request" holds the JSON without "scene"; every part with a
// filename is a scene file (a .glb, or a .gltf and the files it names). For render and batch.
Result<RenderBody> render_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                          bool* malformed);
Result<BatchBody> batch_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                        bool* malformed);
Result<SceneSpec> scene_from_parts(const std::vector<Part>& parts);

// Standard base64 (RFC 4648 alphabet "A-Za-z0-9+/"): decoding accepts the text with or without
// its '=' padding and rejects anything else (whitespace, the URL-safe alphabet, stray padding,
// non-zero trailing bits). Used for "glb_base64" and the JSON render response's "image_base64".
Result<std::vector<std::uint8_t>> decode_base64(const std::string& text);
std::string encode_base64(const std::vector<std::uint8_t>& bytes);

}  // namespace terrell::api
