// Terrell service: a minimal POSIX ustar writer, for a batch's archive: 512-byte headers with
// octal fields and a checksum, file data padded to 512 bytes, two zero blocks at the end. Names
// up to 100 bytes (ours are short).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "renderer/core/result.h"

namespace terrell::service {

class TarWriter {
 public:
  explicit TarWriter(std::filesystem::path path);
  ~TarWriter();
  TarWriter(const TarWriter&) = delete;
  TarWriter& operator=(const TarWriter&) = delete;

  // Creates (or truncates) the file.
  Status open();
  // One regular file, mode 0644.
  Status add(const std::string& name, const std::uint8_t* data, std::size_t size,
             std::int64_t mtime);
  // The end-of-archive blocks; closes the file.
  Status finish();

  std::uint64_t written() const { return written_; }

  // The bytes a member of `size` bytes takes in the archive, and the end-of-archive blocks.
  static std::uint64_t member_bytes(std::uint64_t size) { return 512 + (size + 511) / 512 * 512; }
  static constexpr std::uint64_t kEndBytes = 1024;

 private:
  // `width` bytes: width-1 zero-padded octal digits and a NUL.
  static void octal(char* field, std::size_t width, std::uint64_t value);
  Status put(const void* data, std::size_t size);

  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t written_ = 0;
};

}  // namespace terrell::service
