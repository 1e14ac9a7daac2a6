// Terrell api: per-stage timings as JSON values, the one mapping every answer, batch file and
// shard timing file uses: an object of milliseconds, keys in the paper's order.
#pragma once

#include <nlohmann/json.hpp>

#include "renderer/pipeline/frame.h"

namespace terrell::api {

inline nlohmann::ordered_json timings_to_json(const pipeline::StageTimings& t) {
  nlohmann::ordered_json j;
  j["faces_render"] = t.faces_render;
  j["faces_transfer"] = t.faces_transfer;
  j["sphere"] = t.sphere;
  j["readback"] = t.readback;
  j["encode"] = t.encode;
  j["total"] = t.total;
  return j;
}

// Missing members read as 0.
template <class Json>
pipeline::StageTimings timings_from_json(const Json& j) {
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
