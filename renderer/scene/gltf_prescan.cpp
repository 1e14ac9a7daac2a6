// Terrell scene loader: the JSON pre-scan (see gltf_prescan.h).

#include "renderer/scene/gltf_prescan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

// Extensions whose absence would change the result; all others in extensionsUsed are ignored.
constexpr std::array<std::string_view, 5> kSupportedExtensions = {
    "KHR_lights_punctual", "KHR_materials_unlit", "KHR_texture_transform",
    "KHR_materials_emissive_strength", "TERRELL_motion"};

constexpr std::uint64_t kMaxJsonUint = std::uint64_t{1} << 53;  // exact in a double
constexpr std::int64_t kMaxIndex = std::numeric_limits<int>::max();

bool is_supported_extension(const std::string& name) {
  return std::find(kSupportedExtensions.begin(), kSupportedExtensions.end(), name) !=
         kSupportedExtensions.end();
}

// Finds the JSON path at a parse error; nlohmann reports only a byte offset. Used for numbers
// that overflow a double (1e309 in a node's matrix), which nlohmann refuses while parsing, so
// that the error can name the field as every later check does.
class PathAtParseError final : public nlohmann::json_sax<json> {
 public:
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool key(string_t& k) override {
    frames_.back().key = k;
    return true;
  }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t, const std::string& token,
                   const nlohmann::detail::exception& e) override {
    overflow_ = e.id == 406;  // out_of_range.406: number overflow
    token_ = token.substr(0, 64);
    return false;
  }

  bool overflow() const { return overflow_; }
  const std::string& token() const { return token_; }
  std::string path() const {
    std::string out;
    for (const Frame& f : frames_) {
      if (f.array) {
        out += "[" + std::to_string(f.count) + "]";
      } else if (!f.key.empty()) {
        out += (out.empty() ? "" : ".") + f.key;
      }
    }
    return out;
  }

 private:
  struct Frame {
    bool array = false;
    std::size_t count = 0;  // elements of an array completed so far: the index being parsed
    std::string key;        // the member of an object being parsed
  };
  bool value() {
    if (!frames_.empty()) ++frames_.back().count;
    return true;
  }
  bool open(bool array) {
    // No glTF nests this deep; stopping early keeps a hostile "[[[[..." from costing memory.
    if (frames_.size() >= 256) return false;
    frames_.push_back({array, 0, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return value();
  }
  std::vector<Frame> frames_;
  bool overflow_ = false;
  std::string token_;
};

// An integer property, when present, must be a JSON integer within [0, max].
Status check_uint(const json& obj, const char* key, const std::string& path, std::uint64_t max) {
  if (!obj.is_object()) return {};
  const auto it = obj.find(key);
  if (it == obj.end()) return {};
  const std::string field = path.empty() ? std::string(key) : path + "." + key;
  const json& v = *it;
  std::uint64_t value = 0;
  if (v.is_number_unsigned()) {
    value = v.get<std::uint64_t>();
  } else if (v.is_number_integer()) {
    return scene_error(field,
                       "must not be negative (" + std::to_string(v.get<std::int64_t>()) + ")");
  } else if (v.is_number_float()) {
    std::ostringstream s;
    s << v.get<double>();
    return scene_error(field, "must be a non-negative integer, got " + s.str() +
                                  (std::abs(v.get<double>()) >= 1e15 ? " (out of range)" : ""));
  } else {
    return scene_error(field, "must be an integer");
  }
  if (value > max) {
    return scene_error(field, "value " + std::to_string(value) + " is out of range (max " +
                                  std::to_string(max) + ")");
  }
  return {};
}

Status check_uint_array(const json& obj, const char* key, const std::string& path) {
  if (!obj.is_object()) return {};
  const auto it = obj.find(key);
  if (it == obj.end()) return {};
  const std::string field = path + "." + key;
  if (!it->is_array()) return scene_error(field, "must be an array");
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& v = (*it)[i];
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > static_cast<std::uint64_t>(kMaxIndex)) {
      return scene_error(at(field, i), "must be a non-negative integer index");
    }
  }
  return {};
}

// The values of an object (e.g. primitive attributes) must be indices.
Status check_uint_values(const json& obj, const char* key, const std::string& path) {
  if (!obj.is_object()) return {};
  const auto it = obj.find(key);
  if (it == obj.end()) return {};
  if (!it->is_object()) return scene_error(path + "." + key, "must be an object");
  for (const auto& [name, v] : it->items()) {
    const std::string field = path + "." + key + "." + name;
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > static_cast<std::uint64_t>(kMaxIndex)) {
      return scene_error(field, "must be a non-negative integer index");
    }
  }
  return {};
}

// Top-level arrays: must be arrays of objects when present.
Result<const json*> top_array(const json& doc, const char* key) {
  const json* a = member(doc, key);
  if (a == nullptr) return static_cast<const json*>(nullptr);
  if (!a->is_array()) return scene_error(key, "must be an array");
  for (std::size_t i = 0; i < a->size(); ++i) {
    if (!(*a)[i].is_object()) return scene_error(at(key, i), "must be an object");
  }
  return a;
}

Status check_texture_info(const json& info, const std::string& path) {
  TERRELL_TRY(check_uint(info, "index", path, kMaxIndex));
  TERRELL_TRY(check_uint(info, "texCoord", path, kMaxIndex));
  if (const json* ext = member(info, "extensions")) {
    if (const json* tt = member(*ext, "KHR_texture_transform")) {
      TERRELL_TRY(
          check_uint(*tt, "texCoord", path + ".extensions.KHR_texture_transform", kMaxIndex));
    }
  }
  return {};
}

std::size_t array_size(const json& doc, const char* key) {
  const json* a = member(doc, key);
  return (a != nullptr && a->is_array()) ? a->size() : 0;
}

// obj[key], when present, must index an element of doc[target] (integers already checked).
Status check_ref(const json& obj, const char* key, const std::string& path, const json& doc,
                 const char* target, const char* what) {
  const json* v = member(obj, key);
  if (v == nullptr) return {};
  const std::uint64_t index = v->get<std::uint64_t>();
  const std::size_t size = array_size(doc, target);
  if (index >= size) {
    const std::string field = path.empty() ? std::string(key) : path + "." + key;
    return scene_error(field, std::string(what) + " " + std::to_string(index) +
                                  " does not exist (" + std::to_string(size) + " " + target + ")");
  }
  return {};
}

}  // namespace

Error json_parse_error(const std::string& text, const std::string& name) {
  PathAtParseError at_error;
  json::sax_parse(text, &at_error);
  const std::string field = at_error.path();
  if (at_error.overflow() && !field.empty()) {
    return scene_error(field, at_error.token() + " overflows a double (JSON parse error)");
  }
  return make_error(ErrorCode::invalid_scene,
                    name + ": not a glTF JSON document (JSON parse error)", name);
}

Status check_extensions(const json& doc, std::vector<std::string>& warnings) {
  if (const json* req = member(doc, "extensionsRequired")) {
    if (!req->is_array()) return scene_error("extensionsRequired", "must be an array");
    for (std::size_t i = 0; i < req->size(); ++i) {
      if (!(*req)[i].is_string())
        return scene_error(at("extensionsRequired", i), "must be a string");
      const std::string name = (*req)[i].get<std::string>();
      if (!is_supported_extension(name)) {
        return scene_error(at("extensionsRequired", i),
                           "required extension '" + name +
                               "' is not supported (supported: KHR_lights_punctual, "
                               "KHR_materials_unlit, KHR_texture_transform, "
                               "KHR_materials_emissive_strength)",
                           ErrorCode::unsupported);
      }
    }
  }
  if (const json* used = member(doc, "extensionsUsed"); used && used->is_array()) {
    for (const json& e : *used) {
      if (e.is_string() && !is_supported_extension(e.get<std::string>())) {
        warnings.push_back("extension '" + e.get<std::string>() +
                           "' is used but not supported; it is ignored");
      }
    }
  }
  return {};
}

Status check_integer_fields(const json& doc) {
  TERRELL_TRY(check_uint(doc, "scene", "", kMaxIndex));
  const struct {
    const char* array;
    std::vector<std::pair<const char*, std::uint64_t>> fields;
  } kTable[] = {
      {"buffers", {{"byteLength", kMaxJsonUint}}},
      {"bufferViews",
       {{"buffer", kMaxIndex},
        {"byteOffset", kMaxJsonUint},
        {"byteLength", kMaxJsonUint},
        {"byteStride", kMaxJsonUint},
        {"target", kMaxIndex}}},
      {"accessors",
       {{"bufferView", kMaxIndex},
        {"byteOffset", kMaxJsonUint},
        {"componentType", kMaxIndex},
        {"count", kMaxJsonUint}}},
      {"images", {{"bufferView", kMaxIndex}}},
      {"textures", {{"sampler", kMaxIndex}, {"source", kMaxIndex}}},
      {"samplers",
       {{"magFilter", kMaxIndex},
        {"minFilter", kMaxIndex},
        {"wrapS", kMaxIndex},
        {"wrapT", kMaxIndex}}},
      {"nodes", {{"camera", kMaxIndex}, {"mesh", kMaxIndex}, {"skin", kMaxIndex}}},
  };
  for (const auto& entry : kTable) {
    auto arr = top_array(doc, entry.array);
    if (!arr) return arr.error();
    if (*arr == nullptr) continue;
    for (std::size_t i = 0; i < (*arr)->size(); ++i) {
      for (const auto& [key, max] : entry.fields) {
        TERRELL_TRY(check_uint((**arr)[i], key, at(entry.array, i), max));
      }
    }
  }
  if (const json* accessors = member(doc, "accessors")) {
    for (std::size_t i = 0; i < accessors->size(); ++i) {
      const std::string path = at("accessors", i) + ".sparse";
      const json* sparse = member((*accessors)[i], "sparse");
      if (sparse == nullptr) continue;
      TERRELL_TRY(check_uint(*sparse, "count", path, kMaxIndex));
      if (const json* idx = member(*sparse, "indices")) {
        for (const char* k : {"bufferView", "byteOffset", "componentType"}) {
          TERRELL_TRY(check_uint(*idx, k, path + ".indices", kMaxIndex));
        }
      }
      if (const json* val = member(*sparse, "values")) {
        for (const char* k : {"bufferView", "byteOffset"}) {
          TERRELL_TRY(check_uint(*val, k, path + ".values", kMaxIndex));
        }
      }
    }
  }
  auto meshes = top_array(doc, "meshes");
  if (!meshes) return meshes.error();
  if (*meshes != nullptr) {
    for (std::size_t m = 0; m < (*meshes)->size(); ++m) {
      const json* prims = member((**meshes)[m], "primitives");
      const std::string mpath = at("meshes", m) + ".primitives";
      if (prims == nullptr || !prims->is_array()) return scene_error(mpath, "must be an array");
      for (std::size_t p = 0; p < prims->size(); ++p) {
        const json& prim = (*prims)[p];
        const std::string path = at(mpath, p);
        if (!prim.is_object()) return scene_error(path, "must be an object");
        for (const char* k : {"indices", "material", "mode"}) {
          TERRELL_TRY(check_uint(prim, k, path, kMaxIndex));
        }
        TERRELL_TRY(check_uint_values(prim, "attributes", path));
        if (const json* targets = member(prim, "targets"); targets && targets->is_array()) {
          for (std::size_t t = 0; t < targets->size(); ++t) {
            if (!(*targets)[t].is_object())
              return scene_error(at(path + ".targets", t), "must be an object");
            for (const auto& [name, v] : (*targets)[t].items()) {
              if (!v.is_number_unsigned() || v.get<std::uint64_t>() > std::uint64_t{kMaxIndex}) {
                return scene_error(at(path + ".targets", t) + "." + name,
                                   "must be a non-negative integer index");
              }
            }
          }
        }
      }
    }
  }
  if (const json* nodes = member(doc, "nodes")) {
    for (std::size_t i = 0; i < nodes->size(); ++i) {
      TERRELL_TRY(check_uint_array((*nodes)[i], "children", at("nodes", i)));
      if (const json* ext = member((*nodes)[i], "extensions")) {
        if (const json* lp = member(*ext, "KHR_lights_punctual")) {
          TERRELL_TRY(check_uint(*lp, "light", at("nodes", i) + ".extensions.KHR_lights_punctual",
                                 kMaxIndex));
        }
      }
    }
  }
  auto scenes = top_array(doc, "scenes");
  if (!scenes) return scenes.error();
  if (*scenes != nullptr) {
    for (std::size_t i = 0; i < (*scenes)->size(); ++i) {
      TERRELL_TRY(check_uint_array((**scenes)[i], "nodes", at("scenes", i)));
    }
  }
  auto materials = top_array(doc, "materials");
  if (!materials) return materials.error();
  if (*materials != nullptr) {
    for (std::size_t i = 0; i < (*materials)->size(); ++i) {
      const json& m = (**materials)[i];
      const std::string path = at("materials", i);
      if (const json* pbr = member(m, "pbrMetallicRoughness")) {
        for (const char* k : {"baseColorTexture", "metallicRoughnessTexture"}) {
          if (const json* t = member(*pbr, k)) {
            TERRELL_TRY(check_texture_info(*t, path + ".pbrMetallicRoughness." + k));
          }
        }
      }
      for (const char* k : {"normalTexture", "occlusionTexture", "emissiveTexture"}) {
        if (const json* t = member(m, k)) TERRELL_TRY(check_texture_info(*t, path + "." + k));
      }
    }
  }
  for (const char* k : {"cameras", "skins", "animations"}) {
    auto arr = top_array(doc, k);
    if (!arr) return arr.error();
  }
  return {};
}

Status check_references(const json& doc) {
  const auto each = [&](const char* array, const auto& fn) -> Status {
    const json* a = member(doc, array);
    if (a == nullptr) return {};
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (Status s = fn((*a)[i], at(array, i)); !s) return s;
    }
    return {};
  };
  TERRELL_TRY(check_ref(doc, "scene", "", doc, "scenes", "scene"));
  TERRELL_TRY(each("bufferViews", [&](const json& v, const std::string& path) -> Status {
    TERRELL_TRY(check_ref(v, "buffer", path, doc, "buffers", "buffer"));
    if (member(v, "buffer") == nullptr) return scene_error(path + ".buffer", "is required");
    if (const json* stride = member(v, "byteStride")) {
      const std::uint64_t s = stride->get<std::uint64_t>();
      if (s < 4 || s > 252 || s % 4 != 0) {
        return scene_error(path + ".byteStride", "byteStride " + std::to_string(s) +
                                                     " must be a multiple of 4 in [4, 252]");
      }
    }
    return {};
  }));
  TERRELL_TRY(each("accessors", [&](const json& a, const std::string& path) -> Status {
    TERRELL_TRY(check_ref(a, "bufferView", path, doc, "bufferViews", "bufferView"));
    if (const json* sparse = member(a, "sparse")) {
      for (const char* part : {"indices", "values"}) {
        const json* p = member(*sparse, part);
        const std::string sp = path + ".sparse." + part;
        if (p == nullptr || member(*p, "bufferView") == nullptr) {
          return scene_error(sp + ".bufferView", "is required");
        }
        TERRELL_TRY(check_ref(*p, "bufferView", sp, doc, "bufferViews", "bufferView"));
      }
    }
    return {};
  }));
  TERRELL_TRY(each("images", [&](const json& img, const std::string& path) -> Status {
    return check_ref(img, "bufferView", path, doc, "bufferViews", "bufferView");
  }));
  TERRELL_TRY(each("textures", [&](const json& t, const std::string& path) -> Status {
    TERRELL_TRY(check_ref(t, "source", path, doc, "images", "image"));
    return check_ref(t, "sampler", path, doc, "samplers", "sampler");
  }));
  TERRELL_TRY(each("materials", [&](const json& m, const std::string& path) -> Status {
    if (const json* pbr = member(m, "pbrMetallicRoughness")) {
      for (const char* k : {"baseColorTexture", "metallicRoughnessTexture"}) {
        if (const json* t = member(*pbr, k)) {
          TERRELL_TRY(check_ref(*t, "index", path + ".pbrMetallicRoughness." + k, doc, "textures",
                                "texture"));
        }
      }
    }
    for (const char* k : {"normalTexture", "occlusionTexture", "emissiveTexture"}) {
      if (const json* t = member(m, k)) {
        TERRELL_TRY(check_ref(*t, "index", path + "." + k, doc, "textures", "texture"));
      }
    }
    return {};
  }));
  TERRELL_TRY(each("meshes", [&](const json& mesh, const std::string& mpath) -> Status {
    const json& prims = *member(mesh, "primitives");
    for (std::size_t p = 0; p < prims.size(); ++p) {
      const std::string path = at(mpath + ".primitives", p);
      TERRELL_TRY(check_ref(prims[p], "indices", path, doc, "accessors", "accessor"));
      TERRELL_TRY(check_ref(prims[p], "material", path, doc, "materials", "material"));
      if (const json* attrs = member(prims[p], "attributes")) {
        for (const auto& [name, v] : attrs->items()) {
          TERRELL_TRY(
              check_ref(*attrs, name.c_str(), path + ".attributes", doc, "accessors", "accessor"));
        }
      }
    }
    return {};
  }));
  TERRELL_TRY(each("nodes", [&](const json& n, const std::string& path) -> Status {
    TERRELL_TRY(check_ref(n, "mesh", path, doc, "meshes", "mesh"));
    TERRELL_TRY(check_ref(n, "camera", path, doc, "cameras", "camera"));
    TERRELL_TRY(check_ref(n, "skin", path, doc, "skins", "skin"));
    if (const json* children = member(n, "children")) {
      const std::size_t count = array_size(doc, "nodes");
      for (std::size_t k = 0; k < children->size(); ++k) {
        const std::uint64_t c = (*children)[k].get<std::uint64_t>();
        if (c >= count) {
          return scene_error(at(path + ".children", k), "node " + std::to_string(c) +
                                                            " does not exist (" +
                                                            std::to_string(count) + " nodes)");
        }
      }
    }
    return {};
  }));
  return each("scenes", [&](const json& s, const std::string& path) -> Status {
    if (const json* roots = member(s, "nodes")) {
      const std::size_t count = array_size(doc, "nodes");
      for (std::size_t k = 0; k < roots->size(); ++k) {
        const std::uint64_t r = (*roots)[k].get<std::uint64_t>();
        if (r >= count) {
          return scene_error(at(path + ".nodes", k), "node " + std::to_string(r) +
                                                         " does not exist (" +
                                                         std::to_string(count) + " nodes)");
        }
      }
    }
    return {};
  });
}

}  // namespace terrell::scene::detail
