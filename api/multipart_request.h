// Terrell api: multipart/form-data request bodies (render, batch, scene upload) from their parts
// (multipart.h). Errors: see request_bodies.h.
#pragma once

#include <vector>

#include "api/multipart.h"
#include "api/request_bodies.h"
#include "renderer/core/result.h"

namespace terrell::api {

// multipart bodies: a part named "request" holds the JSON without "scene"; every part with a
// filename is a scene file (a .glb, or a .gltf and the files it names). For render and batch.
Result<RenderBody> render_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                          bool* malformed);
Result<BatchBody> batch_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                        bool* malformed);
Result<SceneSpec> scene_from_parts(const std::vector<Part>& parts);

}  // namespace terrell::api
