// Terrell api (internal to the api's readers): the v1 bodies and their pieces read from a parsed
// document (json_document.h) through a Reader (json_reader.h), for the JSON entry points and the
// multipart ones (multipart_request.cpp). Each fills *out and returns the first error.
#pragma once

#include <string>

#include "api/json_reader.h"
#include "api/render_request.h"
#include "api/request_bodies.h"
#include "renderer/core/result.h"

namespace terrell::api {

// The pieces of a render request (render_request_json.cpp).
Status read_observer(Reader& rd, const json& j, const std::string& path, ObserverRequest* o);
Status read_image(Reader& rd, const json& j, const std::string& path, ImageRequest* im);
Status read_render(Reader& rd, const json& j, const std::string& path, RenderOptions* r);

// {"id"} (when allowed) | {"glb_base64"} | {"gltf"}: exactly one.
// With `request` (render and batch bodies), "background" and "motions" may sit beside the
// source, or alone (the built-in scene with them), and are read into it.
Status read_scene(Reader& rd, const json& j, const std::string& path, const JsonLimits& limits,
                  bool allow_id, SceneSpec* spec, RenderRequest* request = nullptr);

// A multipart request part's "scene" may hold only "background" and "motions"; the scene itself
// comes as parts with filenames.
Status forbid_scene(Reader& rd, const json& root, const JsonLimits& limits, RenderRequest* request);

// A render body; without allow_scene (a multipart request part) "scene" may hold only
// "background" (forbid_scene).
Status read_render_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                        RenderBody* out);

// A batch body, the same way (batch_request_json.cpp).
Status read_batch_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                       BatchBody* out);

}  // namespace terrell::api
