// Terrell api: the v1 JSON bodies (render, scene upload, batch), their multipart forms and base64
// (see request_json.h). The body is parsed through a SAX handler that builds the document while
// rejecting duplicate keys and nesting deeper than the limit; the typed readers below then walk
// it, naming every offending field by its JSON path. Nothing throws out of this file.
#include "api/request_json.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "api/batch_path.h"
#include "renderer/physics/camera.h"
#include "renderer/physics/relativity.h"

namespace terrell::api {

namespace {

using json = nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Parsing: a DOM builder with duplicate-key and depth checks.

std::string member_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

// nlohmann's messages start with "[json.exception.parse_error.101] "; the rest is the useful part.
std::string strip_exception_id(const std::string& what) {
  if (!what.empty() && what.front() == '[') {
    const auto close = what.find("] ");
    if (close != std::string::npos) return what.substr(close + 2);
  }
  return what;
}

class DomBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit DomBuilder(std::size_t max_depth) : max_depth_(max_depth) {}

  bool null() override { return put(json(nullptr)); }
  bool boolean(bool val) override { return put(json(val)); }
  bool number_integer(number_integer_t val) override { return put(json(val)); }
  bool number_unsigned(number_unsigned_t val) override { return put(json(val)); }
  bool number_float(number_float_t val, const string_t& /*text*/) override {
    return put(json(val));
  }
  bool string(string_t& val) override { return put(json(std::move(val))); }
  bool binary(binary_t& /*val*/) override {
    return fail("binary values are not JSON", current_path());
  }
  bool start_object(std::size_t /*elements*/) override { return open(json::object()); }
  bool key(string_t& val) override {
    Frame& top = stack_.back();
    if (top.node->contains(val)) {
      return fail("duplicate key '" + val + "'", member_path(top.path, val));
    }
    top.key = std::move(val);
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t /*elements*/) override { return open(json::array()); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t /*position*/, const std::string& /*last_token*/,
                   const nlohmann::json::exception& ex) override {
    if (!failed_) fail("body is not valid JSON: " + strip_exception_id(ex.what()), {});
    return false;
  }

  bool failed() const { return failed_; }
  const Error& error() const { return error_; }
  json& root() { return root_; }

 private:
  struct Frame {
    json* node;
    std::string path;  // of this container
    std::string key;   // objects: the key whose value comes next
  };

  std::string current_path() const {
    if (stack_.empty()) return {};
    const Frame& top = stack_.back();
    return top.node->is_array() ? index_path(top.path, top.node->size())
                                : member_path(top.path, top.key);
  }

  // Inserts a value at the current position; returns where it went.
  json* insert(json value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Frame& top = stack_.back();
    if (top.node->is_array()) {
      top.node->push_back(std::move(value));
      return &top.node->back();
    }
    json& slot = (*top.node)[top.key];
    slot = std::move(value);
    return &slot;
  }

  bool put(json value) {
    insert(std::move(value));
    return true;
  }

  bool open(json container) {
    const std::string path = current_path();
    if (stack_.size() >= max_depth_) {
      return fail("nested deeper than " + std::to_string(max_depth_) + " levels", path);
    }
    json* node = insert(std::move(container));
    stack_.push_back(Frame{node, path, {}});
    return true;
  }

  bool close() {
    if (!stack_.empty()) stack_.pop_back();
    return true;
  }

  bool fail(std::string message, std::string path) {
    failed_ = true;
    error_ = make_error(ErrorCode::invalid_argument, std::move(message), std::move(path));
    return false;
  }

  std::size_t max_depth_;
  json root_;
  std::vector<Frame> stack_;
  bool failed_ = false;
  Error error_;
};

// Parses `text` into a document; every failure is a malformed body.
Result<json> parse_document(const std::string& text, std::size_t max_depth) {
  // nlohmann's lexer takes a NUL byte for the end of input, so "{}\0garbage" would parse as
  // "{}". JSON allows no raw NUL anywhere (in strings it must be escaped as \u0000).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    return make_error(ErrorCode::invalid_argument,
                      "body is not valid JSON: a NUL byte at offset " + std::to_string(nul));
  }
  DomBuilder builder(max_depth == 0 ? 1 : max_depth);
  bool ok = false;
  try {
    ok = json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::invalid_argument,
                      std::string("body is not valid JSON: ") + strip_exception_id(e.what()));
  }
  if (builder.failed()) return builder.error();
  if (!ok) return make_error(ErrorCode::invalid_argument, "body is not valid JSON");
  return std::move(builder.root());
}

// ---------------------------------------------------------------------------------------------
// Typed readers. A reader that fails sets malformed when the JSON has the wrong shape.

class Reader {
 public:
  bool malformed = false;

  // Wrong JSON type, unknown member, missing required member: HTTP 400.
  Error wrong(const std::string& path, const std::string& message) {
    malformed = true;
    return make_error(ErrorCode::invalid_argument, label(path) + message, path);
  }
  // The right type but a value we cannot honour: HTTP 422.
  static Error invalid(const std::string& path, const std::string& message) {
    return make_error(ErrorCode::invalid_argument, label(path) + message, path);
  }

  Status object(const json& j, const std::string& path) {
    if (!j.is_object()) return wrong(path, "must be an object (got " + type_of(j) + ")");
    return {};
  }

  Status members(const json& j, const std::string& path,
                 std::initializer_list<const char*> allowed) {
    if (auto st = object(j, path); !st) return st;
    for (const auto& item : j.items()) {
      bool known = false;
      for (const char* name : allowed) known = known || item.key() == name;
      if (!known) {
        return wrong(member_path(path, item.key()),
                     "is not a known member" + std::string(path.empty() ? "" : " of ") + path);
      }
    }
    return {};
  }

  Status number(const json& j, const std::string& path, double* out) {
    if (!j.is_number()) return wrong(path, "must be a number (got " + type_of(j) + ")");
    *out = j.get<double>();
    if (!std::isfinite(*out)) return wrong(path, "must be a finite number");
    return {};
  }

  Status integer(const json& j, const std::string& path, int* out) {
    constexpr auto kMax = std::numeric_limits<int>::max();
    constexpr auto kMin = std::numeric_limits<int>::min();
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(kMax)) return too_big(j, path);
      *out = static_cast<int>(v);
      return {};
    }
    if (j.is_number_integer()) {
      const auto v = j.get<std::int64_t>();
      if (v > kMax || v < kMin) return too_big(j, path);
      *out = static_cast<int>(v);
      return {};
    }
    if (j.is_number_float()) {
      const double v = j.get<double>();
      if (!std::isfinite(v) || v != std::floor(v)) {
        return wrong(path, "must be an integer (got " + j.dump() + ")");
      }
      if (v > static_cast<double>(kMax) || v < static_cast<double>(kMin)) return too_big(j, path);
      *out = static_cast<int>(v);
      return {};
    }
    return wrong(path, "must be an integer (got " + type_of(j) + ")");
  }

  Status boolean(const json& j, const std::string& path, bool* out) {
    if (!j.is_boolean()) return wrong(path, "must be true or false (got " + type_of(j) + ")");
    *out = j.get<bool>();
    return {};
  }

  Status string(const json& j, const std::string& path, std::string* out) {
    if (!j.is_string()) return wrong(path, "must be a string (got " + type_of(j) + ")");
    *out = j.get<std::string>();
    return {};
  }

  template <int N>
  Status vector(const json& j, const std::string& path, glm::vec<N, double>* out) {
    if (!j.is_array() || j.size() != static_cast<std::size_t>(N)) {
      return wrong(path, "must be an array of " + std::to_string(N) + " numbers (got " +
                             (j.is_array() ? std::to_string(j.size()) + " elements" : type_of(j)) +
                             ")");
    }
    for (int i = 0; i < N; ++i) {
      const auto index = static_cast<std::size_t>(i);
      if (auto st = number(j[index], index_path(path, index), &(*out)[i]); !st) return st;
    }
    return {};
  }

 private:
  static std::string label(const std::string& path) { return path.empty() ? "" : path + " "; }

  static std::string type_of(const json& j) {
    if (j.is_number()) return "a number";
    if (j.is_array()) return "an array";
    if (j.is_object()) return "an object";
    if (j.is_null()) return "null";
    return std::string("a ") + j.type_name();
  }

  Error too_big(const json& j, const std::string& path) {
    return wrong(path, "does not fit in a 32-bit integer (got " + j.dump() + ")");
  }
};

// ---------------------------------------------------------------------------------------------
// The pieces of a request.

Status read_observer(Reader& rd, const json& j, const std::string& path, ObserverRequest* o) {
  if (auto st = rd.members(j, path, {"position", "orientation", "look_at", "up", "velocity"});
      !st) {
    return st;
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
                            "polygon_subdivision"});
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

std::size_t base64_decoded_size(const std::string& text);
Status read_base64(Reader& rd, const json& value, const std::string& field, std::size_t max_bytes,
                   std::vector<std::uint8_t>* out);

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

// What decode_base64(text) gives for valid text, without decoding.
std::size_t base64_decoded_size(const std::string& text) {
  std::size_t n = text.size();
  for (int i = 0; i < 2 && n > 0 && text[n - 1] == '='; ++i) --n;
  return n / 4 * 3 + (n % 4 == 0 ? 0 : n % 4 - 1);
}

// A base64 string member decoded into *out, at most max_bytes (413 beyond, checked before
// decoding); not a string or not base64: malformed.
Status read_base64(Reader& rd, const json& value, const std::string& field, std::size_t max_bytes,
                   std::vector<std::uint8_t>* out) {
  if (!value.is_string()) return rd.wrong(field, "must be a base64 string");
  const auto& text = value.get_ref<const std::string&>();
  if (base64_decoded_size(text) > max_bytes) {
    return make_error(ErrorCode::too_large,
                      field + " decodes to more than " + std::to_string(max_bytes) + " bytes",
                      field);
  }
  auto bytes = decode_base64(text);
  if (!bytes) return rd.wrong(field, bytes.error().message);
  if (bytes->size() > max_bytes) {
    return make_error(ErrorCode::too_large,
                      field + " decodes to " + std::to_string(bytes->size()) + " bytes; at most " +
                          std::to_string(max_bytes) + " bytes are allowed",
                      field);
  }
  *out = std::move(*bytes);
  return {};
}

// {"id"} (when allowed) | {"glb_base64"} | {"gltf"}: exactly one.
// With `background` (render and batch bodies), "background" may sit beside the source, or
// alone (the built-in scene with that background).
Status read_scene(Reader& rd, const json& j, const std::string& path, const JsonLimits& limits,
                  bool allow_id, SceneSpec* spec, BackgroundRequest* background = nullptr) {
  if (background != nullptr) {
    if (auto st = rd.members(j, path, {"id", "glb_base64", "gltf", "background"}); !st) return st;
    if (j.contains("background")) {
      if (auto st = read_background(rd, j["background"], member_path(path, "background"), limits,
                                    background);
          !st) {
        return st;
      }
      if (j.size() == 1) return {};
    }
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

// A multipart request part's "scene" may hold only "background"; the scene itself comes as
// parts with filenames.
Status forbid_scene(Reader& rd, const json& root, const JsonLimits& limits,
                    BackgroundRequest* background) {
  if (!root.is_object() || !root.contains("scene")) return {};
  const json& j = root["scene"];
  if (auto st = rd.object(j, "scene"); !st) return st;
  for (const auto& item : j.items()) {
    if (item.key() != "background") {
      return rd.wrong("scene." + item.key(),
                      "is not allowed in a multipart request part: send the scene's files as "
                      "parts with filenames (\"scene\" may hold only \"background\")");
    }
  }
  if (!j.contains("background")) {
    return rd.wrong("scene",
                    "in a multipart request part may hold only \"background\"; send the scene's "
                    "files as parts with filenames");
  }
  return read_background(rd, j["background"], "scene.background", limits, background);
}

Status read_render_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                        RenderBody* out) {
  if (!allow_scene) {
    if (auto st = forbid_scene(rd, root, limits, &out->request.background); !st) return st;
  }
  if (!root.is_object()) return rd.wrong("", "the request body must be a JSON object");
  if (auto st = rd.members(root, "", {"scene", "observer", "image", "render"}); !st) return st;
  if (allow_scene && root.contains("scene")) {
    if (auto st = read_scene(rd, root["scene"], "scene", limits, true, &out->scene,
                             &out->request.background);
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

// One keyframe of a path: position, orientation | look_at (+ up), velocity.
Status read_keyframe(Reader& rd, const json& j, const std::string& path, Keyframe* key) {
  if (auto st = rd.members(j, path, {"position", "orientation", "look_at", "up", "velocity"});
      !st) {
    return st;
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

Status read_batch_body(Reader& rd, const json& root, const JsonLimits& limits, bool allow_scene,
                       BatchBody* out) {
  // Shared settings; a listed frame's own "image"/"render" members override them.
  RenderRequest shared;
  if (!allow_scene) {
    if (auto st = forbid_scene(rd, root, limits, &shared.background); !st) return st;
  }
  if (!root.is_object()) return rd.wrong("", "the batch body must be a JSON object");
  if (auto st = rd.members(root, "", {"scene", "image", "render", "frames", "path"}); !st)
    return st;
  if (allow_scene && root.contains("scene")) {
    if (auto st =
            read_scene(rd, root["scene"], "scene", limits, true, &out->scene, &shared.background);
        !st) {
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
  if (auto st = rd.members(p, "path", {"keyframes", "frames"}); !st) return st;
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
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    if (auto st = read_keyframe(rd, keyframes[i], index_path("path.keyframes", i), &keys[i]); !st) {
      return st;
    }
  }
  const std::vector<Keyframe> samples = sample_path(keys, count);
  out->frames.reserve(samples.size());
  for (const Keyframe& k : samples) {
    RenderRequest r = shared;
    r.observer.position = k.position;
    r.observer.orientation = physics::quat_to_xyzw(k.orientation);
    r.observer.velocity = k.velocity;
    out->frames.push_back(std::move(r));
  }
  return {};
}

void set_flag(bool* malformed, bool value) {
  if (malformed != nullptr) *malformed = value;
}

// ---------------------------------------------------------------------------------------------
// Multipart parts -> bodies.

bool ends_with_ci(const std::string& s, const char* suffix) {
  const std::string suf(suffix);
  if (s.size() < suf.size()) return false;
  for (std::size_t i = 0; i < suf.size(); ++i) {
    char c = s[s.size() - suf.size() + i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != suf[i]) return false;
  }
  return true;
}

bool is_main_file(const std::string& name) {
  return ends_with_ci(name, ".gltf") || ends_with_ci(name, ".glb");
}

struct SplitParts {
  const Part* request = nullptr;
  SceneSpec scene;  // builtin when no file parts
};

// Sorts parts into the "request" part and scene files. Structural problems are malformed.
Status split_parts(const std::vector<Part>& parts, bool allow_request, std::size_t max_bytes,
                   bool* malformed, SplitParts* out) {
  std::size_t total = 0;
  std::vector<std::string> mains;
  for (const Part& p : parts) {
    if (allow_request && p.name == "request") {
      if (out->request != nullptr) {
        set_flag(malformed, true);
        return make_error(ErrorCode::invalid_argument, "more than one part named \"request\"",
                          "request");
      }
      out->request = &p;
      continue;
    }
    if (p.filename.empty()) {
      set_flag(malformed, true);
      return make_error(ErrorCode::invalid_argument,
                        "unexpected part \"" + p.name + "\": only " +
                            (allow_request ? std::string("a \"request\" part and ") : "") +
                            "scene files (parts with a filename) are accepted",
                        p.name);
    }
    if (out->scene.files.count(p.filename) != 0) {
      set_flag(malformed, true);
      return make_error(ErrorCode::invalid_argument,
                        "scene file \"" + p.filename + "\" is sent more than once", p.filename);
    }
    total += p.bytes.size();
    if (total > max_bytes) {
      return make_error(ErrorCode::too_large,
                        "the scene files are more than " + std::to_string(max_bytes) + " bytes",
                        "scene");
    }
    if (is_main_file(p.filename)) mains.push_back(p.filename);
    out->scene.files[p.filename] = p.bytes;
  }
  if (out->scene.files.empty()) return {};
  if (mains.size() != 1) {
    set_flag(malformed, true);
    return make_error(ErrorCode::invalid_argument,
                      mains.empty() ? std::string("the scene files include no .gltf or .glb file")
                                    : "the scene files include " + std::to_string(mains.size()) +
                                          " .gltf/.glb files (" + mains[0] + ", " + mains[1] +
                                          (mains.size() > 2 ? ", ..." : "") + "); send exactly one",
                      "scene");
  }
  out->scene.kind = SceneSpec::Kind::files;
  out->scene.main_file = mains.front();
  return {};
}

std::string text_of(const Part& p) { return std::string(p.bytes.begin(), p.bytes.end()); }

// scene.background.environment names an uploaded file: its bytes, shared by every request.
void attach_environment(const scene::FileSet& files, std::vector<RenderRequest*> requests) {
  std::shared_ptr<const std::vector<std::uint8_t>> bytes;
  for (RenderRequest* r : requests) {
    BackgroundRequest& bg = r->background;
    if (bg.kind != pipeline::Background::Kind::environment || bg.environment ||
        bg.environment_file.empty()) {
      continue;
    }
    const auto it = files.find(bg.environment_file);
    if (it == files.end()) continue;  // validate() names the missing file
    if (!bytes) bytes = std::make_shared<const std::vector<std::uint8_t>>(it->second);
    bg.environment = bytes;
  }
}

}  // namespace

// -------------------------------------------------------------------------------------------------

Result<RenderBody> parse_render_json(const std::string& body, const JsonLimits& limits,
                                     bool* malformed) {
  set_flag(malformed, true);
  auto doc = parse_document(body, limits.max_depth);
  if (!doc) return doc.error();
  Reader rd;
  RenderBody out;
  if (auto st = read_render_body(rd, *doc, limits, true, &out); !st) {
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

Result<RenderBody> render_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                          bool* malformed) {
  set_flag(malformed, false);
  SplitParts split;
  if (auto st = split_parts(parts, true, limits.max_scene_bytes, malformed, &split); !st) {
    return st.error();
  }
  RenderBody out;
  if (split.request != nullptr) {
    set_flag(malformed, true);
    auto doc = parse_document(text_of(*split.request), limits.max_depth);
    if (!doc) return doc.error();
    Reader rd;
    if (auto st = read_render_body(rd, *doc, limits, false, &out); !st) {
      set_flag(malformed, rd.malformed);
      return st.error();
    }
    set_flag(malformed, false);
  }
  out.scene = std::move(split.scene);
  attach_environment(out.scene.files, {&out.request});
  return out;
}

Result<BatchBody> batch_body_from_parts(const std::vector<Part>& parts, const JsonLimits& limits,
                                        bool* malformed) {
  set_flag(malformed, false);
  SplitParts split;
  if (auto st = split_parts(parts, true, limits.max_scene_bytes, malformed, &split); !st) {
    return st.error();
  }
  if (split.request == nullptr) {
    set_flag(malformed, true);
    return make_error(ErrorCode::invalid_argument,
                      "a multipart batch needs a part named \"request\" with the batch JSON",
                      "request");
  }
  set_flag(malformed, true);
  const std::string text = text_of(*split.request);
  auto doc = parse_document(text, limits.max_depth);
  if (!doc) return doc.error();
  Reader rd;
  BatchBody out;
  if (auto st = read_batch_body(rd, *doc, limits, false, &out); !st) {
    set_flag(malformed, rd.malformed);
    return st.error();
  }
  set_flag(malformed, false);
  out.scene = std::move(split.scene);
  std::vector<RenderRequest*> requests;
  for (RenderRequest& r : out.frames) requests.push_back(&r);
  attach_environment(out.scene.files, requests);
  out.source_json = text;
  return out;
}

Result<SceneSpec> scene_from_parts(const std::vector<Part>& parts) {
  SplitParts split;
  if (auto st = split_parts(parts, false, std::numeric_limits<std::size_t>::max(), nullptr, &split);
      !st) {
    return st.error();
  }
  if (split.scene.files.empty()) {
    return make_error(ErrorCode::invalid_argument,
                      "a scene upload needs at least one part with a filename (a .glb, or a .gltf "
                      "and the files it names)",
                      "scene");
  }
  return std::move(split.scene);
}

// -------------------------------------------------------------------------------------------------
// Base64.

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int sextet(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

}  // namespace

Result<std::vector<std::uint8_t>> decode_base64(const std::string& text) {
  std::size_t n = text.size();
  // Padding: only at the end, only to a multiple of four, at most two characters.
  std::size_t pad = 0;
  while (pad < n && text[n - 1 - pad] == '=') ++pad;
  if (pad > 0) {
    if (pad > 2 || n % 4 != 0) {
      return make_error(ErrorCode::invalid_argument, "invalid base64: misplaced '=' padding");
    }
    n -= pad;
  }
  if (n % 4 == 1) {
    return make_error(ErrorCode::invalid_argument,
                      "invalid base64: truncated (length " + std::to_string(text.size()) + ")");
  }
  if (pad > 0 && (n % 4) + pad != 4) {
    return make_error(ErrorCode::invalid_argument, "invalid base64: wrong amount of '=' padding");
  }
  std::vector<std::uint8_t> out;
  out.reserve(n / 4 * 3 + 2);
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int v = sextet(text[i]);
    if (v < 0) {
      return make_error(ErrorCode::invalid_argument,
                        "invalid base64: unexpected character at offset " + std::to_string(i));
    }
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFFu));
    }
  }
  if ((acc & ((1u << bits) - 1u)) != 0) {
    return make_error(ErrorCode::invalid_argument, "invalid base64: non-zero bits after the end");
  }
  return out;
}

std::string encode_base64(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) |
                            std::uint32_t{bytes[i + 2]};
    out.push_back(kAlphabet[(v >> 18) & 63u]);
    out.push_back(kAlphabet[(v >> 12) & 63u]);
    out.push_back(kAlphabet[(v >> 6) & 63u]);
    out.push_back(kAlphabet[v & 63u]);
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    if (rest == 2) v |= std::uint32_t{bytes[i + 1]} << 8;
    out.push_back(kAlphabet[(v >> 18) & 63u]);
    out.push_back(kAlphabet[(v >> 12) & 63u]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63u] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace terrell::api
