// Terrell core: enum <-> name tables. Each enum that users name (methods, tone maps,
// projections, ...) has one table of {value, name}; parsing, printing and the error message
// that lists the accepted names all come from it.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "renderer/core/result.h"

namespace terrell {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

// "'a', 'b' or 'c'": the names of a table, quoted, for error messages.
template <class E, std::size_t N>
std::string quoted_names(const std::array<EnumName<E>, N>& table) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) out += i + 1 == N ? " or " : ", ";
    out += "'";
    out += table[i].name;
    out += "'";
  }
  return out;
}

// The value's name, or `fallback` for a value the table does not list.
template <class E, std::size_t N>
const char* enum_name(const std::array<EnumName<E>, N>& table, E value,
                      const char* fallback = "unknown") {
  for (const auto& e : table) {
    if (e.value == value) return e.name;
  }
  return fallback;
}

// The value named `name`; else invalid_argument "<what> must be 'a', 'b' or 'c' (got 'x')" on
// `field`.
template <class E, std::size_t N>
Result<E> parse_enum(const std::array<EnumName<E>, N>& table, std::string_view name,
                     const char* what, const char* field) {
  for (const auto& e : table) {
    if (name == e.name) return e.value;
  }
  return make_error(
      ErrorCode::invalid_argument,
      std::string(what) + " must be " + quoted_names(table) + " (got '" + std::string(name) + "')",
      field);
}

}  // namespace terrell
