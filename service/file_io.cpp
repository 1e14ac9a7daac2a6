// Terrell service: whole files through POSIX calls (see file_io.h).
#include "service/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>
#include <vector>

namespace terrell::service {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

}  // namespace

Error io_error(const std::string& what, const fs::path& path, int e) {
  std::cerr << "terrell: " << what << " '" << path.string() << "': " << errno_text(e) << "\n";
  return make_error(ErrorCode::io, what + ": " + errno_text(e));
}

Status write_file(const fs::path& path, const void* data, std::size_t size, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error("cannot create", path, errno);
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return io_error("cannot write", path, e);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (sync && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    return io_error("cannot write", path, e);
  }
  if (::close(fd) != 0) return io_error("cannot write", path, errno);
  return {};
}

Status write_file(const fs::path& path, const std::string& text, bool sync) {
  return write_file(path, text.data(), text.size(), sync);
}

Status write_file_atomic(const fs::path& path, const void* data, std::size_t size, bool sync) {
  fs::path tmp = path;
  tmp += ".tmp";
  if (auto st = write_file(tmp, data, size, sync); !st) {
    ::unlink(tmp.c_str());
    return st;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return io_error("cannot rename into", path, e);
  }
  return {};
}

Status write_file_atomic(const fs::path& path, const std::string& text, bool sync) {
  return write_file_atomic(path, text.data(), text.size(), sync);
}

Result<std::vector<std::uint8_t>> read_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) {
      return make_error(ErrorCode::not_found, "'" + path.filename().string() + "' does not exist");
    }
    return io_error("cannot read", path, e);
  }
  std::vector<std::uint8_t> out;
  std::array<char, 1 << 16> buf;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return io_error("cannot read", path, e);
    }
    if (n == 0) break;
    out.insert(out.end(), buf.data(), buf.data() + n);
  }
  ::close(fd);
  return out;
}

Result<std::string> read_file_text(const fs::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  return std::string(bytes->begin(), bytes->end());
}

std::uint64_t folder_bytes(const fs::path& dir) {
  std::uint64_t total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e;
    if (it->symlink_status(e).type() != fs::file_type::regular) continue;
    const std::uintmax_t size = it->file_size(e);
    if (!e) total += size;
  }
  return total;
}

std::uint64_t file_bytes(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

void sync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}
}  // namespace terrell::service
