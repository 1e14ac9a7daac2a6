// Terrell service: the ustar stream (see tar_stream.h).
#include "service/tar_stream.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <utility>

namespace terrell::service {

namespace {

// `width` bytes: width-1 zero-padded octal digits and a NUL.
void octal(char* field, std::size_t width, std::uint64_t value) {
  for (std::size_t i = width - 1; i-- > 0;) {
    field[i] = static_cast<char>('0' + (value & 7u));
    value >>= 3;
  }
  field[width - 1] = '\0';
}

std::string padding(std::uint64_t size) {
  return std::string(static_cast<std::size_t>((512 - size % 512) % 512), '\0');
}

}  // namespace

Result<std::string> TarStream::header(const std::string& name, std::uint64_t size,
                                      std::int64_t mtime) {
  if (name.empty() || name.size() > 100) {
    return make_error(ErrorCode::internal, "tar member name too long: " + name);
  }
  if (size > 077777777777ULL) {
    return make_error(ErrorCode::limit_exceeded, "tar member over 8 GiB: " + name);
  }
  std::string h(512, '\0');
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
  return h;
}

Status TarStream::add_file(const std::string& name, const std::filesystem::path& path,
                           std::uint64_t size, std::int64_t mtime) {
  auto h = header(name, size, mtime);
  if (!h) return h.error();
  parts_.push_back(BodyPart{std::move(*h), {}, 0});
  parts_.push_back(BodyPart{{}, path, size});
  parts_.push_back(BodyPart{padding(size), {}, 0});
  return {};
}

Status TarStream::add_bytes(const std::string& name, std::string data, std::int64_t mtime) {
  auto h = header(name, data.size(), mtime);
  if (!h) return h.error();
  const std::uint64_t size = data.size();
  parts_.push_back(BodyPart{std::move(*h) + std::move(data) + padding(size), {}, 0});
  return {};
}

std::vector<BodyPart> TarStream::finish() && {
  parts_.push_back(BodyPart{std::string(1024, '\0'), {}, 0});
  return std::move(parts_);
}

}  // namespace terrell::service
