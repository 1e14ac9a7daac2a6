// Terrell api: a render request and its JSON (see render_request_json.h). The typed readers
// walk the parsed document, naming every offending field by its JSON path; the writer is their
// mirror image. Nothing throws out of this file.
#include "api/render_request_json.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "api/body_readers.h"
#include "api/json_document.h"
#include "api/json_reader.h"
#include "renderer/physics/camera.h"

namespace terrell::api {

namespace {

// scene.background: exactly one of {"color": [r, g, b]}, {"environment": "<uploaded file>"},
// {"environment_base64": "..."}, {"stars": {"count"?, "seed"?, "brightness"?}}.
Status read_background(Reader& rd, const json& j, const std::string& path, const JsonLimits& limits,
                       BackgroundRequest* bg) {
  if (auto st = rd.members(j, path, {"color", "environment", "environment_base64", "stars"}); !st) {
    return st;
  }
  if (j.size() != 1) {
    return rd.wrong(path,
                    "must have exactly one of \"color\", \"environment\", "
                    "\"environment_base64\" and \"stars\"");
  }
  using Kind = pipeline::Background::Kind;
  if (j.contains("color")) {
    bg->kind = Kind::color;
    return rd.vector<3>(j["color"], member_path(path, "color"), &bg->color);
  }
  if (j.contains("environment")) {
    bg->kind = Kind::environment;
    const std::string field = member_path(path, "environment");
    if (auto st = rd.string(j["environment"], field, &bg->environment_file); !st) return st;
    if (bg->environment_file.empty()) return Reader::invalid(field, "must name an uploaded file");
    return {};
  }
  if (j.contains("environment_base64")) {
    bg->kind = Kind::environment;
    std::vector<std::uint8_t> bytes;
    if (auto st = read_base64(rd, j["environment_base64"], member_path(path, "environment_base64"),
                              limits.max_scene_bytes, &bytes);
        !st) {
      return st;
    }
    bg->environment = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
    return {};
  }
  bg->kind = Kind::stars;
  const std::string field = member_path(path, "stars");
  const json& stars = j["stars"];
  if (auto st = rd.members(stars, field, {"count", "seed", "brightness"}); !st) return st;
  if (stars.contains("count")) {
    if (auto st = rd.integer(stars["count"], member_path(field, "count"), &bg->star_count); !st) {
      return st;
    }
  }
  if (stars.contains("seed")) {
    int seed = 0;
    if (auto st = rd.integer(stars["seed"], member_path(field, "seed"), &seed); !st) return st;
    if (seed < 0) return Reader::invalid(member_path(field, "seed"), "must be non-negative");
    bg->star_seed = static_cast<std::uint64_t>(seed);
  }
  if (stars.contains("brightness")) {
    if (auto st =
            rd.number(stars["brightness"], member_path(field, "brightness"), &bg->star_brightness);
        !st) {
      return st;
    }
  }
  return {};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The pieces of a request.

Status read_observer(Reader& rd, const json& j, const std::string& path, ObserverRequest* o) {
  if (auto st =
          rd.members(j, path, {"position", "orientation", "look_at", "up", "velocity", "time"});
      !st) {
    return st;
  }
  if (j.contains("time")) {
    const std::string field = member_path(path, "time");
    if (!j["time"].is_number()) return rd.wrong(field, "must be a number (the observer's time)");
    o->time = j["time"].get<double>();
    if (!std::isfinite(o->time)) return Reader::invalid(field, "must be a finite number");
  }
  if (j.contains("position")) {
    glm::dvec3 v(0.0);
    if (auto st = rd.vector<3>(j["position"], member_path(path, "position"), &v); !st) return st;
    o->position = v;
  }
  if (j.contains("orientation")) {
    glm::dvec4 v(0.0);
    if (auto st = rd.vector<4>(j["orientation"], member_path(path, "orientation"), &v); !st) {
      return st;
    }
    o->orientation = v;
  }
  if (j.contains("look_at")) {
    glm::dvec3 v(0.0);
    if (auto st = rd.vector<3>(j["look_at"], member_path(path, "look_at"), &v); !st) return st;
    o->look_at = v;
  }
  if (j.contains("up")) {
    glm::dvec3 v(0.0);
    if (auto st = rd.vector<3>(j["up"], member_path(path, "up"), &v); !st) return st;
    o->up = v;
  }
  if (j.contains("velocity")) {
    if (auto st = rd.vector<3>(j["velocity"], member_path(path, "velocity"), &o->velocity); !st) {
      return st;
    }
  }
  return {};
}

Status read_image(Reader& rd, const json& j, const std::string& path, ImageRequest* im) {
  if (auto st = rd.members(j, path,
                           {"width", "height", "fov_y", "format", "projection", "exposure",
                            "tonemap", "doppler_channel", "png_level", "exr_compression"});
      !st) {
    return st;
  }
  if (j.contains("width")) {
    if (auto st = rd.integer(j["width"], member_path(path, "width"), &im->width); !st) return st;
  }
  if (j.contains("height")) {
    if (auto st = rd.integer(j["height"], member_path(path, "height"), &im->height); !st) return st;
  }
  if (j.contains("fov_y")) {
    double v = 0.0;
    if (auto st = rd.number(j["fov_y"], member_path(path, "fov_y"), &v); !st) return st;
    im->fov_y = v;
  }
  if (j.contains("format")) {
    const std::string field = member_path(path, "format");
    std::string name;
    if (auto st = rd.string(j["format"], field, &name); !st) return st;
    auto format = parse_format(name);
    if (!format) return Reader::invalid(field, "must be \"png\" or \"exr\" (got \"" + name + "\")");
    im->format = *format;
  }
  if (j.contains("projection")) {
    const std::string field = member_path(path, "projection");
    std::string name;
    if (auto st = rd.string(j["projection"], field, &name); !st) return st;
    auto projection = physics::parse_projection(name);
    if (!projection) {
      return Reader::invalid(
          field, "must be \"perspective\", \"equirect\" or \"fisheye\" (got \"" + name + "\")");
    }
    im->projection = *projection;
    // An equirect image is 2:1: a given width alone sets the height.
    if (im->projection == physics::Projection::equirect && !j.contains("height")) {
      im->height = j.contains("width") ? std::max(1, im->width / 2) : 512;
      if (!j.contains("width")) im->width = 1024;
    }
  }
  if (j.contains("exposure")) {
    if (auto st = rd.number(j["exposure"], member_path(path, "exposure"), &im->exposure); !st) {
      return st;
    }
  }
  if (j.contains("tonemap")) {
    const std::string field = member_path(path, "tonemap");
    std::string name;
    if (auto st = rd.string(j["tonemap"], field, &name); !st) return st;
    auto tonemap = pipeline::parse_tonemap(name);
    if (!tonemap) {
      return Reader::invalid(field,
                             "must be \"clamp\", \"reinhard\" or \"aces\" (got \"" + name + "\")");
    }
    im->tonemap = *tonemap;
  }
  if (j.contains("doppler_channel")) {
    if (auto st = rd.boolean(j["doppler_channel"], member_path(path, "doppler_channel"),
                             &im->doppler_channel);
        !st) {
      return st;
    }
  }
  if (j.contains("png_level")) {
    if (auto st = rd.integer(j["png_level"], member_path(path, "png_level"), &im->png_level); !st)
      return st;
  }
  if (j.contains("exr_compression")) {
    if (auto st = rd.string(j["exr_compression"], member_path(path, "exr_compression"),
                            &im->exr_compression);
        !st) {
      return st;
    }
  }
  return {};
}

Status read_render(Reader& rd, const json& j, const std::string& path, RenderOptions* r) {
  if (auto st = rd.members(j, path,
                           {"method", "face_size", "tessellation", "effects", "illuminant_k",
                            "polygon_subdivision", "sky_reuse"});
      !st) {
    return st;
  }
  if (j.contains("method")) {
    const std::string field = member_path(path, "method");
    std::string name;
    if (auto st = rd.string(j["method"], field, &name); !st) return st;
    auto method = pipeline::parse_method(name);
    if (!method) {
      return Reader::invalid(field,
                             "must be \"sphere\", \"cubemap\", \"exact\", \"polygon\" or "
                             "\"plain\" (got \"" +
                                 name + "\")");
    }
    r->method = *method;
  }
  if (j.contains("face_size")) {
    if (auto st = rd.integer(j["face_size"], member_path(path, "face_size"), &r->face_size); !st) {
      return st;
    }
  }
  if (j.contains("tessellation")) {
    if (auto st =
            rd.integer(j["tessellation"], member_path(path, "tessellation"), &r->tessellation);
        !st) {
      return st;
    }
  }
  if (j.contains("effects")) {
    const std::string field = member_path(path, "effects");
    const json& e = j["effects"];
    if (auto st = rd.members(e, field, {"doppler", "searchlight"}); !st) return st;
    if (e.contains("doppler")) {
      if (auto st = rd.boolean(e["doppler"], member_path(field, "doppler"), &r->effects.doppler);
          !st) {
        return st;
      }
    }
    if (e.contains("searchlight")) {
      if (auto st = rd.boolean(e["searchlight"], member_path(field, "searchlight"),
                               &r->effects.searchlight);
          !st) {
        return st;
      }
    }
  }
  if (j.contains("sky_reuse")) {
    if (auto st = rd.boolean(j["sky_reuse"], member_path(path, "sky_reuse"), &r->sky_reuse); !st) {
      return st;
    }
  }
  if (j.contains("polygon_subdivision")) {
    if (auto st = rd.integer(j["polygon_subdivision"], member_path(path, "polygon_subdivision"),
                             &r->polygon_subdivision);
        !st) {
      return st;
    }
  }
  if (j.contains("illuminant_k")) {
    if (auto st = rd.number(j["illuminant_k"], member_path(path, "illuminant_k"), &r->illuminant_k);
        !st) {
      return st;
    }
  }
  return {};
}

// scene.motions: [{"node": name or index, "velocity": [ux, uy, uz]}, ...].
Status read_motions(Reader& rd, const json& j, const std::string& path,
                    std::vector<MotionRequest>* out) {
  if (!j.is_array()) return rd.wrong(path, "must be an array of {\"node\", \"velocity\"}");
  if (j.size() > kMaxMotions) {
    return make_error(ErrorCode::limit_exceeded,
                      path + " has " + std::to_string(j.size()) + " entries; at most " +
                          std::to_string(kMaxMotions) + " are allowed",
                      path);
  }
  out->clear();
  for (std::size_t k = 0; k < j.size(); ++k) {
    const std::string item = path + "[" + std::to_string(k) + "]";
    if (auto st = rd.members(j[k], item, {"node", "velocity"}); !st) return st;
    if (!j[k].contains("node")) return rd.wrong(item + ".node", "is required");
    if (!j[k].contains("velocity")) return rd.wrong(item + ".velocity", "is required");
    MotionRequest m;
    const json& node = j[k]["node"];
    if (node.is_string()) {
      m.node = node.get<std::string>();
      if (m.node.empty()) return Reader::invalid(item + ".node", "must not be empty");
    } else {
      if (auto st = rd.integer(node, item + ".node", &m.node_index); !st) return st;
      if (m.node_index < 0) return Reader::invalid(item + ".node", "must be >= 0");
    }
    if (auto st = rd.vector<3>(j[k]["velocity"], item + ".velocity", &m.velocity); !st) return st;
    out->push_back(std::move(m));
  }
  return {};
}

Status read_scene(Reader& rd, const json& j, const std::string& path, const JsonLimits& limits,
                  bool allow_id, SceneSpec* spec, RenderRequest* request) {
  if (request != nullptr) {
    if (auto st = rd.members(j, path, {"id", "glb_base64", "gltf", "background", "motions"}); !st)
      return st;
    const bool background = j.contains("background"), motions = j.contains("motions");
    if (background) {
      if (auto st = read_background(rd, j["background"], member_path(path, "background"), limits,
                                    &request->background);
          !st) {
        return st;
      }
    }
    if (motions) {
      if (auto st = read_motions(rd, j["motions"], member_path(path, "motions"), &request->motions);
          !st) {
        return st;
      }
    }
    if (j.size() == (background ? 1u : 0u) + (motions ? 1u : 0u) && j.size() > 0) return {};
  } else if (allow_id) {
    if (auto st = rd.members(j, path, {"id", "glb_base64", "gltf"}); !st) return st;
  } else {
    if (auto st = rd.members(j, path, {"glb_base64", "gltf"}); !st) return st;
  }
  const int given = (j.contains("id") ? 1 : 0) + (j.contains("glb_base64") ? 1 : 0) +
                    (j.contains("gltf") ? 1 : 0);
  const char* forms =
      allow_id ? "\"id\", \"glb_base64\" or \"gltf\"" : "\"glb_base64\" or \"gltf\"";
  if (given != 1) {
    return rd.wrong(path, std::string("must have exactly one of ") + forms +
                              (given == 0 ? "" : " (got " + std::to_string(given) + ")"));
  }
  if (j.contains("id")) {
    const std::string field = member_path(path, "id");
    std::string id;
    if (auto st = rd.string(j["id"], field, &id); !st) return st;
    // Any other string is looked up (and not found: 404) by the scene store.
    if (id.empty())
      return Reader::invalid(field, "must be a scene id as returned by POST /v1/scenes");
    spec->kind = SceneSpec::Kind::id;
    spec->id = std::move(id);
    return {};
  }
  if (j.contains("glb_base64")) {
    std::vector<std::uint8_t> bytes;
    if (auto st = read_base64(rd, j["glb_base64"], member_path(path, "glb_base64"),
                              limits.max_scene_bytes, &bytes);
        !st) {
      return st;
    }
    if (bytes.empty()) return Reader::invalid(member_path(path, "glb_base64"), "is empty: no GLB");
    spec->kind = SceneSpec::Kind::files;
    spec->files.clear();
    spec->files["scene.glb"] = std::move(bytes);
    spec->main_file = "scene.glb";
    return {};
  }
  const std::string field = member_path(path, "gltf");
  const json& gltf = j["gltf"];
  if (!gltf.is_object()) return rd.wrong(field, "must be a glTF JSON object");
  std::string text;
  try {
    text = gltf.dump();
  } catch (const std::exception& e) {
    return rd.wrong(field, strip_exception_id(e.what()));
  }
  if (text.size() > limits.max_scene_bytes) {
    return make_error(ErrorCode::too_large,
                      field + " is " + std::to_string(text.size()) + " bytes; at most " +
                          std::to_string(limits.max_scene_bytes) + " bytes are allowed",
                      field);
  }
  spec->kind = SceneSpec::Kind::files;
  spec->files.clear();
  spec->files["scene.gltf"] = std::vector<std::uint8_t>(text.begin(), text.end());
  spec->main_file = "scene.gltf";
  return {};
}

Status forbid_scene(Reader& rd, const json& root, const JsonLimits& limits,
                    RenderRequest* request) {
  if (!root.is_object() || !root.contains("scene")) return {};
  const json& j = root["scene"];
  if (auto st = rd.object(j, "scene"); !st) return st;
  for (const auto& item : j.items()) {
    if (item.key() != "background" && item.key() != "motions") {
      return rd.wrong("scene." + item.key(),
                      "is not allowed in a multipart request part: send the scene's files as "
                      "parts with filenames (\"scene\" may hold only \"background\" and "
                      "\"motions\")");
    }
  }
  if (j.empty()) {
    return rd.wrong("scene",
                    "in a multipart request part may hold only \"background\" and \"motions\"; "
                    "send the scene's files as parts with filenames");
  }
  if (j.contains("motions")) {
    if (auto st = read_motions(rd, j["motions"], "scene.motions", &request->motions); !st) {
      return st;
    }
  }
  if (!j.contains("background")) return {};
  return read_background(rd, j["background"], "scene.background", limits, &request->background);
}

Status read_render_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                        RenderBody* out) {
  if (!allow_scene) {
    if (auto st = forbid_scene(rd, root, limits, &out->request); !st) return st;
  }
  if (!root.is_object()) return rd.wrong("", "the request body must be a JSON object");
  if (auto st = rd.members(root, "", {"scene", "observer", "image", "render"}); !st) return st;
  if (allow_scene && root.contains("scene")) {
    if (auto st = read_scene(rd, root["scene"], "scene", limits, true, &out->scene, &out->request);
        !st) {
      return st;
    }
  }
  if (root.contains("observer")) {
    if (auto st = read_observer(rd, root["observer"], "observer", &out->request.observer); !st) {
      return st;
    }
  }
  if (root.contains("image")) {
    if (auto st = read_image(rd, root["image"], "image", &out->request.image); !st) return st;
  }
  if (root.contains("render")) {
    if (auto st = read_render(rd, root["render"], "render", &out->request.render); !st) return st;
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// The bodies.

Result<RenderBody> parse_render_json(const std::string& body, const JsonLimits& limits,
                                     bool* malformed) {
  set_flag(malformed, true);
  auto doc = parse_document(body, limits.max_depth);
  if (!doc) return doc.error();
  return read_render_json(*doc, limits, malformed);
}

Result<RenderBody> read_render_json(const json& doc, const JsonLimits& limits, bool* malformed) {
  set_flag(malformed, true);
  Reader rd;
  RenderBody out;
  if (auto st = read_render_body(rd, doc, limits, true, &out); !st) {
    set_flag(malformed, rd.malformed);
    return st.error();
  }
  set_flag(malformed, false);
  return out;
}

Result<SceneSpec> parse_scene_json(const std::string& body, const JsonLimits& limits,
                                   bool* malformed) {
  set_flag(malformed, true);
  auto doc = parse_document(body, limits.max_depth);
  if (!doc) return doc.error();
  Reader rd;
  SceneSpec out;
  Status st = (*doc).is_object() ? read_scene(rd, *doc, "", limits, false, &out)
                                 : Status(rd.wrong("", "the scene body must be a JSON object"));
  if (!st) {
    set_flag(malformed, rd.malformed);
    return st.error();
  }
  set_flag(malformed, false);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The writer: what the readers above read, member for member.

namespace {

using ojson = nlohmann::ordered_json;  // members in a readable order

ojson vec_json(const glm::dvec3& v) { return ojson::array({v.x, v.y, v.z}); }
ojson vec_json(const glm::dvec4& v) { return ojson::array({v.x, v.y, v.z, v.w}); }

ojson observer_json(const ObserverRequest& o) {
  ojson j = ojson::object();
  if (o.position) j["position"] = vec_json(*o.position);
  if (o.orientation) j["orientation"] = vec_json(*o.orientation);
  if (o.look_at) j["look_at"] = vec_json(*o.look_at);
  if (o.up) j["up"] = vec_json(*o.up);
  j["velocity"] = vec_json(o.velocity);
  j["time"] = o.time;
  return j;
}

ojson image_json(const ImageRequest& im) {
  ojson j = ojson::object();
  j["width"] = im.width;
  j["height"] = im.height;
  if (im.fov_y) j["fov_y"] = *im.fov_y;
  j["format"] = to_string(im.format);
  j["projection"] = physics::to_string(im.projection);
  j["exposure"] = im.exposure;
  j["tonemap"] = pipeline::to_string(im.tonemap);
  j["doppler_channel"] = im.doppler_channel;
  j["png_level"] = im.png_level;
  j["exr_compression"] = im.exr_compression;
  return j;
}

ojson render_json(const RenderOptions& r) {
  ojson effects = ojson::object();
  effects["doppler"] = r.effects.doppler;
  effects["searchlight"] = r.effects.searchlight;
  ojson j = ojson::object();
  j["method"] = pipeline::to_string(r.method);
  j["face_size"] = r.face_size;
  j["tessellation"] = r.tessellation;
  j["effects"] = std::move(effects);
  j["illuminant_k"] = r.illuminant_k;
  j["polygon_subdivision"] = r.polygon_subdivision;
  j["sky_reuse"] = r.sky_reuse;
  return j;
}

// scene.background; nothing for the scene's own sky.
std::optional<ojson> background_json(const BackgroundRequest& bg) {
  using Kind = pipeline::Background::Kind;
  ojson j = ojson::object();
  switch (bg.kind) {
    case Kind::scene: return std::nullopt;
    case Kind::color: j["color"] = vec_json(bg.color); break;
    case Kind::environment:
      if (!bg.environment_file.empty() || !bg.environment) {
        j["environment"] = bg.environment_file;
      } else {
        j["environment_base64"] = encode_base64(*bg.environment);
      }
      break;
    case Kind::stars: {
      ojson stars = ojson::object();
      stars["count"] = bg.star_count;
      stars["seed"] = bg.star_seed;
      stars["brightness"] = bg.star_brightness;
      j["stars"] = std::move(stars);
      break;
    }
  }
  return j;
}

}  // namespace

ojson to_json_value(const RenderRequest& request) {
  ojson j = ojson::object();
  ojson scene = ojson::object();
  if (auto background = background_json(request.background)) {
    scene["background"] = std::move(*background);
  }
  if (!request.motions.empty()) {
    ojson motions = ojson::array();
    for (const MotionRequest& m : request.motions) {
      ojson item = ojson::object();
      if (m.node_index >= 0)
        item["node"] = m.node_index;
      else
        item["node"] = m.node;
      item["velocity"] = vec_json(m.velocity);
      motions.push_back(std::move(item));
    }
    scene["motions"] = std::move(motions);
  }
  if (!scene.empty()) j["scene"] = std::move(scene);
  j["observer"] = observer_json(request.observer);
  j["image"] = image_json(request.image);
  j["render"] = render_json(request.render);
  return j;
}

std::string to_json(const RenderRequest& request) {
  // A string that is not UTF-8 (none that the readers return) is written with U+FFFD rather than
  // throwing.
  return to_json_value(request).dump(-1, ' ', false, ojson::error_handler_t::replace);
}

}  // namespace terrell::api
