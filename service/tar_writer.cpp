// Terrell service: the ustar writer (see tar_writer.h).
#include "service/tar_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "service/file_io.h"

namespace terrell::service {

TarWriter::TarWriter(std::filesystem::path path) : path_(std::move(path)) {}

TarWriter::~TarWriter() {
  if (fd_ >= 0) ::close(fd_);
}

Status TarWriter::open() {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) return io_error("cannot create", path_, errno);
  return {};
}

Status TarWriter::add(const std::string& name, const std::uint8_t* data, std::size_t size,
                      std::int64_t mtime) {
  if (name.empty() || name.size() > 100) {
    return make_error(ErrorCode::internal, "tar member name too long: " + name);
  }
  if (size > 077777777777ULL) {
    return make_error(ErrorCode::limit_exceeded, "tar member over 8 GiB: " + name);
  }
  std::array<char, 512> h{};
  std::memcpy(h.data(), name.data(), name.size());
  octal(h.data() + 100, 8, 0644);   // mode
  octal(h.data() + 108, 8, 0);      // uid
  octal(h.data() + 116, 8, 0);      // gid
  octal(h.data() + 124, 12, size);  // size
  octal(h.data() + 136, 12, static_cast<std::uint64_t>(std::max<std::int64_t>(mtime, 0)));
  h[156] = '0';                             // regular file
  std::memcpy(h.data() + 257, "ustar", 6);  // magic + NUL
  h[263] = '0';                             // version "00"
  h[264] = '0';
  std::memset(h.data() + 148, ' ', 8);  // checksum
  unsigned sum = 0;
  for (char c : h) sum += static_cast<unsigned char>(c);
  std::snprintf(h.data() + 148, 8, "%06o", sum);  // 6 digits, NUL; byte 155 stays ' '
  h[155] = ' ';
  if (auto st = put(h.data(), h.size()); !st) return st;
  if (auto st = put(data, size); !st) return st;
  static const std::array<char, 512> kZero{};
  const std::size_t pad = (512 - size % 512) % 512;
  return put(kZero.data(), pad);
}

Status TarWriter::finish() {
  static const std::array<char, 1024> kZero{};
  if (auto st = put(kZero.data(), kZero.size()); !st) return st;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) return io_error("cannot write", path_, errno);
  return {};
}

void TarWriter::octal(char* field, std::size_t width, std::uint64_t value) {
  for (std::size_t i = width - 1; i-- > 0;) {
    field[i] = static_cast<char>('0' + (value & 7u));
    value >>= 3;
  }
  field[width - 1] = '\0';
}

Status TarWriter::put(const void* data, std::size_t size) {
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error("cannot write", path_, errno);
    }
    p += n;
    size -= static_cast<std::size_t>(n);
    written_ += static_cast<std::uint64_t>(n);
  }
  return {};
}

}  // namespace terrell::service
