// Terrell service: a batch's folder on disk (see batch_folder.h).
#include "service/batch_folder.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

#include "service/file_io.h"

namespace terrell::service {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxIdLength = 64;

}  // namespace

std::string marker_text(std::string state, std::uint64_t bytes) {
  std::replace(state.begin(), state.end(), '\n', ' ');
  std::replace(state.begin(), state.end(), '\r', ' ');
  return state + "\nbytes " + std::to_string(bytes) + "\n";
}

StateMarker read_marker(const fs::path& dir) {
  StateMarker m;
  const fs::path path = dir / "state";
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return m;
  auto text = read_file_text(path);
  if (!text) return m;
  m.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  m.own_bytes = text->size();
  if (const std::size_t at = text->find("\nbytes "); at != std::string::npos) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(text->c_str() + at + 7, &end, 10);
    if (end != text->c_str() + at + 7 && (*end == '\n' || *end == '\0')) m.bytes = n;
    text->resize(at + 1);
  }
  if (text->rfind("done", 0) == 0) {
    m.kind = Marker::done;
  } else if (text->rfind("cancelled", 0) == 0) {
    m.kind = Marker::cancelled;
  } else if (text->rfind("deleted", 0) == 0) {
    m.kind = Marker::deleted;
  } else {
    m.kind = Marker::failed;
    m.reason = *text;
    if (m.reason.rfind("failed: ", 0) == 0) m.reason = m.reason.substr(8);
    while (!m.reason.empty() && (m.reason.back() == '\n' || m.reason.back() == '\r')) {
      m.reason.pop_back();
    }
  }
  return m;
}
std::uint64_t finished_bytes(const fs::path& dir, const StateMarker& marker) {
  if (!marker.bytes) return folder_bytes(dir);
  return *marker.bytes + marker.own_bytes + file_bytes(dir / "archive.tar");
}

std::uint64_t content_bytes(const fs::path& dir) {
  const std::uint64_t all = folder_bytes(dir);
  const std::uint64_t skip = file_bytes(dir / "state") + file_bytes(dir / "archive.tar");
  return all - std::min(all, skip);
}

bool has_suffix(const std::string& name, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
}

std::string new_id() {
  std::random_device rd;
  static const char* const kHex = "0123456789abcdef";
  std::string id = "b-";
  for (int i = 0; i < 4; ++i) {
    std::uint32_t v = rd();
    for (int k = 0; k < 8; ++k) {
      id += kHex[v & 0xFu];
      v >>= 4;
    }
  }
  return id;
}

bool valid_id(const std::string& id) {
  if (id.size() < 3 || id.size() > kMaxIdLength || id.compare(0, 2, "b-") != 0) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || c == '-';
  });
}

bool safe_key(const std::string& key) {
  if (key.empty() || key.size() > 1024 || key.front() == '/') return false;
  for (char c : key) {
    if (c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t slash = key.find('/', start);
    const std::string part =
        key.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty() || part == "." || part == "..") return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

std::string frame_name(std::size_t n, api::ImageFormat format) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.%s", n, api::to_string(format));
  return buf;
}

std::string frame_json_name(std::size_t n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.json", n);
  return buf;
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace terrell::service
