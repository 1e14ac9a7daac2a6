// Terrell service: a batch's spec.json (see batch_spec.h).
#include "service/batch_spec.h"

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <utility>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "api/render_request_json.h"
#include "service/batch_folder.h"

namespace terrell::service {

namespace {

using json = nlohmann::json;           // read
using ojson = nlohmann::ordered_json;  // written (keys in a readable order)

constexpr int kSpecVersion = 2;

// Version 1 wrote a frame in its own layout: "background" beside the request's sections, and
// the effects as members of "render". Moved into the api's layout, it reads the same.
json frame_from_v1(json f) {
  if (f.contains("render")) {
    json& render = f["render"];
    json effects = json::object();
    for (const char* name : {"doppler", "searchlight"}) {
      if (!render.contains(name)) continue;
      effects[name] = render[name];
      render.erase(name);
    }
    if (!effects.empty()) render["effects"] = std::move(effects);
  }
  if (f.contains("background")) {
    json background = std::move(f["background"]);
    f.erase("background");
    if (!background.empty()) f["scene"] = json{{"background", std::move(background)}};
  }
  return f;
}

// One frame of the spec, read by the api's reader.
api::RenderRequest frame_from_json(const json& f, std::size_t n) {
  bool malformed = false;
  auto body = api::read_render_json(f, api::JsonLimits{}, &malformed);
  if (!body) {
    throw std::runtime_error("frame " + std::to_string(n) + ": " + body.error().message);
  }
  const api::BackgroundRequest& bg = body->request.background;
  if (bg.kind == pipeline::Background::Kind::environment &&
      (bg.environment || bg.environment_file != kEnvironmentFile)) {
    throw std::runtime_error("unknown environment file in spec");
  }
  return std::move(body->request);
}

}  // namespace

std::string make_spec(const std::string& id, const api::BatchBody& body,
                      const api::SceneSpec& scene, const std::string& owner) {
  ojson scene_json = {{"kind", "builtin"}};
  if (scene.kind == api::SceneSpec::Kind::files) {
    ojson files = ojson::array();
    for (const auto& entry : scene.files) files.push_back(entry.first);
    scene_json = {{"kind", "files"}, {"main_file", scene.main_file}, {"files", files}};
    if (body.scene.kind == api::SceneSpec::Kind::id) scene_json["source_id"] = body.scene.id;
  }
  ojson frames = ojson::array();
  for (api::RenderRequest r : body.frames) {
    if (r.background.kind == pipeline::Background::Kind::environment) {
      // The image's bytes are stored once per batch (kEnvironmentFile).
      r.background.environment_file = kEnvironmentFile;
      r.background.environment.reset();
    }
    frames.push_back(api::to_json_value(r));
  }
  ojson spec = {{"version", kSpecVersion},   {"id", id},
                {"created_at_ns", now_ns()}, {"frames_total", body.frames.size()},
                {"scene", scene_json},       {"frames", frames}};
  if (!owner.empty()) spec["owner"] = owner;
  // A timed path's proper times: reported with the frames, not part of a render request.
  if (!body.frames.empty() && body.frames.front().observer.proper_time) {
    ojson taus = ojson::array();
    for (const api::RenderRequest& r : body.frames)
      taus.push_back(r.observer.proper_time.value_or(0.0));
    spec["proper_times"] = std::move(taus);
  }
  return spec.dump();
}

BatchSpec read_spec(const std::string& text, const std::string& id) {
  const json spec = json::parse(text);
  const int version = spec.at("version").get<int>();
  if (version != kSpecVersion && version != 1) {
    throw std::runtime_error("unknown spec version " + spec.at("version").dump());
  }
  if (spec.at("id").get<std::string>() != id) throw std::runtime_error("spec names another id");
  BatchSpec out;
  out.created_at_ns = spec.at("created_at_ns").get<std::int64_t>();
  out.owner = spec.value("owner", std::string());
  const json& scene = spec.at("scene");
  const std::string kind = scene.at("kind").get<std::string>();
  if (kind == "files") {
    out.scene_builtin = false;
    out.scene_main_file = scene.at("main_file").get<std::string>();
    for (const auto& f : scene.at("files")) {
      std::string key = f.get<std::string>();
      if (!safe_key(key)) throw std::runtime_error("unsafe scene file name in spec");
      out.scene_files.push_back(std::move(key));
    }
  } else if (kind != "builtin") {
    throw std::runtime_error("unknown scene kind '" + kind + "'");
  }
  const json& frames = spec.at("frames");
  if (!frames.is_array() || frames.empty()) throw std::runtime_error("no frames");
  if (frames.size() != spec.at("frames_total").get<std::size_t>()) {
    throw std::runtime_error("frames_total does not match the frames");
  }
  out.requests.reserve(frames.size());
  for (std::size_t n = 0; n < frames.size(); ++n) {
    out.requests.push_back(frame_from_json(version == 1 ? frame_from_v1(frames[n]) : frames[n], n));
  }
  if (spec.contains("proper_times")) {
    const json& taus = spec.at("proper_times");
    if (!taus.is_array() || taus.size() != frames.size()) {
      throw std::runtime_error("proper_times does not match the frames");
    }
    for (std::size_t n = 0; n < frames.size(); ++n) {
      out.requests[n].observer.proper_time = taus[n].get<double>();
    }
  }
  return out;
}

std::optional<std::string> non_finite_field(const api::RenderRequest& r) {
  auto bad3 = [](const glm::dvec3& v) {
    return !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z);
  };
  if (r.observer.position && bad3(*r.observer.position)) return "observer.position";
  if (r.observer.orientation) {
    const glm::dvec4& q = *r.observer.orientation;
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
      return "observer.orientation";
    }
  }
  if (r.observer.look_at && bad3(*r.observer.look_at)) return "observer.look_at";
  if (r.observer.up && bad3(*r.observer.up)) return "observer.up";
  if (bad3(r.observer.velocity)) return "observer.velocity";
  if (r.image.fov_y && !std::isfinite(*r.image.fov_y)) return "image.fov_y";
  return std::nullopt;
}

}  // namespace terrell::service
