// Terrell service: a POSIX ustar archive as a list of body parts (body_part.h), for a
// batch's archive: streamed to the client from the frames on disk, never written as a whole.
// 512-byte headers with octal fields and a checksum, member data padded to 512 bytes, two zero
// blocks at the end. Names up to 100 bytes (ours are short).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "service/body_part.h"

namespace terrell::service {

class TarStream {
 public:
  // A member whose data is the file `path` of `size` bytes (read when the body is sent).
  Status add_file(const std::string& name, const std::filesystem::path& path, std::uint64_t size,
                  std::int64_t mtime);
  // A member whose data is `data`.
  Status add_bytes(const std::string& name, std::string data, std::int64_t mtime);
  // The parts, with the end-of-archive blocks.
  std::vector<BodyPart> finish() &&;

  // A member's 512-byte header.
  static Result<std::string> header(const std::string& name, std::uint64_t size,
                                    std::int64_t mtime);

 private:
  std::vector<BodyPart> parts_;
};

}  // namespace terrell::service
