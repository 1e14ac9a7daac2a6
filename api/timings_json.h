// Terrell api: per-stage timings and tile counts as JSON values, the one mapping every answer,
// batch file and shard timing file uses: an object of milliseconds, keys in the paper's order;
// the tiles as {sky_cache, rendered, reused}.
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

inline nlohmann::ordered_json tiles_to_json(const pipeline::TileCounts& t) {
  nlohmann::ordered_json j;
  j["sky_cache"] = t.sky_cache;
  j["rendered"] = t.rendered;
  j["reused"] = t.reused;
  return j;
}

// Missing members read as 0 (false).
template <class Json>
pipeline::TileCounts tiles_from_json(const Json& j) {
  pipeline::TileCounts t;
  t.sky_cache = j.value("sky_cache", false);
  t.rendered = j.value("rendered", 0LL);
  t.reused = j.value("reused", 0LL);
  return t;
}

}  // namespace terrell::api
