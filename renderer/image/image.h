// Terrell image: pixel buffers, PNG/EXR encoding to memory and decoding (OpenImageIO), and
// the comparisons the tests and goldens use. Rows are stored top to bottom.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "renderer/core/result.h"

namespace terrell::image {

// 8-bit image, sRGB-encoded colour (what PNG stores). channels is 3 or 4.
struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 4;
  std::vector<std::uint8_t> pixels;  // width * height * channels, rows top to bottom
  std::uint8_t* row(int y) {
    return pixels.data() + static_cast<std::size_t>(y) * width * channels;
  }
  const std::uint8_t* row(int y) const {
    return pixels.data() + static_cast<std::size_t>(y) * width * channels;
  }
};

// Float image, linear colour (what EXR stores). channels is 1..5 (3 = RGB, 4 = RGBA, 5 = RGBA + one
// named extra channel).
struct ImageF {
  int width = 0;
  int height = 0;
  int channels = 4;
  std::vector<float> pixels;  // width * height * channels, rows top to bottom
};

struct PngOptions {
  int compression_level = 1;  // zlib 0..9; 1 is several times faster than OIIO's default 6
  bool alpha = false;         // write RGBA instead of RGB
};

struct ExrOptions {
  bool half = true;  // half (true) or float (false) channels
  std::string compression =
      "zip";           // OpenEXR compression: none, rle, zip, zips, piz, pxr24, b44, dwaa
  bool alpha = false;  // write RGBA instead of RGB
  std::string extra_channel = "D";  // the name of a fifth channel (ImageF::channels == 5)
};

// Whether OpenEXR (through OpenImageIO) knows this compression name (ExrOptions::compression).
bool is_exr_compression(std::string_view name);

Result<std::vector<std::uint8_t>> encode_png(const Image8& image, const PngOptions& options = {});
Result<std::vector<std::uint8_t>> encode_exr(const ImageF& image, const ExrOptions& options = {});

// Decodes any format OpenImageIO reads (PNG, EXR, JPEG, ...) from memory.
Result<Image8> decode8(const std::vector<std::uint8_t>& bytes);  // converted to 8 bit
// As float, no colour conversion; max_pixels > 0 refuses larger images before decoding. With
// channel_names, up to 5 channels are kept (RGBA + an extra one) and their names returned.
Result<ImageF> decodef(const std::vector<std::uint8_t>& bytes, long long max_pixels = 0,
                       std::vector<std::string>* channel_names = nullptr);

Result<Image8> read8(const std::string& path);
Status write_file(const std::string& path, const std::vector<std::uint8_t>& bytes);

// sRGB transfer functions (IEC 61966-2-1), per channel value in [0, 1].
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);

// Comparison of two 8-bit images of the same size and channel count.
struct Comparison {
  bool same_size = false;
  double psnr_db = 0.0;        // over all channels; +infinity when identical
  int max_abs_diff = 0;        // largest per-channel difference, 0..255
  double fraction_over = 0.0;  // fraction of pixels with any channel differing by > tolerance
  int tolerance = 0;           // the tolerance fraction_over was counted with
};
Comparison compare(const Image8& a, const Image8& b, int tolerance = 5);

// Box-filters an sRGB-encoded image by an integer factor k in linear light (supersampled
// references); the size is floor(size / k).
Image8 downsample(const Image8& image, int k);

// A visual diff: |a - b| per channel, scaled by `gain` and clamped, opaque.
Image8 diff_image(const Image8& a, const Image8& b, int gain = 8);

// Golden check used by tests: passes when sizes match, at most `max_fraction` of pixels exceed
// `tolerance` and PSNR >= min_psnr_db. On failure writes <out_prefix>.actual.png and
// <out_prefix>.diff.png and returns an error describing the numbers.
struct GoldenTolerance {
  int tolerance = 5;
  double max_fraction = 0.001;
  double min_psnr_db = 40.0;
};
Status check_golden(const Image8& actual, const std::string& golden_path,
                    const std::string& out_prefix, const GoldenTolerance& tol = {});

}  // namespace terrell::image
