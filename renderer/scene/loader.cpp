// Terrell scene loader: glTF 2.0 from an in-memory FileSet into scene::Scene.
//
// Pipeline (each stage only runs when the previous one passed):
//   1. pick the main file, check the GLB container, parse the JSON with nlohmann;
//   2. pre-scan the JSON: integer fields representable, URIs safe and present in the set,
//      extensionsRequired supported (tinygltf 2.7 truncates out-of-range integers and reads
//      images from unchecked bufferViews, so this has to happen before tinygltf runs);
//   3. tinygltf parses the document with file-system callbacks that only see the FileSet and an
//      image loader that checks dimensions and the decoded-bytes budget before decoding;
//   4. every index and byte range is validated (checked 64-bit arithmetic) before any data is
//      read, then accessors are decoded into plain float / uint32 arrays;
//   5. the node hierarchy is walked (cycles, two parents, depth) into instances, lights and
//      cameras in world space.
// Nothing is ever read from disk or the network.

#include "renderer/scene/loader.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <stb_image.h>
#include <tiny_gltf.h>
#pragma GCC diagnostic pop

namespace terrell::scene {

namespace {

using json = nlohmann::json;

static_assert(std::endian::native == std::endian::little,
              "accessor decoding assumes little endian");

// Extensions whose absence would change the result; all others in extensionsUsed are ignored.
constexpr std::array<std::string_view, 4> kSupportedExtensions = {
    "KHR_lights_punctual", "KHR_materials_unlit", "KHR_texture_transform",
    "KHR_materials_emissive_strength"};

constexpr std::uint64_t kMaxJsonUint = std::uint64_t{1} << 53;  // exact in a double
constexpr std::int64_t kMaxIndex = std::numeric_limits<int>::max();

// glTF component types (GL enums).
constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;

// ---------------------------------------------------------------------------------------------
// Small helpers: errors, checked arithmetic, paths
// ---------------------------------------------------------------------------------------------

Error scene_error(const std::string& field, const std::string& message,
                  ErrorCode code = ErrorCode::invalid_scene) {
  return make_error(code, field.empty() ? message : field + ": " + message, field);
}

bool checked_add(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_add_overflow(a, b, &out);
}
bool checked_mul(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

std::string at(const std::string& base, std::size_t i) {
  return base + "[" + std::to_string(i) + "]";
}

bool ends_with_ci(const std::string& s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char a = s[s.size() - suffix.size() + i];
    const char lower = (a >= 'A' && a <= 'Z') ? static_cast<char>(a - 'A' + 'a') : a;
    if (lower != suffix[i]) return false;
  }
  return true;
}

bool is_supported_extension(const std::string& name) {
  return std::find(kSupportedExtensions.begin(), kSupportedExtensions.end(), name) !=
         kSupportedExtensions.end();
}

// Splits tinygltf's newline-separated messages into warnings.
void append_lines(const std::string& text, const std::string& prefix,
                  std::vector<std::string>& out) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(prefix + line);
  }
}

// ---------------------------------------------------------------------------------------------
// URIs
// ---------------------------------------------------------------------------------------------

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// tinygltf's own decoding of external URIs ('+' is a space, %XX a byte); used only to map the
// name tinygltf asks for back to the FileSet key we resolved. Escapes are already validated.
std::string tinygltf_decode(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && i + 2 < uri.size()) {
      const int hi = std::max(hex_value(uri[i + 1]), 0);
      const int lo = std::max(hex_value(uri[i + 2]), 0);
      out += static_cast<char>((hi << 4) | lo);
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

bool is_data_uri(const std::string& uri) {
  if (uri.size() < 5) return false;
  std::string scheme = uri.substr(0, 5);
  std::transform(scheme.begin(), scheme.end(), scheme.begin(),
                 [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c + 32) : c; });
  return scheme == "data:";
}

// The data: URI forms tinygltf 2.7 decodes; any other data: URI it would treat as a file name.
bool is_decodable_data_uri(const std::string& uri) {
  static constexpr std::array<std::string_view, 7> kPrefixes = {
      "data:application/octet-stream;base64,",
      "data:image/jpeg;base64,",
      "data:image/png;base64,",
      "data:image/bmp;base64,",
      "data:image/gif;base64,",
      "data:text/plain;base64,",
      "data:application/gltf-buffer;base64,"};
  return std::any_of(kPrefixes.begin(), kPrefixes.end(),
                     [&](std::string_view p) { return starts_with(uri, p); });
}

// Replaces Unicode look-alikes of '.', '/' and '\' by their ASCII forms, so that traversal
// checks also catch "．．／x" (U+FF0E, U+FF0F) and friends.
std::string fold_lookalikes(const std::string& s) {
  struct Lookalike {
    std::string_view utf8;
    char ascii;
  };
  static constexpr std::array<Lookalike, 8> kLookalikes = {{
      {"\xEF\xBC\x8E", '.'},   // U+FF0E fullwidth full stop
      {"\xEF\xB9\x92", '.'},   // U+FE52 small full stop
      {"\xE2\x80\xA4", '.'},   // U+2024 one dot leader
      {"\xEF\xBC\x8F", '/'},   // U+FF0F fullwidth solidus
      {"\xE2\x88\x95", '/'},   // U+2215 division slash
      {"\xE2\x81\x84", '/'},   // U+2044 fraction slash
      {"\xEF\xBC\xBC", '\\'},  // U+FF3C fullwidth reverse solidus
      {"\xE2\x88\x96", '\\'},  // U+2216 set minus
  }};
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool replaced = false;
    for (const Lookalike& l : kLookalikes) {
      if (std::string_view(s).substr(i, l.utf8.size()) == l.utf8) {
        out += l.ascii;
        i += l.utf8.size();
        replaced = true;
        break;
      }
    }
    if (!replaced) out += s[i++];
  }
  return out;
}

std::vector<std::string> split_path(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = s.find('/', start);
    parts.push_back(
        s.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return parts;
}

// Why `decoded` (a percent-decoded URI) must not be used as a relative file name; empty if OK.
std::string unsafe_reason(const std::string& raw, const std::string& decoded) {
  for (const char c : decoded) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return "contains a NUL or control character";
  }
  const std::string folded = fold_lookalikes(decoded);
  if (folded.find('\\') != std::string::npos) return "contains a backslash";
  if (!folded.empty() && folded[0] == '/') return "is an absolute path";
  const std::string first_segment = folded.substr(0, folded.find('/'));
  if (first_segment.find(':') != std::string::npos) {
    return "names a scheme or drive ('" + first_segment.substr(0, first_segment.find(':') + 1) +
           "'); only relative file names and data: URIs are allowed";
  }
  for (const std::string& segment : split_path(folded)) {
    if (segment == "..") return "contains a '..' path segment";
  }
  for (std::size_t i = 0; i + 2 < raw.size(); ++i) {
    if (raw[i] == '%' && raw[i + 1] == '2' && (raw[i + 2] == 'f' || raw[i + 2] == 'F')) {
      return "contains an encoded '/' (%2F)";
    }
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Main file and GLB container
// ---------------------------------------------------------------------------------------------

struct MainFile {
  std::string name;
  const std::vector<std::uint8_t>* bytes = nullptr;
  bool binary = false;
  std::string json_text;
};

std::uint32_t read_u32_le(const std::uint8_t* p) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  return v;
}

Result<MainFile> pick_main_file(const FileSet& files, const LoadOptions& options) {
  MainFile main;
  if (!options.main_file.empty()) {
    if (files.find(options.main_file) == files.end()) {
      return make_error(ErrorCode::not_found,
                        "main file '" + options.main_file + "' is not among the uploaded files",
                        "main_file");
    }
    main.name = options.main_file;
  } else {
    std::vector<std::string> candidates;
    for (const auto& [name, bytes] : files) {
      if (ends_with_ci(name, ".gltf") || ends_with_ci(name, ".glb")) candidates.push_back(name);
    }
    if (candidates.empty()) {
      return make_error(ErrorCode::not_found, "no .gltf or .glb file among the uploaded files",
                        "main_file");
    }
    if (candidates.size() > 1) {
      return make_error(
          ErrorCode::invalid_argument,
          std::to_string(candidates.size()) + " .gltf/.glb files were uploaded; name the main one",
          "main_file");
    }
    main.name = candidates.front();
  }
  main.bytes = &files.at(main.name);
  const std::vector<std::uint8_t>& b = *main.bytes;
  main.binary = b.size() >= 4 && std::memcmp(b.data(), "glTF", 4) == 0;
  if (!main.binary) {
    main.json_text.assign(b.begin(), b.end());
    return main;
  }

  // GLB: 12-byte header, then a JSON chunk and an optional BIN chunk (8-byte chunk headers).
  const std::string field = main.name;
  if (b.size() < 20) return scene_error(field, "GLB file is shorter than its 20-byte header");
  if (b.size() > std::numeric_limits<std::uint32_t>::max()) {
    return scene_error(field, "GLB file is 4 GiB or larger", ErrorCode::limit_exceeded);
  }
  const std::uint32_t version = read_u32_le(b.data() + 4);
  const std::uint32_t length = read_u32_le(b.data() + 8);
  const std::uint32_t json_length = read_u32_le(b.data() + 12);
  const std::uint32_t json_type = read_u32_le(b.data() + 16);
  if (version != 2) {
    return scene_error(field, "GLB version " + std::to_string(version) + " is not 2",
                       ErrorCode::unsupported);
  }
  if (length > b.size()) {
    return scene_error(field, "GLB header length " + std::to_string(length) +
                                  " exceeds the file size " + std::to_string(b.size()));
  }
  if (json_type != 0x4E4F534Au) return scene_error(field, "first GLB chunk is not JSON");
  const std::uint64_t json_end = 20u + std::uint64_t{json_length};
  if (json_length == 0 || json_end > length) {
    return scene_error(field, "GLB JSON chunk length " + std::to_string(json_length) +
                                  " runs past the end of the file");
  }
  if (json_end != length) {
    if (json_end + 8 > length) return scene_error(field, "truncated GLB BIN chunk header");
    const std::uint64_t bin_length = read_u32_le(b.data() + json_end);
    if (json_end + 8 + bin_length > length) {
      return scene_error(field, "GLB BIN chunk length " + std::to_string(bin_length) +
                                    " runs past the end of the file");
    }
    if (bin_length < 4 || bin_length % 4 != 0) {
      return scene_error(field, "GLB BIN chunk length " + std::to_string(bin_length) +
                                    " is not a positive multiple of 4");
    }
  }
  main.json_text.assign(b.begin() + 20, b.begin() + static_cast<std::ptrdiff_t>(json_end));
  while (!main.json_text.empty() &&
         (main.json_text.back() == '\0' || main.json_text.back() == ' ')) {
    main.json_text.pop_back();
  }
  return main;
}

// ---------------------------------------------------------------------------------------------
// JSON pre-scan (before tinygltf sees the document)
// ---------------------------------------------------------------------------------------------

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

const json* member(const json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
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

// Returns the error of a failed Status/Result (unique names: nested uses in lambdas).
#define TERRELL_CAT2(a, b) a##b
#define TERRELL_CAT(a, b) TERRELL_CAT2(a, b)
#define TERRELL_TRY_IMPL(expr, name) \
  do {                               \
    if (auto name = (expr); !name) { \
      return name.error();           \
    }                                \
  } while (false)
#define TERRELL_TRY(expr) TERRELL_TRY_IMPL(expr, TERRELL_CAT(try_status_, __COUNTER__))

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

// Integer fields that tinygltf would truncate or silently drop.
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

// Cross references between top-level arrays, checked on the JSON so that errors carry the glTF
// path (tinygltf checks a few of them too, with less precise messages, and reads images from
// bufferViews before checking the view's buffer index).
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

// Checks every external URI and returns the map "name tinygltf will ask for" -> FileSet key.
Result<std::map<std::string, std::string>> check_uris(const json& doc, const FileSet& files) {
  std::map<std::string, std::string> aliases;
  for (const char* array : {"buffers", "images"}) {
    const json* arr = member(doc, array);
    if (arr == nullptr) continue;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const json* uri_json = member((*arr)[i], "uri");
      if (uri_json == nullptr) continue;
      const std::string field = at(array, i) + ".uri";
      if (!uri_json->is_string()) return scene_error(field, "must be a string");
      const std::string uri = uri_json->get<std::string>();
      if (is_data_uri(uri)) {
        if (!is_decodable_data_uri(uri)) {
          return scene_error(field,
                             "data: URI '" + uri.substr(0, std::min<std::size_t>(uri.size(), 48)) +
                                 "' is not a supported base64 data URI",
                             ErrorCode::unsupported);
        }
        continue;
      }
      auto key = resolve_uri(files, uri);
      if (!key) {
        const Error& e = key.error();
        return make_error(e.code, field + " " + e.message, field);
      }
      const std::string tiny_name = tinygltf_decode(uri);
      const auto [it, inserted] = aliases.emplace(tiny_name, *key);
      if (!inserted && it->second != *key) {
        return scene_error(field, "URI '" + uri + "' is ambiguous with another URI in the file");
      }
    }
  }
  return aliases;
}

// ---------------------------------------------------------------------------------------------
// tinygltf callbacks: the FileSet is the only file system; images are checked before decoding
// ---------------------------------------------------------------------------------------------

struct FsContext {
  const FileSet* files = nullptr;
  const std::map<std::string, std::string>* aliases = nullptr;
};

bool fs_file_exists(const std::string& path, void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  return ctx->aliases->count(path) != 0;
}

std::string fs_expand_path(const std::string& path, void*) { return path; }

bool fs_read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                        void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  const auto alias = ctx->aliases->find(path);
  if (alias == ctx->aliases->end()) {
    if (err) *err += "'" + path + "' is not among the uploaded files";
    return false;
  }
  const auto file = ctx->files->find(alias->second);
  if (file == ctx->files->end()) {
    if (err) *err += "'" + path + "' is not among the uploaded files";
    return false;
  }
  out->assign(file->second.begin(), file->second.end());
  return true;
}

bool fs_write_whole_file(std::string* err, const std::string&, const std::vector<unsigned char>&,
                         void*) {
  if (err) *err += "writing files is disabled";
  return false;
}

struct ImageContext {
  const LoadLimits* limits = nullptr;
  const LoadOptions* options = nullptr;  // reserve_decoded, stop
  const tinygltf::Model* model = nullptr;  // the model tinygltf is filling (buffers come first)
  std::uint64_t decoded_bytes = 0;         // RGBA8 bytes over all images so far
  std::optional<Error> error;              // set when the callback refuses an image
  std::vector<std::string> warnings;
};

// Width and height from a PNG IHDR chunk (stb refuses huge headers, so read it directly).
bool png_dimensions(const unsigned char* bytes, int size, int& width, int& height) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 24 || std::memcmp(bytes, kSignature, 8) != 0 ||
      std::memcmp(bytes + 12, "IHDR", 4) != 0) {
    return false;
  }
  const auto be32 = [](const unsigned char* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
  };
  const std::uint32_t w = be32(bytes + 16);
  const std::uint32_t h = be32(bytes + 20);
  if (w > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) ||
      h > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    width = height = std::numeric_limits<int>::max();
  } else {
    width = static_cast<int>(w);
    height = static_cast<int>(h);
  }
  return true;
}

bool load_image(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                const unsigned char* bytes, int size, void* user) {
  auto* ctx = static_cast<ImageContext*>(user);
  const std::string field = at("images", static_cast<std::size_t>(std::max(index, 0)));
  const std::string label = field + (image->name.empty() ? "" : " ('" + image->name + "')");
  const std::string named = image->name.empty() ? "the image" : "image '" + image->name + "'";
  const auto refuse = [&](Error e) {
    if (err) *err += e.message + "\n";
    ctx->error = std::move(e);
    return false;
  };

  // An image in a bufferView: tinygltf hands over &buffer.data[byteOffset] unchecked.
  if (image->bufferView >= 0) {
    const auto& views = ctx->model->bufferViews;
    const auto v = static_cast<std::size_t>(image->bufferView);
    if (v >= views.size() || views[v].buffer < 0 ||
        static_cast<std::size_t>(views[v].buffer) >= ctx->model->buffers.size()) {
      return refuse(scene_error(field + ".bufferView", "bufferView or its buffer does not exist"));
    }
    std::uint64_t end = 0;
    const auto& view = views[v];
    const std::size_t buffer_size =
        ctx->model->buffers[static_cast<std::size_t>(view.buffer)].data.size();
    if (!checked_add(view.byteOffset, view.byteLength, end) || end > buffer_size ||
        view.byteLength > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
      return refuse(
          scene_error(at("bufferViews", v), "byteOffset + byteLength exceeds the buffer's " +
                                                std::to_string(buffer_size) + " bytes"));
    }
  }
  if (bytes == nullptr || size <= 0) {
    ctx->warnings.push_back(label + ": image data is empty; textures using it are ignored");
    return true;
  }

  int width = 0, height = 0, comp = 0;
  if (!png_dimensions(bytes, size, width, height) &&
      stbi_info_from_memory(bytes, size, &width, &height, &comp) == 0) {
    ctx->warnings.push_back(label + ": cannot read the image header (" +
                            std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                            "); textures using it are ignored");
    return true;
  }
  const int max_dim = ctx->limits->max_texture_dimension;
  if (width > max_dim || height > max_dim) {
    return refuse(scene_error(
        field,
        named + " is " + std::to_string(width) + "x" + std::to_string(height) +
            " pixels, over the limit of max_texture_dimension = " + std::to_string(max_dim),
        ErrorCode::limit_exceeded));
  }
  if (width <= 0 || height <= 0) {
    ctx->warnings.push_back(label + ": image has no pixels; textures using it are ignored");
    return true;
  }
  const std::uint64_t rgba_bytes = std::uint64_t(width) * std::uint64_t(height) * 4u;
  if (ctx->decoded_bytes + rgba_bytes > ctx->limits->max_decoded_texture_bytes) {
    return refuse(scene_error(field,
                              named + " would bring decoded textures to " +
                                  std::to_string(ctx->decoded_bytes + rgba_bytes) +
                                  " bytes, over max_decoded_texture_bytes = " +
                                  std::to_string(ctx->limits->max_decoded_texture_bytes),
                              ErrorCode::limit_exceeded));
  }

  if (ctx->options->stop.stop_requested()) {
    return refuse(make_error(ErrorCode::deadline_exceeded,
                             "the request's deadline passed while the scene's images were decoded",
                             field));
  }
  if (ctx->options->reserve_decoded) {
    // stb's working image (up to a byte per pixel per channel it reads), then its RGBA8 result
    // and the copy the model keeps, which convert_textures copies into the scene.
    const std::uint64_t working = std::uint64_t(width) * std::uint64_t(height);
    if (auto st = ctx->options->reserve_decoded(2 * rgba_bytes + working); !st) {
      Error e = st.error();
      e.field = field;
      return refuse(std::move(e));
    }
  }
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load_from_memory(bytes, size, &w, &h, &n, 4);
  if (pixels == nullptr) {
    ctx->warnings.push_back(label + ": cannot decode (" +
                            std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                            "); textures using it are ignored");
    return true;
  }
  if (w != width || h != height) {  // a lying header; refuse rather than trust either
    stbi_image_free(pixels);
    return refuse(scene_error(field, named + ": decoded size differs from the header"));
  }
  ctx->decoded_bytes += rgba_bytes;
  image->width = w;
  image->height = h;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = kUnsignedByte;
  image->image.assign(pixels, pixels + rgba_bytes);
  stbi_image_free(pixels);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Buffer views and accessors: validation first, then decoding
// ---------------------------------------------------------------------------------------------

// Bytes per component; 0 for an invalid component type.
int component_size(int component_type) {
  switch (component_type) {
    case kByte:
    case kUnsignedByte: return 1;
    case kShort:
    case kUnsignedShort: return 2;
    case kUnsignedInt:
    case kFloat: return 4;
    default: return 0;
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

// Element size in bytes, with the column padding the spec requires for small matrices.
std::uint64_t element_size(int type, int comp_size) {
  const auto cs = static_cast<std::uint64_t>(comp_size);
  if (type == TINYGLTF_TYPE_MAT2 && comp_size == 1) return 8;
  if (type == TINYGLTF_TYPE_MAT3 && comp_size == 1) return 12;
  if (type == TINYGLTF_TYPE_MAT3 && comp_size == 2) return 24;
  return cs * static_cast<std::uint64_t>(type_components(type));
}

Status validate_buffer_views(const tinygltf::Model& model) {
  for (std::size_t i = 0; i < model.bufferViews.size(); ++i) {
    const tinygltf::BufferView& v = model.bufferViews[i];
    const std::string path = at("bufferViews", i);
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) {
      return scene_error(path + ".buffer", "buffer " + std::to_string(v.buffer) +
                                               " does not exist (" +
                                               std::to_string(model.buffers.size()) + " buffers)");
    }
    const std::size_t size = model.buffers[static_cast<std::size_t>(v.buffer)].data.size();
    std::uint64_t end = 0;
    if (!checked_add(v.byteOffset, v.byteLength, end) || end > size) {
      return scene_error(path + ".byteLength", "byteOffset " + std::to_string(v.byteOffset) +
                                                   " + byteLength " + std::to_string(v.byteLength) +
                                                   " exceeds buffer " + std::to_string(v.buffer) +
                                                   " (" + std::to_string(size) + " bytes)");
    }
    if (v.byteLength == 0) return scene_error(path + ".byteLength", "must be at least 1");
    if (v.byteStride != 0 && (v.byteStride < 4 || v.byteStride > 252 || v.byteStride % 4 != 0)) {
      return scene_error(path + ".byteStride", "byteStride " + std::to_string(v.byteStride) +
                                                   " must be a multiple of 4 in [4, 252]");
    }
  }
  return {};
}

// Checks one accessor's layout against its bufferView (and its sparse storage).
Status validate_accessor(const tinygltf::Model& model, std::size_t index,
                         const LoadLimits& limits) {
  const tinygltf::Accessor& a = model.accessors[index];
  const std::string path = at("accessors", index);
  const int cs = component_size(a.componentType);
  if (cs == 0) {
    return scene_error(path + ".componentType",
                       "componentType " + std::to_string(a.componentType) + " is not allowed");
  }
  if (type_components(a.type) == 0) return scene_error(path + ".type", "unknown accessor type");
  if (a.count == 0) return scene_error(path + ".count", "must be at least 1");
  const std::uint64_t elem = element_size(a.type, cs);
  if (a.bufferView < 0) {
    if (a.count > limits.max_vertices) {
      return scene_error(path + ".count",
                         "count " + std::to_string(a.count) +
                             " is over max_vertices = " + std::to_string(limits.max_vertices),
                         ErrorCode::limit_exceeded);
    }
  } else {
    if (static_cast<std::size_t>(a.bufferView) >= model.bufferViews.size()) {
      return scene_error(path + ".bufferView",
                         "bufferView " + std::to_string(a.bufferView) + " does not exist (" +
                             std::to_string(model.bufferViews.size()) + " bufferViews)");
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::uint64_t stride = v.byteStride != 0 ? v.byteStride : elem;
    if (stride < elem) {
      return scene_error(at("bufferViews", static_cast<std::size_t>(a.bufferView)) + ".byteStride",
                         "byteStride " + std::to_string(stride) + " is smaller than the " +
                             std::to_string(elem) + "-byte elements of " + path);
    }
    std::uint64_t span = 0, end = 0;
    if (!checked_mul(stride, a.count - 1, span) || !checked_add(span, elem, span) ||
        !checked_add(span, a.byteOffset, end) || end > v.byteLength) {
      return scene_error(
          path, "byteOffset " + std::to_string(a.byteOffset) + " + " + std::to_string(a.count) +
                    " elements (stride " + std::to_string(stride) + ") exceed bufferView " +
                    std::to_string(a.bufferView) + " (" + std::to_string(v.byteLength) + " bytes)");
    }
  }
  if (!a.sparse.isSparse) return {};

  const std::string sp = path + ".sparse";
  if (a.sparse.count <= 0 || static_cast<std::size_t>(a.sparse.count) > a.count) {
    return scene_error(sp + ".count", "count " + std::to_string(a.sparse.count) +
                                          " must be in [1, " + std::to_string(a.count) + "]");
  }
  const auto n = static_cast<std::uint64_t>(a.sparse.count);
  const struct {
    std::string field;
    int view;
    int offset;
    std::uint64_t elem_size;
  } parts[] = {
      {sp + ".indices", a.sparse.indices.bufferView, a.sparse.indices.byteOffset,
       static_cast<std::uint64_t>(component_size(a.sparse.indices.componentType))},
      {sp + ".values", a.sparse.values.bufferView, a.sparse.values.byteOffset, elem},
  };
  const int ict = a.sparse.indices.componentType;
  if (ict != kUnsignedByte && ict != kUnsignedShort && ict != kUnsignedInt) {
    return scene_error(sp + ".indices.componentType",
                       "componentType " + std::to_string(ict) + " is not an unsigned index type");
  }
  for (const auto& part : parts) {
    if (part.view < 0 || static_cast<std::size_t>(part.view) >= model.bufferViews.size()) {
      return scene_error(part.field + ".bufferView",
                         "bufferView " + std::to_string(part.view) + " does not exist (" +
                             std::to_string(model.bufferViews.size()) + " bufferViews)");
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(part.view)];
    std::uint64_t bytes = 0, end = 0;
    if (part.offset < 0 || !checked_mul(n, part.elem_size, bytes) ||
        !checked_add(bytes, static_cast<std::uint64_t>(part.offset), end) || end > v.byteLength) {
      return scene_error(part.field, std::to_string(n) + " sparse elements at byteOffset " +
                                         std::to_string(part.offset) + " exceed bufferView " +
                                         std::to_string(part.view) + " (" +
                                         std::to_string(v.byteLength) + " bytes)");
    }
  }
  return {};
}

const unsigned char* view_data(const tinygltf::Model& model, int view, std::size_t offset) {
  const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(view)];
  return model.buffers[static_cast<std::size_t>(v.buffer)].data.data() + v.byteOffset + offset;
}

// One component as float, with glTF's normalized-integer conversion.
float read_component(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case kByte: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(static_cast<float>(v) / 127.0f, -1.0f) : static_cast<float>(v);
    }
    case kUnsignedByte: {
      std::uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? static_cast<float>(v) / 255.0f : static_cast<float>(v);
    }
    case kShort: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(static_cast<float>(v) / 32767.0f, -1.0f) : static_cast<float>(v);
    }
    case kUnsignedShort: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? static_cast<float>(v) / 65535.0f : static_cast<float>(v);
    }
    case kUnsignedInt: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? static_cast<float>(static_cast<double>(v) / 4294967295.0)
                        : static_cast<float>(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

std::uint32_t read_uint(const unsigned char* p, int component_type) {
  switch (component_type) {
    case kUnsignedByte: return p[0];
    case kUnsignedShort: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// Sparse substitution indices of a (validated) accessor, each checked < count.
Result<std::vector<std::uint32_t>> sparse_indices(const tinygltf::Model& model, std::size_t index) {
  const tinygltf::Accessor& a = model.accessors[index];
  const int ct = a.sparse.indices.componentType;
  const auto cs = static_cast<std::size_t>(component_size(ct));
  const unsigned char* p = view_data(model, a.sparse.indices.bufferView,
                                     static_cast<std::size_t>(a.sparse.indices.byteOffset));
  std::vector<std::uint32_t> out(static_cast<std::size_t>(a.sparse.count));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = read_uint(p + i * cs, ct);
    if (out[i] >= a.count) {
      return scene_error(at("accessors", index) + ".sparse.indices",
                         "index " + std::to_string(out[i]) + " is not below the accessor count " +
                             std::to_string(a.count));
    }
  }
  return out;
}

// Decodes a validated non-matrix accessor to count * components floats (sparse applied).
Result<std::vector<float>> read_floats(const tinygltf::Model& model, std::size_t index,
                                       bool force_normalized = false) {
  const tinygltf::Accessor& a = model.accessors[index];
  const auto nc = static_cast<std::size_t>(type_components(a.type));
  const auto cs = static_cast<std::size_t>(component_size(a.componentType));
  const std::size_t elem = nc * cs;
  const bool normalized = a.normalized || force_normalized;
  std::vector<float> out(a.count * nc, 0.0f);
  if (a.bufferView >= 0) {
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::size_t stride = v.byteStride != 0 ? v.byteStride : elem;
    const unsigned char* base = view_data(model, a.bufferView, a.byteOffset);
    for (std::size_t i = 0; i < a.count; ++i) {
      for (std::size_t c = 0; c < nc; ++c) {
        out[i * nc + c] = read_component(base + i * stride + c * cs, a.componentType, normalized);
      }
    }
  }
  if (a.sparse.isSparse) {
    auto idx = sparse_indices(model, index);
    if (!idx) return idx.error();
    const unsigned char* values = view_data(model, a.sparse.values.bufferView,
                                            static_cast<std::size_t>(a.sparse.values.byteOffset));
    for (std::size_t i = 0; i < idx->size(); ++i) {
      for (std::size_t c = 0; c < nc; ++c) {
        out[(*idx)[i] * nc + c] =
            read_component(values + i * elem + c * cs, a.componentType, normalized);
      }
    }
  }
  return out;
}

// Decodes a validated SCALAR unsigned accessor (indices) to uint32 (sparse applied).
std::vector<std::uint32_t> read_uints(const tinygltf::Model& model, std::size_t index,
                                      const std::vector<std::uint32_t>& sparse_idx) {
  const tinygltf::Accessor& a = model.accessors[index];
  const auto cs = static_cast<std::size_t>(component_size(a.componentType));
  std::vector<std::uint32_t> out(a.count, 0u);
  if (a.bufferView >= 0) {
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::size_t stride = v.byteStride != 0 ? v.byteStride : cs;
    const unsigned char* base = view_data(model, a.bufferView, a.byteOffset);
    for (std::size_t i = 0; i < a.count; ++i)
      out[i] = read_uint(base + i * stride, a.componentType);
  }
  if (a.sparse.isSparse) {
    const unsigned char* values = view_data(model, a.sparse.values.bufferView,
                                            static_cast<std::size_t>(a.sparse.values.byteOffset));
    for (std::size_t i = 0; i < sparse_idx.size(); ++i) {
      out[sparse_idx[i]] = read_uint(values + i * cs, a.componentType);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Images, samplers, textures, materials
// ---------------------------------------------------------------------------------------------

double json_number(const json* obj, const char* key, double fallback) {
  if (obj == nullptr) return fallback;
  const json* v = member(*obj, key);
  return (v != nullptr && v->is_number()) ? v->get<double>() : fallback;
}

glm::vec2 json_vec2(const json* obj, const char* key, glm::vec2 fallback) {
  if (obj == nullptr) return fallback;
  const json* v = member(*obj, key);
  if (v == nullptr || !v->is_array() || v->size() != 2 || !(*v)[0].is_number() ||
      !(*v)[1].is_number()) {
    return fallback;
  }
  return {(*v)[0].get<float>(), (*v)[1].get<float>()};
}

const json* extension(const json* obj, const char* name) {
  if (obj == nullptr) return nullptr;
  const json* ext = member(*obj, "extensions");
  return ext == nullptr ? nullptr : member(*ext, name);
}

Result<TextureRef> texture_ref(int index, int texcoord, const json* info_json,
                               const tinygltf::Model& model, const std::string& path,
                               std::vector<std::string>& warnings) {
  TextureRef ref;
  if (index < 0) return ref;
  if (static_cast<std::size_t>(index) >= model.textures.size()) {
    return scene_error(path + ".index", "texture " + std::to_string(index) + " does not exist (" +
                                            std::to_string(model.textures.size()) + " textures)");
  }
  ref.texture = index;
  ref.texcoord = texcoord;
  if (const json* tt = extension(info_json, "KHR_texture_transform")) {
    ref.transform.offset = json_vec2(tt, "offset", glm::vec2(0.0f));
    ref.transform.rotation = static_cast<float>(json_number(tt, "rotation", 0.0));
    ref.transform.scale = json_vec2(tt, "scale", glm::vec2(1.0f));
    if (const json* tc = member(*tt, "texCoord")) ref.texcoord = tc->get<int>();
  }
  if (ref.texcoord < 0 || ref.texcoord > 1) {
    warnings.push_back(path + ": TEXCOORD_" + std::to_string(ref.texcoord) +
                       " is not supported (only 0 and 1); the texture is ignored");
    ref.texture = -1;
    ref.texcoord = 0;
  }
  return ref;
}

glm::vec4 to_vec4(const std::vector<double>& v, glm::vec4 fallback) {
  if (v.size() != 4) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]),
          static_cast<float>(v[3])};
}
glm::vec3 to_vec3(const std::vector<double>& v, glm::vec3 fallback) {
  if (v.size() != 3) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

Status convert_textures(tinygltf::Model& model, Scene& scene) {
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& src = model.images[i];
    Image img;
    img.name = src.name;
    if (!src.image.empty() && src.component == 4 && src.bits == 8) {
      img.width = src.width;
      img.height = src.height;
      img.rgba8 = std::move(src.image);
    }
    scene.images.push_back(std::move(img));
  }
  for (const tinygltf::Sampler& s : model.samplers) {
    Sampler out;
    if (s.magFilter >= 0) out.mag_filter = s.magFilter;
    if (s.minFilter >= 0) out.min_filter = s.minFilter;
    out.wrap_s = s.wrapS;
    out.wrap_t = s.wrapT;
    scene.samplers.push_back(out);
  }
  for (std::size_t i = 0; i < model.textures.size(); ++i) {
    const tinygltf::Texture& t = model.textures[i];
    const std::string path = at("textures", i);
    Texture out;
    if (t.source >= 0) {
      if (static_cast<std::size_t>(t.source) >= scene.images.size()) {
        return scene_error(path + ".source", "image " + std::to_string(t.source) +
                                                 " does not exist (" +
                                                 std::to_string(scene.images.size()) + " images)");
      }
      if (!scene.images[static_cast<std::size_t>(t.source)].rgba8.empty()) out.image = t.source;
    }
    if (t.sampler >= 0) {
      if (static_cast<std::size_t>(t.sampler) >= scene.samplers.size()) {
        return scene_error(path + ".sampler",
                           "sampler " + std::to_string(t.sampler) + " does not exist (" +
                               std::to_string(scene.samplers.size()) + " samplers)");
      }
      out.sampler = t.sampler;
    }
    scene.textures.push_back(out);
  }
  return {};
}

Status convert_materials(const tinygltf::Model& model, const json& doc, Scene& scene) {
  const json* materials_json = member(doc, "materials");
  for (std::size_t i = 0; i < model.materials.size(); ++i) {
    const tinygltf::Material& m = model.materials[i];
    const std::string path = at("materials", i);
    const json* mj = materials_json ? &(*materials_json)[i] : nullptr;
    const json* pbr_json = mj ? member(*mj, "pbrMetallicRoughness") : nullptr;
    const auto info = [](const json* parent, const char* key) {
      return parent ? member(*parent, key) : nullptr;
    };
    Material out;
    out.name = m.name;
    const tinygltf::PbrMetallicRoughness& pbr = m.pbrMetallicRoughness;
    out.base_color_factor = to_vec4(pbr.baseColorFactor, glm::vec4(1.0f));
    out.metallic_factor = static_cast<float>(pbr.metallicFactor);
    out.roughness_factor = static_cast<float>(pbr.roughnessFactor);
    out.normal_scale = static_cast<float>(m.normalTexture.scale);
    out.occlusion_strength = static_cast<float>(m.occlusionTexture.strength);
    out.emissive_factor = to_vec3(m.emissiveFactor, glm::vec3(0.0f));
    out.alpha_cutoff = static_cast<float>(m.alphaCutoff);
    out.double_sided = m.doubleSided;
    if (m.alphaMode.empty() || m.alphaMode == "OPAQUE") {
      out.alpha_mode = AlphaMode::opaque;
    } else if (m.alphaMode == "MASK") {
      out.alpha_mode = AlphaMode::mask;
    } else if (m.alphaMode == "BLEND") {
      out.alpha_mode = AlphaMode::blend;
    } else {
      return scene_error(path + ".alphaMode", "unknown alphaMode '" + m.alphaMode + "'");
    }
    out.unlit = extension(mj, "KHR_materials_unlit") != nullptr;
    out.emissive_strength = static_cast<float>(
        json_number(extension(mj, "KHR_materials_emissive_strength"), "emissiveStrength", 1.0));

    struct Slot {
      TextureRef* ref;
      int index;
      int texcoord;
      const json* info_json;
      std::string field;
    };
    const Slot slots[] = {
        {&out.base_color_texture, pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
         info(pbr_json, "baseColorTexture"), path + ".pbrMetallicRoughness.baseColorTexture"},
        {&out.metallic_roughness_texture, pbr.metallicRoughnessTexture.index,
         pbr.metallicRoughnessTexture.texCoord, info(pbr_json, "metallicRoughnessTexture"),
         path + ".pbrMetallicRoughness.metallicRoughnessTexture"},
        {&out.normal_texture, m.normalTexture.index, m.normalTexture.texCoord,
         info(mj, "normalTexture"), path + ".normalTexture"},
        {&out.occlusion_texture, m.occlusionTexture.index, m.occlusionTexture.texCoord,
         info(mj, "occlusionTexture"), path + ".occlusionTexture"},
        {&out.emissive_texture, m.emissiveTexture.index, m.emissiveTexture.texCoord,
         info(mj, "emissiveTexture"), path + ".emissiveTexture"},
    };
    for (const Slot& slot : slots) {
      auto ref =
          texture_ref(slot.index, slot.texcoord, slot.info_json, model, slot.field, scene.warnings);
      if (!ref) return ref.error();
      *slot.ref = *ref;
    }
    scene.materials.push_back(std::move(out));
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Meshes
// ---------------------------------------------------------------------------------------------

struct Budget {
  std::size_t vertices = 0;  // decoded over all primitives
};

Result<std::size_t> accessor_index(const tinygltf::Model& model, int index,
                                   const std::string& field) {
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) {
    return scene_error(field, "accessor " + std::to_string(index) + " does not exist (" +
                                  std::to_string(model.accessors.size()) + " accessors)");
  }
  return static_cast<std::size_t>(index);
}

// Reads a vertex attribute of one of `types`; `count` must match when non-zero.
Result<std::vector<float>> read_attribute(const tinygltf::Model& model, int index,
                                          std::initializer_list<int> types, std::size_t count,
                                          const std::string& field, bool color = false) {
  auto a = accessor_index(model, index, field);
  if (!a) return a.error();
  const tinygltf::Accessor& acc = model.accessors[*a];
  if (std::find(types.begin(), types.end(), acc.type) == types.end()) {
    return scene_error(field,
                       "accessor " + std::to_string(*a) + " has the wrong type for this attribute");
  }
  if (count != 0 && acc.count != count) {
    return scene_error(field, "accessor " + std::to_string(*a) + " has " +
                                  std::to_string(acc.count) + " elements, POSITION has " +
                                  std::to_string(count));
  }
  // Colours are normalized by definition; a missing "normalized" flag is a common mistake.
  const bool force_normalized =
      color && (acc.componentType == kUnsignedByte || acc.componentType == kUnsignedShort);
  return read_floats(model, *a, force_normalized);
}

Result<Primitive> convert_primitive(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                    const std::string& path, const LoadLimits& limits,
                                    Budget& budget) {
  Primitive out;
  if (p.mode < 0 || p.mode > 6) {
    return scene_error(path + ".mode", "mode " + std::to_string(p.mode) + " is not in [0, 6]");
  }
  out.mode = static_cast<PrimitiveMode>(p.mode);
  if (p.material >= 0) {
    if (static_cast<std::size_t>(p.material) >= model.materials.size()) {
      return scene_error(path + ".material",
                         "material " + std::to_string(p.material) + " does not exist (" +
                             std::to_string(model.materials.size()) + " materials)");
    }
    out.material = p.material;
  }
  const std::string attr = path + ".attributes.";
  const int position_index = p.attributes.at("POSITION");
  auto pos_acc = accessor_index(model, position_index, attr + "POSITION");
  if (!pos_acc) return pos_acc.error();
  const std::size_t count = model.accessors[*pos_acc].count;
  if (count > limits.max_vertices || budget.vertices + count > limits.max_vertices) {
    return scene_error(attr + "POSITION",
                       "vertex count would reach " + std::to_string(budget.vertices + count) +
                           ", over max_vertices = " + std::to_string(limits.max_vertices),
                       ErrorCode::limit_exceeded);
  }
  budget.vertices += count;

  auto pos = read_attribute(model, position_index, {TINYGLTF_TYPE_VEC3}, 0, attr + "POSITION");
  if (!pos) return pos.error();
  out.positions.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    out.positions[i] = {(*pos)[3 * i], (*pos)[3 * i + 1], (*pos)[3 * i + 2]};
    if (!std::isfinite(out.positions[i].x) || !std::isfinite(out.positions[i].y) ||
        !std::isfinite(out.positions[i].z)) {
      return scene_error(attr + "POSITION", "vertex " + std::to_string(i) + " is not finite");
    }
  }
  for (const auto& [name, index] : p.attributes) {
    const std::string field = attr + name;
    if (name == "NORMAL") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC3}, count, field);
      if (!v) return v.error();
      out.normals.resize(count);
      for (std::size_t i = 0; i < count; ++i)
        out.normals[i] = {(*v)[3 * i], (*v)[3 * i + 1], (*v)[3 * i + 2]};
    } else if (name == "TANGENT") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC4}, count, field);
      if (!v) return v.error();
      out.tangents.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        out.tangents[i] = {(*v)[4 * i], (*v)[4 * i + 1], (*v)[4 * i + 2], (*v)[4 * i + 3]};
      }
    } else if (name == "TEXCOORD_0" || name == "TEXCOORD_1") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC2}, count, field);
      if (!v) return v.error();
      auto& dst = name == "TEXCOORD_0" ? out.texcoords0 : out.texcoords1;
      dst.resize(count);
      for (std::size_t i = 0; i < count; ++i) dst[i] = {(*v)[2 * i], (*v)[2 * i + 1]};
    } else if (name == "COLOR_0") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, count, field,
                              /*color=*/true);
      if (!v) return v.error();
      const std::size_t nc =
          type_components(model.accessors[static_cast<std::size_t>(index)].type) == 3 ? 3 : 4;
      out.colors0.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const float* c = v->data() + nc * i;
        out.colors0[i] = {c[0], c[1], c[2], nc == 4 ? c[3] : 1.0f};
      }
    } else {
      auto a = accessor_index(model, index, field);  // unused (JOINTS_0, ...), still checked
      if (!a) return a.error();
    }
  }

  if (p.indices >= 0) {
    const std::string field = path + ".indices";
    auto a = accessor_index(model, p.indices, field);
    if (!a) return a.error();
    const tinygltf::Accessor& acc = model.accessors[*a];
    if (acc.type != TINYGLTF_TYPE_SCALAR ||
        (acc.componentType != kUnsignedByte && acc.componentType != kUnsignedShort &&
         acc.componentType != kUnsignedInt)) {
      return scene_error(field, "accessor " + std::to_string(*a) +
                                    " must be a SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or "
                                    "UNSIGNED_INT");
    }
    if (acc.bufferView >= 0) {
      const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
      if (v.byteStride != 0 &&
          v.byteStride != static_cast<std::size_t>(component_size(acc.componentType))) {
        return scene_error(
            at("bufferViews", static_cast<std::size_t>(acc.bufferView)) + ".byteStride",
            "an index bufferView must not be strided");
      }
    }
    std::vector<std::uint32_t> sparse;
    if (acc.sparse.isSparse) {
      auto s = sparse_indices(model, *a);
      if (!s) return s.error();
      sparse = std::move(*s);
    }
    out.indices = read_uints(model, *a, sparse);
    const std::uint32_t restart = acc.componentType == kUnsignedByte    ? 0xffu
                                  : acc.componentType == kUnsignedShort ? 0xffffu
                                                                        : 0xffffffffu;
    for (std::size_t i = 0; i < out.indices.size(); ++i) {
      if (out.indices[i] == restart) {
        return scene_error(field, "indices contain the primitive restart value " +
                                      std::to_string(restart) + " (at element " +
                                      std::to_string(i) + ")");
      }
      if (out.indices[i] >= count) {
        return scene_error(field, "index " + std::to_string(out.indices[i]) + " at element " +
                                      std::to_string(i) + " is not below the vertex count " +
                                      std::to_string(count));
      }
    }
  }
  return out;
}

Status convert_meshes(const tinygltf::Model& model, const LoadLimits& limits, Scene& scene) {
  std::size_t total_primitives = 0;
  for (const tinygltf::Mesh& m : model.meshes) total_primitives += m.primitives.size();
  if (total_primitives > limits.max_primitives) {
    return scene_error("meshes",
                       std::to_string(total_primitives) + " primitives, over max_primitives = " +
                           std::to_string(limits.max_primitives),
                       ErrorCode::limit_exceeded);
  }
  Budget budget;
  bool warned_targets = false;
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const tinygltf::Mesh& src = model.meshes[m];
    Mesh mesh;
    mesh.name = src.name;
    for (std::size_t p = 0; p < src.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = src.primitives[p];
      const std::string path = at(at("meshes", m) + ".primitives", p);
      if (prim.attributes.count("POSITION") == 0) {
        // Still check the references so that malformed files are reported as such.
        for (const auto& [name, index] : prim.attributes) {
          auto a = accessor_index(model, index, path + ".attributes." + name);
          if (!a) return a.error();
        }
        if (prim.indices >= 0) {
          auto a = accessor_index(model, prim.indices, path + ".indices");
          if (!a) return a.error();
        }
        scene.warnings.push_back(path + ": no POSITION attribute; the primitive is skipped");
        continue;
      }
      if (!prim.targets.empty() && !warned_targets) {
        scene.warnings.push_back(path + ": morph targets are not supported; base shape drawn");
        warned_targets = true;
      }
      auto out = convert_primitive(model, prim, path, limits, budget);
      if (!out) return out.error();
      mesh.primitives.push_back(std::move(*out));
    }
    scene.meshes.push_back(std::move(mesh));
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Lights, cameras, node hierarchy
// ---------------------------------------------------------------------------------------------

Result<std::vector<Light>> parse_lights(const json& doc) {
  std::vector<Light> lights;
  const json* ext = extension(&doc, "KHR_lights_punctual");
  if (ext == nullptr) return lights;
  const json* arr = member(*ext, "lights");
  if (arr == nullptr) return lights;
  const std::string base = "extensions.KHR_lights_punctual.lights";
  if (!arr->is_array()) return scene_error(base, "must be an array");
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const json& l = (*arr)[i];
    const std::string path = at(base, i);
    if (!l.is_object()) return scene_error(path, "must be an object");
    Light out;
    const json* type = member(l, "type");
    const std::string t = (type && type->is_string()) ? type->get<std::string>() : "";
    if (t == "directional") {
      out.type = Light::Type::directional;
    } else if (t == "point") {
      out.type = Light::Type::point;
    } else if (t == "spot") {
      out.type = Light::Type::spot;
    } else {
      return scene_error(path + ".type", "light type must be directional, point or spot");
    }
    if (const json* c = member(l, "color"); c && c->is_array() && c->size() == 3) {
      for (int k = 0; k < 3; ++k) {
        if ((*c)[static_cast<std::size_t>(k)].is_number()) {
          out.color[k] = (*c)[static_cast<std::size_t>(k)].get<float>();
        }
      }
    }
    out.intensity = static_cast<float>(json_number(&l, "intensity", 1.0));
    out.range = static_cast<float>(json_number(&l, "range", 0.0));
    if (const json* spot = member(l, "spot")) {
      out.inner_cone_angle = static_cast<float>(json_number(spot, "innerConeAngle", 0.0));
      out.outer_cone_angle = static_cast<float>(json_number(spot, "outerConeAngle", 0.7853981634));
    }
    if (out.intensity < 0.0f || out.range < 0.0f) {
      return scene_error(path, "intensity and range must not be negative");
    }
    lights.push_back(out);
  }
  return lights;
}

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

// Scene numbers are stored as float: finite in the JSON is not enough.
Status check_float_range(double value, const std::string& field) {
  if (std::abs(value) <= static_cast<double>(std::numeric_limits<float>::max())) return {};
  return scene_error(field, "must be a finite number within the 32-bit float range (got " +
                                number_text(value) + ")");
}

glm::mat4 local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::mat4 m(1.0f);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r)
        m[c][r] = static_cast<float>(n.matrix[static_cast<std::size_t>(c * 4 + r)]);
    }
    return m;
  }
  glm::mat4 m(1.0f);
  if (n.translation.size() == 3) m = glm::translate(m, to_vec3(n.translation, glm::vec3(0.0f)));
  if (n.rotation.size() == 4) {
    // Normalized in double after dividing by the largest component: in float, a quaternion
    // like (0, 0, 1e-30, 1e-30) underflows to length 0 and glm quietly makes it the identity.
    // check_node_transform has refused the zero quaternion and non-finite components.
    double big = 0.0;
    for (const double c : n.rotation) big = std::max(big, std::abs(c));
    const glm::dquat q = glm::normalize(
        glm::dquat(n.rotation[3] / big, n.rotation[0] / big, n.rotation[1] / big,
                   n.rotation[2] / big));
    m = m * glm::mat4_cast(glm::quat(q));
  }
  if (n.scale.size() == 3) m = glm::scale(m, to_vec3(n.scale, glm::vec3(1.0f)));
  return m;
}

// Rotation part of a world matrix (scale stripped) as a unit quaternion; in double, since the
// length of a finite float column (scale 1e20) can overflow a float.
glm::quat world_rotation(const glm::mat4& world) {
  glm::dmat3 r{glm::mat3(world)};
  for (int c = 0; c < 3; ++c) {
    const double len = glm::length(r[c]);
    if (len > 0.0) r[c] /= len;
  }
  if (glm::determinant(r) < 0.0) r[2] = -r[2];  // mirrored: keep a proper rotation
  return glm::quat(glm::normalize(glm::quat_cast(r)));
}

// Camera numbers. What glTF 2.0 forbids is refused, not clamped: such a camera has no reading
// its author could have meant, and a guess would render a view nobody asked for. Refused:
// perspective yfov <= 0, znear <= 0, and aspectRatio <= 0 or zfar <= znear where given;
// orthographic xmag or ymag = 0, znear < 0, zfar <= znear; anything beyond the float range.
// yfov >= pi is refused as well (the spec says only SHOULD, but no perspective camera shows half
// a sphere). The one clamp: yfov in [179, 180) degrees is legal glTF yet wider than a request's
// fov_y may be (api/render_request.cpp), and the default view takes the scene camera's yfov, so
// it is narrowed to that bound with a warning rather than refusing a valid file.

// Converts a camera number after checking it is a finite float and that `ok` holds for it;
// `rule` is how the error message states `ok`.
template <class Ok>
Result<float> camera_float(double value, const std::string& field, Ok ok, const std::string& rule) {
  TERRELL_TRY(check_float_range(value, field));
  const auto f = static_cast<float>(value);
  if (!ok(f)) return scene_error(field, rule + " (got " + number_text(value) + ")");
  return f;
}

// `pj` is the camera's "perspective" JSON object: tinygltf reads an absent zfar (infinite) or
// aspectRatio (the image's own) as 0, which an explicit value may not be.
Status read_perspective(const tinygltf::PerspectiveCamera& p, const json* pj,
                        const std::string& base, Camera& out, std::vector<std::string>& warnings) {
  auto yfov = camera_float(
      p.yfov, base + ".yfov", [&](float f) { return f > 0.0f && p.yfov < glm::pi<double>(); },
      "must be in (0, pi) radians");
  if (!yfov) return yfov.error();
  auto znear = camera_float(
      p.znear, base + ".znear", [](float f) { return f > 0.0f; }, "must be greater than 0");
  if (!znear) return znear.error();
  out.yfov = *yfov;
  out.znear = *znear;
  const auto given = [&](const char* key, double value) {
    return pj != nullptr ? member(*pj, key) != nullptr : value != 0.0;
  };
  if (given("zfar", p.zfar)) {
    auto zfar = camera_float(
        p.zfar, base + ".zfar", [&](float f) { return f > out.znear; },
        "must be greater than znear = " + number_text(p.znear));
    if (!zfar) return zfar.error();
    out.zfar = *zfar;
  }
  if (given("aspectRatio", p.aspectRatio)) {
    auto aspect = camera_float(
        p.aspectRatio, base + ".aspectRatio", [](float f) { return f > 0.0f; },
        "must be greater than 0");
    if (!aspect) return aspect.error();
    out.aspect_ratio = *aspect;
  }
  const float widest = std::nextafter(static_cast<float>(glm::radians(179.0)), 0.0f);
  if (out.yfov > widest) {
    warnings.push_back(base + ".yfov: " + number_text(glm::degrees(p.yfov)) +
                       " degrees is wider than a request's fov_y may be; narrowed to 179 degrees");
    out.yfov = widest;
  }
  return {};
}

Status read_orthographic(const tinygltf::OrthographicCamera& o, const std::string& base,
                         Camera& out) {
  const auto nonzero = [](float f) { return f != 0.0f; };
  auto xmag = camera_float(o.xmag, base + ".xmag", nonzero, "must not be 0");
  if (!xmag) return xmag.error();
  auto ymag = camera_float(o.ymag, base + ".ymag", nonzero, "must not be 0");
  if (!ymag) return ymag.error();
  auto znear = camera_float(
      o.znear, base + ".znear", [](float f) { return f >= 0.0f; }, "must not be negative");
  if (!znear) return znear.error();
  auto zfar = camera_float(
      o.zfar, base + ".zfar", [&](float f) { return f > *znear; },
      "must be greater than znear = " + number_text(o.znear));
  if (!zfar) return zfar.error();
  out.xmag = *xmag;
  out.ymag = *ymag;
  out.znear = *znear;
  out.zfar = *zfar;
  return {};
}

// Every camera is checked, used by a node or not, as every accessor is: the file is invalid.
Result<std::vector<Camera>> convert_cameras(const tinygltf::Model& model, const json& doc,
                                            std::vector<std::string>& warnings) {
  std::vector<Camera> cameras;
  const json* arr = member(doc, "cameras");
  for (std::size_t i = 0; i < model.cameras.size(); ++i) {
    const tinygltf::Camera& c = model.cameras[i];
    const std::string path = at("cameras", i);
    const json* cj = (arr != nullptr && arr->is_array() && i < arr->size()) ? &(*arr)[i] : nullptr;
    Camera out;
    out.name = c.name;
    if (c.type == "perspective") {
      out.perspective = true;
      TERRELL_TRY(read_perspective(c.perspective, cj ? member(*cj, "perspective") : nullptr,
                                   path + ".perspective", out, warnings));
    } else if (c.type == "orthographic") {
      out.perspective = false;
      TERRELL_TRY(read_orthographic(c.orthographic, path + ".orthographic", out));
    } else {
      return scene_error(path + ".type", "camera type must be perspective or orthographic");
    }
    cameras.push_back(out);
  }
  return cameras;
}

// A node's own numbers. World matrices are float, so each must be within float range: numbers
// beyond a double (1e309) are refused while parsing, but 1e39 is a double that overflows the
// cast. The zero quaternion is refused too: it names no rotation, and glm would quietly make it
// the identity.
Status check_node_transform(const tinygltf::Node& n, const std::string& path) {
  const struct {
    const char* name;
    const std::vector<double>* values;
    std::size_t size;
  } parts[] = {{"matrix", &n.matrix, 16},
               {"translation", &n.translation, 3},
               {"rotation", &n.rotation, 4},
               {"scale", &n.scale, 3}};
  for (const auto& part : parts) {
    if (part.values->empty()) continue;
    const std::string field = path + "." + part.name;
    if (part.values->size() != part.size) {
      return scene_error(field, "must have " + std::to_string(part.size) + " numbers");
    }
    for (std::size_t k = 0; k < part.size; ++k) {
      TERRELL_TRY(check_float_range((*part.values)[k], at(field, k)));
    }
  }
  if (!n.rotation.empty() &&
      std::all_of(n.rotation.begin(), n.rotation.end(), [](double c) { return c == 0.0; })) {
    return scene_error(path + ".rotation", "must not be the zero quaternion [0, 0, 0, 0]");
  }
  return {};
}

// Finite local transforms can still overflow when composed (a 1e20 scale under another one);
// a non-finite world matrix would put inf or NaN into vertices, bounds and camera poses.
Result<glm::mat4> world_matrix(const glm::mat4& parent, const tinygltf::Node& n,
                               std::size_t index) {
  const glm::mat4 world = parent * local_matrix(n);
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(world[c][r])) {
        return scene_error(at("nodes", index),
                           "the world matrix (the node's transform composed with its ancestors') "
                           "is not finite: it overflows the 32-bit float range");
      }
    }
  }
  return world;
}

// Which node is whose child; checks ranges, two parents, cycles and depth.
Result<std::vector<int>> node_parents(const tinygltf::Model& model, const LoadLimits& limits) {
  const std::size_t n = model.nodes.size();
  std::vector<int> parent(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& children = model.nodes[i].children;
    for (std::size_t k = 0; k < children.size(); ++k) {
      const int c = children[k];
      const std::string field = at(at("nodes", i) + ".children", k);
      if (c < 0 || static_cast<std::size_t>(c) >= n) {
        return scene_error(field, "node " + std::to_string(c) + " does not exist (" +
                                      std::to_string(n) + " nodes)");
      }
      if (static_cast<std::size_t>(c) == i) {
        return scene_error(field, "node " + std::to_string(c) + " is its own child (cycle)");
      }
      if (parent[static_cast<std::size_t>(c)] != -1) {
        return scene_error(field, "node " + std::to_string(c) + " has two parents (nodes " +
                                      std::to_string(parent[static_cast<std::size_t>(c)]) +
                                      " and " + std::to_string(i) + ")");
      }
      parent[static_cast<std::size_t>(c)] = static_cast<int>(i);
    }
  }
  // With at most one parent each, the nodes not reachable from a root lie on (or under) a cycle.
  std::vector<std::size_t> depth(n, 0);
  std::vector<std::size_t> stack;
  for (std::size_t i = 0; i < n; ++i) {
    if (parent[i] == -1) {
      depth[i] = 1;
      stack.push_back(i);
    }
  }
  std::size_t reached = 0;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    ++reached;
    if (depth[i] > limits.max_node_depth) {
      return scene_error(at("nodes", i),
                         "node depth " + std::to_string(depth[i]) +
                             " is over max_node_depth = " + std::to_string(limits.max_node_depth),
                         ErrorCode::limit_exceeded);
    }
    for (const int c : model.nodes[i].children) {
      depth[static_cast<std::size_t>(c)] = depth[i] + 1;
      stack.push_back(static_cast<std::size_t>(c));
    }
  }
  if (reached != n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (depth[i] == 0) {
        return scene_error(at("nodes", i),
                           "the node hierarchy contains a cycle through node " + std::to_string(i));
      }
    }
  }
  return parent;
}

Status build_hierarchy(const tinygltf::Model& model, const json& doc, const LoadOptions& options,
                       const std::vector<Light>& lights, const std::vector<Camera>& cameras,
                       Scene& scene) {
  const LoadLimits& limits = options.limits;
  if (model.nodes.size() > limits.max_nodes) {
    return scene_error("nodes",
                       std::to_string(model.nodes.size()) +
                           " nodes, over max_nodes = " + std::to_string(limits.max_nodes),
                       ErrorCode::limit_exceeded);
  }
  auto parents = node_parents(model, limits);
  if (!parents) return parents.error();
  const json* nodes_json = member(doc, "nodes");

  // Per-node references, all checked up front.
  std::vector<int> node_light(model.nodes.size(), -1);
  bool warned_skin = false;
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    const tinygltf::Node& n = model.nodes[i];
    const std::string path = at("nodes", i);
    if (n.mesh >= 0 && static_cast<std::size_t>(n.mesh) >= model.meshes.size()) {
      return scene_error(path + ".mesh", "mesh " + std::to_string(n.mesh) + " does not exist (" +
                                             std::to_string(model.meshes.size()) + " meshes)");
    }
    if (n.camera >= 0 && static_cast<std::size_t>(n.camera) >= model.cameras.size()) {
      return scene_error(path + ".camera", "camera " + std::to_string(n.camera) +
                                               " does not exist (" +
                                               std::to_string(model.cameras.size()) + " cameras)");
    }
    TERRELL_TRY(check_node_transform(n, path));
    if (n.skin >= 0 && !warned_skin) {
      scene.warnings.push_back(path + ": skins are not supported; the bind pose is drawn");
      warned_skin = true;
    }
    if (const json* lp =
            nodes_json ? extension(&(*nodes_json)[i], "KHR_lights_punctual") : nullptr) {
      const json* l = member(*lp, "light");
      const std::string field = path + ".extensions.KHR_lights_punctual.light";
      if (l == nullptr || l->get<std::uint64_t>() >= lights.size()) {
        return scene_error(field,
                           "light does not exist (" + std::to_string(lights.size()) + " lights)");
      }
      node_light[i] = l->get<int>();
    }
  }

  // Roots of the chosen scene.
  std::vector<int> roots;
  if (options.scene >= 0) {
    if (static_cast<std::size_t>(options.scene) >= model.scenes.size()) {
      return make_error(ErrorCode::not_found,
                        "scene " + std::to_string(options.scene) + " does not exist (" +
                            std::to_string(model.scenes.size()) + " scenes)",
                        "scene");
    }
  }
  int chosen =
      options.scene >= 0 ? options.scene : (model.defaultScene >= 0 ? model.defaultScene : 0);
  if (model.scenes.empty()) {
    chosen = -1;
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
      if ((*parents)[i] == -1) roots.push_back(static_cast<int>(i));
    }
  } else {
    if (static_cast<std::size_t>(chosen) >= model.scenes.size()) {
      return scene_error("scene", "scene " + std::to_string(chosen) + " does not exist (" +
                                      std::to_string(model.scenes.size()) + " scenes)");
    }
    const tinygltf::Scene& s = model.scenes[static_cast<std::size_t>(chosen)];
    scene.name = s.name;
    std::set<int> seen;
    for (std::size_t k = 0; k < s.nodes.size(); ++k) {
      const int r = s.nodes[k];
      const std::string field = at(at("scenes", static_cast<std::size_t>(chosen)) + ".nodes", k);
      if (r < 0 || static_cast<std::size_t>(r) >= model.nodes.size()) {
        return scene_error(field, "node " + std::to_string(r) + " does not exist (" +
                                      std::to_string(model.nodes.size()) + " nodes)");
      }
      if ((*parents)[static_cast<std::size_t>(r)] != -1) {
        return scene_error(field, "node " + std::to_string(r) + " is not a root node");
      }
      if (!seen.insert(r).second)
        return scene_error(field, "node " + std::to_string(r) + " is listed twice");
      roots.push_back(r);
    }
  }

  // Pre-order walk: instances, lights and cameras in scene-graph order.
  struct Item {
    int node;
    glm::mat4 parent_world;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, glm::mat4(1.0f)});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const auto ni = static_cast<std::size_t>(item.node);
    const tinygltf::Node& n = model.nodes[ni];
    auto composed = world_matrix(item.parent_world, n, ni);
    if (!composed) return composed.error();
    const glm::mat4 world = *composed;
    if (n.mesh >= 0 && !scene.meshes[static_cast<std::size_t>(n.mesh)].primitives.empty()) {
      scene.instances.push_back({n.mesh, world, item.node});
    }
    if (n.camera >= 0) {
      Camera cam = cameras[static_cast<std::size_t>(n.camera)];
      cam.position = glm::vec3(world[3]);
      const glm::quat q = world_rotation(world);
      cam.orientation = {q.x, q.y, q.z, q.w};
      cam.node = item.node;
      scene.cameras.push_back(cam);
    }
    if (node_light[ni] >= 0) {
      Light light = lights[static_cast<std::size_t>(node_light[ni])];
      light.position = glm::vec3(world[3]);
      light.direction = glm::normalize(world_rotation(world) * glm::vec3(0.0f, 0.0f, -1.0f));
      scene.lights.push_back(light);
    }
    for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) {
      stack.push_back({*it, world});
    }
  }
  return {};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------

Result<std::string> percent_decode(const std::string& uri) {
  std::string out;
  out.reserve(uri.size());
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] != '%') {
      out += uri[i];
      continue;
    }
    const int hi = i + 1 < uri.size() ? hex_value(uri[i + 1]) : -1;
    const int lo = i + 2 < uri.size() ? hex_value(uri[i + 2]) : -1;
    if (hi < 0 || lo < 0) {
      return make_error(ErrorCode::invalid_scene, "malformed percent escape at offset " +
                                                      std::to_string(i) + " in '" + uri + "'");
    }
    out += static_cast<char>((hi << 4) | lo);
    i += 2;
  }
  return out;
}

Result<std::string> resolve_uri(const FileSet& files, const std::string& uri) {
  if (uri.empty()) return make_error(ErrorCode::invalid_scene, "URI is empty");
  if (is_data_uri(uri)) {
    return make_error(ErrorCode::invalid_scene, "data: URIs are not file names");
  }
  auto decoded = percent_decode(uri);
  if (!decoded) return decoded.error();
  if (const std::string why = unsafe_reason(uri, *decoded); !why.empty()) {
    const bool scheme = why.rfind("names a scheme", 0) == 0;
    return make_error(scheme ? ErrorCode::unsupported : ErrorCode::invalid_scene,
                      "'" + uri + "' " + why);
  }
  // Drop "." segments ("./a.bin" is "a.bin"); everything else is an exact lookup.
  std::string key;
  for (const std::string& segment : split_path(*decoded)) {
    if (segment == ".") continue;
    if (!key.empty()) key += '/';
    key += segment;
  }
  if (files.find(key) == files.end()) {
    return make_error(ErrorCode::not_found, "'" + uri + "' is not among the uploaded files");
  }
  return key;
}

Result<Scene> load_gltf(const FileSet& files, const LoadOptions& options) {
  const LoadLimits& limits = options.limits;
  std::uint64_t total_bytes = 0;
  for (const auto& [name, bytes] : files) total_bytes += bytes.size();
  if (total_bytes > limits.max_total_bytes) {
    return make_error(
        ErrorCode::limit_exceeded,
        "the uploaded files hold " + std::to_string(total_bytes) +
            " bytes, over max_total_bytes = " + std::to_string(limits.max_total_bytes));
  }
  auto main = pick_main_file(files, options);
  if (!main) return main.error();
  if (main->bytes->size() > std::numeric_limits<unsigned int>::max()) {
    return make_error(ErrorCode::limit_exceeded, "the main file is 4 GiB or larger", main->name);
  }

  // 1-2. JSON pre-scan.
  json doc = json::parse(main->json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return json_parse_error(main->json_text, main->name);
  if (!doc.is_object()) {
    return make_error(ErrorCode::invalid_scene,
                      main->name + ": not a glTF JSON document (JSON parse error)", main->name);
  }
  Scene scene;
  TERRELL_TRY(check_extensions(doc, scene.warnings));
  TERRELL_TRY(check_integer_fields(doc));
  auto aliases = check_uris(doc, files);
  if (!aliases) return aliases.error();
  TERRELL_TRY(check_references(doc));

  // 3. tinygltf, confined to the FileSet.
  FsContext fs_ctx{&files, &*aliases};
  tinygltf::Model model;
  ImageContext image_ctx;
  image_ctx.limits = &limits;
  image_ctx.options = &options;
  image_ctx.model = &model;
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(
      {&fs_file_exists, &fs_expand_path, &fs_read_whole_file, &fs_write_whole_file, &fs_ctx});
  loader.SetImageLoader(&load_image, &image_ctx);
  std::string err, warn;
  const bool ok =
      main->binary
          ? loader.LoadBinaryFromMemory(&model, &err, &warn, main->bytes->data(),
                                        static_cast<unsigned int>(main->bytes->size()), "")
          : loader.LoadASCIIFromString(&model, &err, &warn, main->json_text.data(),
                                       static_cast<unsigned int>(main->json_text.size()), "");
  if (image_ctx.error) return *image_ctx.error;
  if (!ok) {
    while (!err.empty() && err.back() == '\n') err.pop_back();
    return make_error(ErrorCode::invalid_scene, main->name + ": tinygltf: " + err, main->name);
  }
  append_lines(warn, "tinygltf: ", scene.warnings);
  scene.warnings.insert(scene.warnings.end(), image_ctx.warnings.begin(), image_ctx.warnings.end());

  const auto stopped = [&] {
    return make_error(ErrorCode::deadline_exceeded,
                      "the request's deadline passed while the scene was loaded", main->name);
  };
  if (options.stop.stop_requested()) return stopped();

  // 4. Validate ranges, then decode.
  TERRELL_TRY(validate_buffer_views(model));
  for (std::size_t i = 0; i < model.accessors.size(); ++i) {
    TERRELL_TRY(validate_accessor(model, i, limits));
  }
  TERRELL_TRY(convert_textures(model, scene));
  TERRELL_TRY(convert_materials(model, doc, scene));
  TERRELL_TRY(convert_meshes(model, limits, scene));
  if (options.stop.stop_requested()) return stopped();
  auto lights = parse_lights(doc);
  if (!lights) return lights.error();

  // 5. Hierarchy.
  auto cameras = convert_cameras(model, doc, scene.warnings);
  if (!cameras) return cameras.error();
  TERRELL_TRY(build_hierarchy(model, doc, options, *lights, *cameras, scene));

  scene.bounds = compute_bounds(scene);
  compute_stats(scene);
  scene.stats.nodes = model.nodes.size();
  scene.stats.bytes = static_cast<std::size_t>(total_bytes);
  if (scene.stats.triangles > limits.max_triangles) {
    return make_error(
        ErrorCode::limit_exceeded,
        "the scene draws " + std::to_string(scene.stats.triangles) +
            " triangles, over max_triangles = " + std::to_string(limits.max_triangles));
  }
  return scene;
}

#undef TERRELL_TRY
#undef TERRELL_TRY_IMPL
#undef TERRELL_CAT
#undef TERRELL_CAT2

}  // namespace terrell::scene
