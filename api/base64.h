// Terrell api: standard base64 (RFC 4648 alphabet "A-Za-z0-9+/"), for "glb_base64",
// "environment_base64" and the JSON render response's "image_base64".
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "renderer/core/result.h"

namespace terrell::api {

// Decoding accepts the text with or without its '=' padding and rejects anything else
// (whitespace, the URL-safe alphabet, stray padding, non-zero trailing bits).
Result<std::vector<std::uint8_t>> decode_base64(const std::string& text);
std::string encode_base64(const std::vector<std::uint8_t>& bytes);

// What decode_base64(text) gives for valid text, without decoding.
std::size_t base64_decoded_size(const std::string& text);

}  // namespace terrell::api
