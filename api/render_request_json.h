// Terrell api: a render request and its JSON, both ways. POST /v1/render's body read into a
// typed request (and POST /v1/scenes' body, which is a render body's "scene" member alone), and
// a RenderRequest written as the body a client would post. Errors: see request_json.h.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "api/render_request.h"
#include "api/request_bodies.h"
#include "renderer/core/result.h"

namespace terrell::api {

// POST /v1/render with Content-Type application/json.
// {"scene": {"id"} | {"glb_base64"} | {"gltf": {...}}, "observer": {...}, "image": {...},
//  "render": {...}}; every member optional; unknown members are errors.
Result<RenderBody> parse_render_json(const std::string& body, const JsonLimits& limits,
                                     bool* malformed);
// The same body already parsed, as one member of a larger document (a batch's spec.json).
Result<RenderBody> read_render_json(const nlohmann::json& body, const JsonLimits& limits,
                                    bool* malformed);

// POST /v1/scenes with application/json: {"glb_base64": "..."} or {"gltf": {...}}.
Result<SceneSpec> parse_scene_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed);

// The body a client would post to /v1/render for `request` (compact JSON, members in a readable
// order), which parse_render_json reads back to an equal request. Every member is written,
// defaults included, but the background: it goes to "scene": {"background": ...}, and is left
// out for the scene's own sky; an environment is written by its file name when it has one (the
// multipart upload's part), else as "environment_base64". What JSON cannot carry does not come
// back: non-finite numbers (written as null) and star seeds above 2^31 - 1 (read as 32-bit
// integers).
std::string to_json(const RenderRequest& request);
// The same as a JSON value, to be part of a larger document.
nlohmann::ordered_json to_json_value(const RenderRequest& request);

}  // namespace terrell::api
