// Terrell scene loader, internal: errors that name a glTF path (Error::field, e.g.
// "accessors[2].sparse"), and TERRELL_TRY, which returns the error of a failed Status or Result.
#pragma once

#include <cstddef>
#include <string>

#include "renderer/core/result.h"

namespace terrell::scene::detail {

// "field: message" with `field` in Error::field; just `message` when there is no field.
inline Error scene_error(const std::string& field, const std::string& message,
                         ErrorCode code = ErrorCode::invalid_scene) {
  return make_error(code, field.empty() ? message : field + ": " + message, field);
}

// The path of element i of the array at `base`: "base[i]".
inline std::string at(const std::string& base, std::size_t i) {
  return base + "[" + std::to_string(i) + "]";
}

}  // namespace terrell::scene::detail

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
