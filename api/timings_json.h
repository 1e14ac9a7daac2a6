// Terrell api: reading stage timings back from the JSON that api::timings_json writes (the
// batch frame files and shard timing files keep them on disk).
#pragma once

#include <nlohmann/json.hpp>

#include "renderer/pipeline/renderer.h"

namespace terrell::api {

// Missing members read as 0.
inline pipeline::StageTimings timings_from_json(const nlohmann::json& j) {
  pipeline::StageTimings t;
  t.faces_render = j.value("faces_render", 0.0);
  t.faces_transfer = j.value("faces_transfer", 0.0);
  t.sphere = j.value("sphere", 0.0);
  t.readback = j.value("readback", 0.0);
  t.encode = j.value("encode", 0.0);
  t.total = j.value("total", 0.0);
  return t;
}

}  // namespace terrell::api
