// Terrell service: whole files through POSIX calls (see file_io.h).
#include "service/file_io.h"

#include <fcntl.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace terrell::service {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

// What a file that is not a regular one is, for the error.
const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// The kernel's pseudo file systems: their files are made up on read, report size 0, and some
// block (/proc/kmsg) or have effects when read.
const char* pseudo_file_system(const struct statfs& fs) {
  struct Pseudo {
    unsigned long magic;
    const char* name;
  };
  static constexpr Pseudo kPseudo[] = {
      {PROC_SUPER_MAGIC, "procfs"},       {SYSFS_MAGIC, "sysfs"},
      {DEBUGFS_MAGIC, "debugfs"},         {TRACEFS_MAGIC, "tracefs"},
      {SECURITYFS_MAGIC, "securityfs"},   {CGROUP_SUPER_MAGIC, "cgroupfs"},
      {CGROUP2_SUPER_MAGIC, "cgroup2fs"}, {BPF_FS_MAGIC, "bpffs"},
      {PSTOREFS_MAGIC, "pstorefs"},       {EFIVARFS_MAGIC, "efivarfs"},
      {DEVPTS_SUPER_MAGIC, "devpts"},
  };
  for (const Pseudo& p : kPseudo) {
    if (static_cast<unsigned long>(fs.f_type) == p.magic) return p.name;
  }
  return nullptr;
}

// Reads exactly `size` bytes (fewer if the file shrank), then makes sure nothing follows.
Result<std::vector<std::uint8_t>> read_known_size(int fd, std::uint64_t size) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(size));
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return make_error(ErrorCode::io, "cannot read: " + errno_text(errno));
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  char probe = 0;
  ssize_t n = 0;
  do {
    n = ::read(fd, &probe, 1);
  } while (n < 0 && errno == EINTR);
  if (n != 0) {
    return make_error(ErrorCode::io, "holds more than its size of " + std::to_string(size) +
                                         " bytes said (a pseudo file, or a file being written)");
  }
  return out;
}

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
  std::vector<char> buf(1 << 16);  // on the heap: civetweb's threads have small stacks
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

Result<std::vector<std::uint8_t>> read_regular_file(const fs::path& path, std::uint64_t max_bytes) {
  // What the file is, checked on the path before it is opened (opening some pseudo files has
  // effects: /proc/kmsg), then again on the open descriptor (the path may have been swapped).
  struct stat st {};
  struct statfs sfs {};
  const auto refusal = [&]() -> std::optional<Error> {
    if (!S_ISREG(st.st_mode)) {
      return make_error(ErrorCode::io, std::string("is ") + kind_of(st.st_mode) +
                                           ", not a regular file: not read");
    }
    if (const char* pseudo = pseudo_file_system(sfs)) {
      return make_error(ErrorCode::io, std::string("is on the kernel's ") + pseudo +
                                           ", not a file of data: not read");
    }
    return std::nullopt;
  };
  if (::stat(path.c_str(), &st) != 0) {
    const int e = errno;
    if (e == ENOENT) return make_error(ErrorCode::not_found, "does not exist");
    return make_error(ErrorCode::io, "cannot read: " + errno_text(e));
  }
  if (!S_ISREG(st.st_mode) || ::statfs(path.c_str(), &sfs) == 0) {
    if (auto no = refusal()) return *no;
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return make_error(ErrorCode::io, "cannot open: " + errno_text(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0 || ::fstatfs(fd, &sfs) != 0) {
    return make_error(ErrorCode::io, "cannot read: " + errno_text(errno));
  }
  if (auto no = refusal()) return *no;
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) {
    return make_error(
        ErrorCode::limit_exceeded,
        "is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(max_bytes));
  }
  return read_known_size(fd, size);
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
