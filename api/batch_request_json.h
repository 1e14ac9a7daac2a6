// Terrell api: POST /v1/batches' JSON body read into its frames. Errors: see request_json.h.
#pragma once

#include <string>

#include "api/request_bodies.h"
#include "renderer/core/result.h"

namespace terrell::api {

// POST /v1/batches with application/json: {"scene": ..., "frames": [{"observer", "image"?,
// "render"?}, ...]} or {"scene": ..., "image"?, "render"?, "path": {"keyframes": [{"position",
// "orientation" | "look_at" (+ "up"), "velocity"}, ...], "frames": N}}. A path interpolates
// position linearly, orientation by slerp and velocity by rapidity (see batch_path.h).
Result<BatchBody> parse_batch_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed);

}  // namespace terrell::api
