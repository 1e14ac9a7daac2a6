// Terrell api: base64 (see base64.h).
#include "api/base64.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace terrell::api {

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

std::size_t base64_decoded_size(const std::string& text) {
  std::size_t n = text.size();
  for (int i = 0; i < 2 && n > 0 && text[n - 1] == '='; ++i) --n;
  return n / 4 * 3 + (n % 4 == 0 ? 0 : n % 4 - 1);
}

}  // namespace terrell::api
