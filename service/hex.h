// Terrell service: bytes as lower-case hex digits (digests in ids and principals).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace terrell::service {

inline std::string to_hex(const std::uint8_t* bytes, std::size_t n) {
  static const char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    out += kDigits[bytes[i] >> 4];
    out += kDigits[bytes[i] & 0xFu];
  }
  return out;
}

}  // namespace terrell::service
