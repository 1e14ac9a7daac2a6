// Terrell fuzz target: image decoding through OpenImageIO from memory (PNG, EXR, JPEG, ... by
// signature, else probed), as 8-bit and as float.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "renderer/image/image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> bytes(data, data + size);
  if (auto a = terrell::image::decode8(bytes)) {
    if (a->pixels.size() != static_cast<std::size_t>(a->width) * static_cast<std::size_t>(a->height) *
                                static_cast<std::size_t>(a->channels)) {
      __builtin_trap();  // the decoder's own promise
    }
  }
  (void)terrell::image::decodef(bytes);
  return 0;
}
