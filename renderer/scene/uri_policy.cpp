// Terrell scene loader: glTF URIs -> FileSet keys (see uri_policy.h and loader.h).

#include "renderer/scene/uri_policy.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene {

namespace {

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

}  // namespace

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

Result<std::string> uri_to_key(const std::string& uri) {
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
  if (key.empty()) return make_error(ErrorCode::invalid_scene, "'" + uri + "' names no file");
  return key;
}

Result<std::string> resolve_uri(const FileSet& files, const std::string& uri) {
  auto key = uri_to_key(uri);
  if (!key) return key.error();
  if (files.find(*key) == files.end()) {
    return make_error(ErrorCode::not_found, "'" + uri + "' is not among the uploaded files");
  }
  return key;
}

namespace detail {

Result<std::vector<FileReference>> external_references(const json& doc) {
  std::vector<FileReference> refs;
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
      auto key = uri_to_key(uri);
      if (!key) {
        const Error& e = key.error();
        return make_error(e.code, field + " " + e.message, field);
      }
      refs.push_back({*key, uri, field});
    }
  }
  return refs;
}

Result<std::map<std::string, std::string>> check_uris(const json& doc, const FileSet& files) {
  auto refs = external_references(doc);
  if (!refs) return refs.error();
  std::map<std::string, std::string> aliases;
  for (const FileReference& r : *refs) {
    if (files.find(r.key) == files.end()) {
      return make_error(ErrorCode::not_found,
                        r.field + " '" + r.uri + "' is not among the uploaded files", r.field);
    }
    const std::string tiny_name = tinygltf_decode(r.uri);
    const auto [it, inserted] = aliases.emplace(tiny_name, r.key);
    if (!inserted && it->second != r.key) {
      return scene_error(r.field, "URI '" + r.uri + "' is ambiguous with another URI in the file");
    }
  }
  return aliases;
}

}  // namespace detail

}  // namespace terrell::scene
