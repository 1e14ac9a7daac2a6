// Terrell service: a piece of an HTTP answer's body that is streamed when it is sent.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace terrell::service {

// `bytes`, or else `file_bytes` bytes of the file `file`, read when the body is sent (a file
// that turns out shorter ends the connection early).
struct BodyPart {
  std::string bytes;
  std::filesystem::path file;
  std::uint64_t file_bytes = 0;
  std::uint64_t size() const { return file.empty() ? bytes.size() : file_bytes; }
};

}  // namespace terrell::service
