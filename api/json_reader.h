// Terrell api (internal to the api's readers): typed reads of a parsed document
// (json_document.h), each naming the offending member by its JSON path.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "api/json_document.h"
#include "renderer/core/result.h"

namespace terrell::api {

// A reader that fails sets malformed when the JSON has the wrong shape.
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

  // An integer of the right type beyond int's range is a value we cannot honour: 422.
  static Error too_big(const json& j, const std::string& path) {
    return invalid(path, "does not fit in a 32-bit integer (got " + j.dump() + ")");
  }
};

// A base64 string member decoded into *out, at most max_bytes (413 beyond, checked before
// decoding); not a string or not base64: malformed.
Status read_base64(Reader& rd, const json& value, const std::string& field, std::size_t max_bytes,
                   std::vector<std::uint8_t>* out);

// The entry points' *malformed, when the caller asked for it.
void set_flag(bool* malformed, bool value);

}  // namespace terrell::api
