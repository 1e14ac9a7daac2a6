// Terrell test support: a small PNG that decodes to a large image (a "texture bomb"), for
// tests of the limits and budgets that must hold before decoding.
#pragma once

#include <cstdint>
#include <string>

namespace terrell::testing {

// A PNG of width x height 1-bit grey pixels, all zero: a few KB (8192^2: about 10 KB) that
// decode to width*height*4 bytes of RGBA8.
std::string zero_png(std::uint32_t width, std::uint32_t height);

}  // namespace terrell::testing
