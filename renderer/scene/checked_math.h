// Terrell scene loader, internal: unsigned 64-bit addition and multiplication that report
// overflow, for byte ranges computed from numbers in the file.
#pragma once

#include <cstdint>

namespace terrell::scene::detail {

// Each stores a op b in `out` and returns false when it overflows.
inline bool checked_add(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_add_overflow(a, b, &out);
}
inline bool checked_mul(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

}  // namespace terrell::scene::detail
