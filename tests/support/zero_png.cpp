// Terrell test support: the zero PNG (see zero_png.h).
#include "tests/support/zero_png.h"

#include <zlib.h>

namespace terrell::testing {

std::string zero_png(std::uint32_t width, std::uint32_t height) {
  auto be32 = [](std::string& s, std::uint32_t v) {
    for (int i = 3; i >= 0; --i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  auto chunk = [&](std::string& png, const char* type, const std::string& payload) {
    be32(png, static_cast<std::uint32_t>(payload.size()));
    const std::string body = std::string(type, 4) + payload;
    png += body;
    be32(png, static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                                               static_cast<uInt>(body.size()))));
  };
  std::string png("\x89PNG\r\n\x1a\n", 8), ihdr;
  be32(ihdr, width);
  be32(ihdr, height);
  ihdr += std::string("\x01\x00\x00\x00\x00", 5);  // 1 bit, grey, deflate, filter 0, no interlace
  chunk(png, "IHDR", ihdr);
  const std::string raw(static_cast<std::size_t>(height) * (1 + (width + 7) / 8), '\0');
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(size, '\0');
  compress2(reinterpret_cast<Bytef*>(packed.data()), &size,
            reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()), 9);
  packed.resize(size);
  chunk(png, "IDAT", packed);
  chunk(png, "IEND", "");
  return png;
}

}  // namespace terrell::testing
