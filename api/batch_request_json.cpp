// Terrell api: the batch body (see batch_request_json.h): listed frames, or a path whose
// keyframes are sampled into frames (batch_path.h).
#include "api/batch_request_json.h"

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "api/batch_path.h"
#include "api/body_readers.h"
#include "api/json_document.h"
#include "api/json_reader.h"
#include "renderer/physics/camera.h"
#include "renderer/physics/relativity.h"

namespace terrell::api {

namespace {

// One keyframe of a path: position, orientation | look_at (+ up), velocity.
Status read_keyframe(Reader& rd, const json& j, const std::string& path, Keyframe* key,
                     bool* timed) {
  if (auto st =
          rd.members(j, path, {"position", "orientation", "look_at", "up", "velocity", "time"});
      !st) {
    return st;
  }
  *timed = j.contains("time");
  if (*timed) {
    const std::string field = member_path(path, "time");
    if (auto st = rd.number(j["time"], field, &key->time); !st) return st;
    if (!(std::abs(key->time) <= kMaxTime)) {
      return Reader::invalid(field, "must be within +-1e9 m of light travel");
    }
  }
  if (!j.contains("position")) return rd.wrong(member_path(path, "position"), "is required");
  if (auto st = rd.vector<3>(j["position"], member_path(path, "position"), &key->position); !st) {
    return st;
  }
  if (j.contains("velocity")) {
    const std::string field = member_path(path, "velocity");
    if (auto st = rd.vector<3>(j["velocity"], field, &key->velocity); !st) return st;
    if (auto st = physics::validate_velocity(key->velocity, field.c_str()); !st) return st;
  }
  const bool has_q = j.contains("orientation");
  const bool has_look = j.contains("look_at");
  if (has_q == has_look) {
    return rd.wrong(path, "needs exactly one of \"orientation\" and \"look_at\"");
  }
  if (j.contains("up") && !has_look) {
    return rd.wrong(member_path(path, "up"), "needs \"look_at\"");
  }
  if (has_q) {
    const std::string field = member_path(path, "orientation");
    glm::dvec4 q(0.0);
    if (auto st = rd.vector<4>(j["orientation"], field, &q); !st) return st;
    const double length = glm::length(q);
    if (std::abs(length - 1.0) > 1e-3) {
      return Reader::invalid(
          field, "must be a unit quaternion [x, y, z, w] (length " + std::to_string(length) + ")");
    }
    key->orientation = glm::normalize(physics::quat_from_xyzw(q));
    return {};
  }
  glm::dvec3 target(0.0);
  glm::dvec3 up(0.0, 1.0, 0.0);
  if (auto st = rd.vector<3>(j["look_at"], member_path(path, "look_at"), &target); !st) return st;
  if (j.contains("up")) {
    if (auto st = rd.vector<3>(j["up"], member_path(path, "up"), &up); !st) return st;
  }
  auto q = physics::look_at_orientation(key->position, target, up);
  if (!q) {
    Error e = q.error();
    e.field = member_path(path, e.field == "observer.up" ? "up" : "look_at");
    e.message = path + ": " + e.message;
    return e;
  }
  key->orientation = *q;
  return {};
}

}  // namespace

Status read_batch_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                       BatchBody* out) {
  // Shared settings; a listed frame's own "image"/"render" members override them.
  RenderRequest shared;
  if (!allow_scene) {
    if (auto st = forbid_scene(rd, root, limits, &shared); !st) return st;
  }
  if (!root.is_object()) return rd.wrong("", "the batch body must be a JSON object");
  if (auto st = rd.members(root, "", {"scene", "image", "render", "frames", "path"}); !st)
    return st;
  if (allow_scene && root.contains("scene")) {
    if (auto st = read_scene(rd, root["scene"], "scene", limits, true, &out->scene, &shared); !st) {
      return st;
    }
  }
  if (root.contains("image")) {
    if (auto st = read_image(rd, root["image"], "image", &shared.image); !st) return st;
  }
  if (root.contains("render")) {
    if (auto st = read_render(rd, root["render"], "render", &shared.render); !st) return st;
  }
  const bool has_frames = root.contains("frames");
  const bool has_path = root.contains("path");
  if (has_frames == has_path) {
    return rd.wrong(has_frames ? "path" : "",
                    "a batch needs exactly one of \"frames\" and \"path\"");
  }

  out->frames.clear();
  if (has_frames) {
    const json& frames = root["frames"];
    if (!frames.is_array()) return rd.wrong("frames", "must be an array of frames");
    if (frames.empty()) return Reader::invalid("frames", "must list at least one frame");
    if (frames.size() > limits.max_frames) {
      return make_error(ErrorCode::limit_exceeded,
                        "frames lists " + std::to_string(frames.size()) + " frames; at most " +
                            std::to_string(limits.max_frames) + " are allowed",
                        "frames");
    }
    out->frames.reserve(frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string path = index_path("frames", i);
      const json& f = frames[i];
      if (auto st = rd.members(f, path, {"observer", "image", "render"}); !st) return st;
      RenderRequest r = shared;
      if (f.contains("observer")) {
        if (auto st = read_observer(rd, f["observer"], member_path(path, "observer"), &r.observer);
            !st) {
          return st;
        }
      }
      if (f.contains("image")) {
        if (auto st = read_image(rd, f["image"], member_path(path, "image"), &r.image); !st) {
          return st;
        }
      }
      if (f.contains("render")) {
        if (auto st = read_render(rd, f["render"], member_path(path, "render"), &r.render); !st) {
          return st;
        }
      }
      out->frames.push_back(std::move(r));
    }
    return {};
  }

  const json& p = root["path"];
  if (auto st = rd.members(p, "path", {"keyframes", "frames", "spacing"}); !st) return st;
  if (!p.contains("keyframes")) return rd.wrong("path.keyframes", "is required");
  if (!p.contains("frames")) return rd.wrong("path.frames", "is required");
  int count = 0;
  if (auto st = rd.integer(p["frames"], "path.frames", &count); !st) return st;
  if (count < 1) {
    return Reader::invalid("path.frames", "must be at least 1 (got " + std::to_string(count) + ")");
  }
  if (static_cast<std::size_t>(count) > limits.max_frames) {
    return make_error(ErrorCode::limit_exceeded,
                      "path.frames asks for " + std::to_string(count) + " frames; at most " +
                          std::to_string(limits.max_frames) + " are allowed",
                      "path.frames");
  }
  const json& keyframes = p["keyframes"];
  if (!keyframes.is_array()) return rd.wrong("path.keyframes", "must be an array of keyframes");
  if (keyframes.empty())
    return Reader::invalid("path.keyframes", "must list at least one keyframe");
  if (keyframes.size() > limits.max_frames) {
    return make_error(ErrorCode::limit_exceeded,
                      "path.keyframes lists " + std::to_string(keyframes.size()) +
                          " keyframes; at most " + std::to_string(limits.max_frames) +
                          " are allowed",
                      "path.keyframes");
  }
  std::vector<Keyframe> keys(keyframes.size());
  std::size_t timed_keys = 0;
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const std::string field = index_path("path.keyframes", i);
    bool timed = false;
    if (auto st = read_keyframe(rd, keyframes[i], field, &keys[i], &timed); !st) return st;
    timed_keys += timed ? 1 : 0;
    if (timed_keys != (timed ? i + 1 : 0)) {
      return Reader::invalid(member_path(field, "time"),
                             "every keyframe needs a time, or none does");
    }
    if (timed && i > 0 && !(keys[i].time > keys[i - 1].time)) {
      return Reader::invalid(member_path(field, "time"),
                             "must be later than the keyframe before it");
    }
  }
  const bool timed = timed_keys > 0;
  PathSpacing spacing = PathSpacing::time;
  if (p.contains("spacing")) {
    std::string text;
    if (auto st = rd.string(p["spacing"], "path.spacing", &text); !st) return st;
    if (text == "proper_time") {
      spacing = PathSpacing::proper_time;
    } else if (text != "time") {
      return Reader::invalid("path.spacing", "must be \"time\" or \"proper_time\"");
    }
    if (spacing == PathSpacing::proper_time && !timed) {
      return Reader::invalid("path.spacing", "\"proper_time\" needs keyframes with times");
    }
  }
  const std::vector<Keyframe> samples = sample_path(keys, count, timed, spacing);
  out->frames.reserve(samples.size());
  for (const Keyframe& k : samples) {
    RenderRequest r = shared;
    r.observer.position = k.position;
    r.observer.orientation = physics::quat_to_xyzw(k.orientation);
    r.observer.velocity = k.velocity;
    r.observer.time = k.time;
    if (timed) r.observer.proper_time = k.proper_time;
    out->frames.push_back(std::move(r));
  }
  return {};
}

Result<BatchBody> parse_batch_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed) {
  set_flag(malformed, true);
  auto doc = parse_document(body, limits.max_depth);
  if (!doc) return doc.error();
  Reader rd;
  BatchBody out;
  if (auto st = read_batch_body(rd, *doc, limits, true, &out); !st) {
    set_flag(malformed, rd.malformed);
    return st.error();
  }
  out.source_json = body;
  set_flag(malformed, false);
  return out;
}

}  // namespace terrell::api
