// Terrell image tests: PNG/EXR round trips through memory, decoding of bad input, the sRGB
// transfer functions, image comparison and the golden check.
#include "renderer/image/image.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace terrell::image {
namespace {

namespace fs = std::filesystem;

// A deterministic gradient with every channel distinct, covering 0 and 255.
Image8 gradient8(int width, int height, int channels) {
  Image8 image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.pixels.resize(static_cast<std::size_t>(width) * height * channels);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* px = image.row(y) + static_cast<std::size_t>(x) * channels;
      px[0] = static_cast<std::uint8_t>(x * 255 / (width - 1));
      px[1] = static_cast<std::uint8_t>(y * 255 / (height - 1));
      px[2] = static_cast<std::uint8_t>((x * 7 + y * 13) % 256);
      if (channels == 4) px[3] = static_cast<std::uint8_t>((x + y * width) * 37 % 256);
    }
  }
  return image;
}

ImageF values_f(int channels) {
  static const float kValues[] = {0.0f, 0.5f, 1.0f, 3.75f, 100.0f, 0.125f, 2.0f, 0.0625f};
  ImageF image;
  image.width = 4;
  image.height = 3;
  image.channels = channels;
  image.pixels.resize(static_cast<std::size_t>(image.width) * image.height * channels);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = kValues[i % 8];
  return image;
}

std::string out_path(const std::string& name) { return testing::output_dir() + "/" + name; }

TEST(ImagePng, RoundTripRgbExact) {
  const Image8 src = gradient8(37, 23, 3);
  auto png = encode_png(src);
  ASSERT_TRUE(png) << png.error().message;
  auto back = decode8(*png);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width, src.width);
  EXPECT_EQ(back->height, src.height);
  EXPECT_EQ(back->channels, 3);
  EXPECT_EQ(back->pixels, src.pixels);
}

TEST(ImagePng, RoundTripRgbaExactWithStraightAlpha) {
  const Image8 src = gradient8(31, 17, 4);  // includes alpha 0 with nonzero colour
  PngOptions options;
  options.alpha = true;
  auto png = encode_png(src, options);
  ASSERT_TRUE(png) << png.error().message;
  auto back = decode8(*png);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->channels, 4);
  EXPECT_EQ(back->pixels, src.pixels);
}

TEST(ImagePng, AlphaDroppedByDefault) {
  const Image8 src = gradient8(8, 8, 4);
  auto png = encode_png(src);
  ASSERT_TRUE(png) << png.error().message;
  auto back = decode8(*png);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->channels, 3);
  for (std::size_t i = 0; i < 64; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      ASSERT_EQ(back->pixels[i * 3 + c], src.pixels[i * 4 + c]) << "pixel " << i;
    }
  }
}

TEST(ImagePng, RgbWithAlphaOptionIsOpaque) {
  const Image8 src = gradient8(5, 4, 3);
  PngOptions options;
  options.alpha = true;
  auto png = encode_png(src, options);
  ASSERT_TRUE(png) << png.error().message;
  auto back = decode8(*png);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->channels, 4);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(back->pixels[i * 4 + 3], 255);
}

TEST(ImagePng, SignatureBytes) {
  auto png = encode_png(gradient8(4, 4, 3));
  ASSERT_TRUE(png) << png.error().message;
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ASSERT_GE(png->size(), signature.size());
  EXPECT_TRUE(std::equal(signature.begin(), signature.end(), png->begin()));
}

TEST(ImagePng, CompressionLevelsDecodeIdentically) {
  const Image8 src = gradient8(128, 96, 3);
  PngOptions fast;
  fast.compression_level = 1;
  PngOptions small;
  small.compression_level = 9;
  auto a = encode_png(src, fast);
  auto b = encode_png(src, small);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_LE(b->size(), a->size());
  auto da = decode8(*a);
  auto db = decode8(*b);
  ASSERT_TRUE(da && db);
  EXPECT_EQ(da->pixels, src.pixels);
  EXPECT_EQ(db->pixels, src.pixels);
}

// The filter-type byte in front of each row of a PNG (PNG spec 9.2), from its inflated IDAT
// chunks; empty when the file cannot be read that way.
std::vector<int> png_row_filters(const std::vector<std::uint8_t>& png, int width, int height,
                                 int channels) {
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t{png[at]} << 24) | (std::uint32_t{png[at + 1]} << 16) |
           (std::uint32_t{png[at + 2]} << 8) | std::uint32_t{png[at + 3]};
  };
  std::vector<std::uint8_t> idat;
  for (std::size_t at = 8; at + 8 <= png.size();) {
    const std::size_t len = be32(at);
    if (at + 12 + len > png.size()) return {};
    if (std::string(png.begin() + static_cast<long>(at) + 4,
                    png.begin() + static_cast<long>(at) + 8) == "IDAT")
      idat.insert(idat.end(), png.begin() + static_cast<long>(at) + 8,
                  png.begin() + static_cast<long>(at + 8 + len));
    at += 12 + len;
  }
  const std::size_t stride =
      1 + static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  std::vector<std::uint8_t> raw(stride * static_cast<std::size_t>(height));
  uLongf raw_len = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &raw_len, idat.data(), static_cast<uLong>(idat.size())) != Z_OK ||
      raw_len != raw.size())
    return {};
  std::vector<int> filters;
  for (int y = 0; y < height; ++y) filters.push_back(raw[static_cast<std::size_t>(y) * stride]);
  return filters;
}

// Fast levels skip libpng's per-row trial of all five filters (the encode's largest cost on
// rendered frames): every row is written unfiltered. Level 9 may filter.
TEST(ImagePng, FastLevelsWriteUnfilteredRows) {
  const Image8 src = gradient8(64, 48, 3);
  for (int level : {0, 1, 5}) {
    PngOptions o;
    o.compression_level = level;
    auto png = encode_png(src, o);
    ASSERT_TRUE(png) << png.error().message;
    const std::vector<int> filters = png_row_filters(*png, 64, 48, 3);
    ASSERT_EQ(filters.size(), 48u) << "level " << level;
    for (int f : filters) EXPECT_EQ(f, 0) << "level " << level;
  }
  PngOptions best;
  best.compression_level = 9;
  auto png = encode_png(src, best);
  ASSERT_TRUE(png);
  const std::vector<int> filters = png_row_filters(*png, 64, 48, 3);
  ASSERT_EQ(filters.size(), 48u);
  int filtered = 0;
  for (int f : filters) filtered += f != 0 ? 1 : 0;
  EXPECT_GT(filtered, 0) << "a gradient should get row filters from libpng's adaptive choice";
}

TEST(ImagePng, EncodingIsDeterministic) {
  const Image8 src = gradient8(16, 16, 4);
  auto a = encode_png(src);
  auto b = encode_png(src);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
}

TEST(ImagePng, RejectsBadInput) {
  Image8 bad = gradient8(4, 4, 3);
  bad.pixels.pop_back();
  auto r = encode_png(bad);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);

  Image8 two = gradient8(4, 4, 3);
  two.channels = 2;
  two.pixels.resize(32);
  EXPECT_FALSE(encode_png(two));

  Image8 empty;
  EXPECT_FALSE(encode_png(empty));

  PngOptions level;
  level.compression_level = 10;
  auto l = encode_png(gradient8(4, 4, 3), level);
  ASSERT_FALSE(l);
  EXPECT_EQ(l.error().code, ErrorCode::invalid_argument);
}

TEST(ImageExr, HalfRoundTrip) {
  const ImageF src = values_f(3);
  auto exr = encode_exr(src);
  ASSERT_TRUE(exr) << exr.error().message;
  auto back = decodef(*exr);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width, src.width);
  EXPECT_EQ(back->height, src.height);
  ASSERT_EQ(back->channels, 3);
  ASSERT_EQ(back->pixels.size(), src.pixels.size());
  for (std::size_t i = 0; i < src.pixels.size(); ++i) {
    EXPECT_NEAR(back->pixels[i], src.pixels[i], 1e-3f * std::abs(src.pixels[i]) + 1e-6f)
        << "value " << i;
  }
}

TEST(ImageExr, FloatRoundTripExactRgba) {
  ImageF src = values_f(4);
  src.pixels[5] = 1.0f / 3.0f;  // not representable in half
  ExrOptions options;
  options.half = false;
  options.alpha = true;
  auto exr = encode_exr(src, options);
  ASSERT_TRUE(exr) << exr.error().message;
  auto back = decodef(*exr);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->channels, 4);
  EXPECT_EQ(back->pixels, src.pixels);
}

TEST(ImageExr, CompressionsRoundTrip) {
  const ImageF src = values_f(3);
  for (const char* compression : {"none", "rle", "zip", "zips", "piz"}) {
    ExrOptions options;
    options.half = false;
    options.compression = compression;
    auto exr = encode_exr(src, options);
    ASSERT_TRUE(exr) << compression << ": " << exr.error().message;
    auto back = decodef(*exr);
    ASSERT_TRUE(back) << compression << ": " << back.error().message;
    EXPECT_EQ(back->pixels, src.pixels) << compression;
  }
  ExrOptions bogus;
  bogus.compression = "lzma";
  auto r = encode_exr(src, bogus);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST(ImageExr, ValuesAboveOneSurvive) {
  const ImageF src = values_f(3);
  auto exr = encode_exr(src);
  ASSERT_TRUE(exr) << exr.error().message;
  auto back = decodef(*exr);
  ASSERT_TRUE(back) << back.error().message;
  float max_value = 0.0f;
  for (float v : back->pixels) max_value = std::max(max_value, v);
  EXPECT_FLOAT_EQ(max_value, 100.0f);
  EXPECT_FLOAT_EQ(back->pixels[3], 3.75f);
}

TEST(ImageExr, Decode8ClampsLinearWithoutSrgb) {
  ImageF src;
  src.width = 2;
  src.height = 1;
  src.channels = 3;
  src.pixels = {0.0f, 0.5f, 1.0f, 3.75f, 100.0f, 0.25f};
  ExrOptions options;
  options.half = false;
  auto exr = encode_exr(src, options);
  ASSERT_TRUE(exr) << exr.error().message;
  auto back = decode8(*exr);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->channels, 3);
  const std::vector<std::uint8_t> expected = {0, 128, 255, 255, 255, 64};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(back->pixels[i], expected[i], 1) << "value " << i;
  }
}

TEST(ImageDecode, GarbageIsAnError) {
  const std::vector<std::uint8_t> garbage = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  auto a = decode8(garbage);
  ASSERT_FALSE(a);
  EXPECT_FALSE(a.error().message.empty());
  EXPECT_FALSE(decodef(garbage));
  EXPECT_FALSE(decode8({}));
}

TEST(ImageDecode, TruncatedPngIsAnError) {
  auto png = encode_png(gradient8(64, 64, 3));
  ASSERT_TRUE(png);
  for (std::size_t keep : {std::size_t{8}, std::size_t{40}, png->size() / 2}) {
    std::vector<std::uint8_t> cut(png->begin(), png->begin() + static_cast<std::ptrdiff_t>(keep));
    EXPECT_FALSE(decode8(cut)) << "kept " << keep;
  }
  std::vector<std::uint8_t> header_only(png->begin(), png->begin() + 8);
  header_only.resize(200, 0xAB);
  EXPECT_FALSE(decode8(header_only));
}

TEST(ImageFile, WriteAndRead) {
  const Image8 src = gradient8(10, 7, 3);
  auto png = encode_png(src);
  ASSERT_TRUE(png);
  const std::string path = out_path("image_test_write_read.png");
  ASSERT_TRUE(write_file(path, *png));
  auto back = read8(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->pixels, src.pixels);
}

TEST(ImageFile, MissingFileIsIoErrorNamingPath) {
  const std::string path = out_path("no/such/dir/missing.png");
  auto r = read8(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::io);
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  Status w = write_file(path, {1, 2, 3});
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, ErrorCode::io);
  EXPECT_NE(w.error().message.find(path), std::string::npos) << w.error().message;
}

TEST(ImageSrgb, KnownPoints) {
  EXPECT_FLOAT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(1.0f), 1.0f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.214041f, 1e-5f);
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.04045f / 12.92f, 1e-7f);
  // Both branches meet at the boundary.
  EXPECT_NEAR(std::pow((0.04045f + 0.055f) / 1.055f, 2.4f), 0.04045f / 12.92f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.0405f), std::pow((0.0405f + 0.055f) / 1.055f, 2.4f), 1e-7f);
  EXPECT_FLOAT_EQ(linear_to_srgb(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(linear_to_srgb(1.0f), 1.0f);
  EXPECT_NEAR(linear_to_srgb(0.214041f), 0.5f, 1e-5f);
  EXPECT_NEAR(linear_to_srgb(0.0031308f), 0.0031308f * 12.92f, 1e-7f);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.461356f, 1e-5f);
}

TEST(ImageSrgb, ClampsOutOfRange) {
  EXPECT_EQ(srgb_to_linear(-0.5f), 0.0f);
  EXPECT_EQ(srgb_to_linear(2.0f), 1.0f);
  EXPECT_EQ(linear_to_srgb(-1.0f), 0.0f);
  EXPECT_EQ(linear_to_srgb(100.0f), 1.0f);
  EXPECT_EQ(linear_to_srgb(std::numeric_limits<float>::quiet_NaN()), 0.0f);
}

TEST(ImageSrgb, RoundTrip) {
  for (int i = 0; i <= 1000; ++i) {
    const float v = static_cast<float>(i) / 1000.0f;
    EXPECT_NEAR(linear_to_srgb(srgb_to_linear(v)), v, 2e-6f) << v;
    EXPECT_NEAR(srgb_to_linear(linear_to_srgb(v)), v, 2e-6f) << v;
  }
  // Every 8-bit code survives encode -> linear -> encode.
  for (int code = 0; code < 256; ++code) {
    const float lin = srgb_to_linear(static_cast<float>(code) / 255.0f);
    EXPECT_EQ(std::lround(linear_to_srgb(lin) * 255.0f), code);
  }
}

TEST(ImageCompare, IdenticalIsInfinitePsnr) {
  const Image8 a = gradient8(20, 10, 4);
  const Comparison c = compare(a, a, 3);
  EXPECT_TRUE(c.same_size);
  EXPECT_TRUE(std::isinf(c.psnr_db));
  EXPECT_GT(c.psnr_db, 0.0);
  EXPECT_EQ(c.psnr_db, std::numeric_limits<double>::infinity());
  EXPECT_EQ(c.max_abs_diff, 0);
  EXPECT_EQ(c.fraction_over, 0.0);
  EXPECT_EQ(c.tolerance, 3);
}

TEST(ImageCompare, SinglePixelChange) {
  const Image8 a = gradient8(10, 10, 3);
  Image8 b = a;
  std::uint8_t& v = b.row(4)[7 * 3 + 1];
  v = static_cast<std::uint8_t>(v >= 128 ? v - 40 : v + 40);
  const Comparison c = compare(a, b, 5);
  EXPECT_TRUE(c.same_size);
  EXPECT_EQ(c.max_abs_diff, 40);
  EXPECT_DOUBLE_EQ(c.fraction_over, 1.0 / 100.0);
  // MSE = 40^2 / (100 pixels * 3 channels).
  const double mse = 1600.0 / 300.0;
  EXPECT_NEAR(c.psnr_db, 10.0 * std::log10(255.0 * 255.0 / mse), 1e-9);
  EXPECT_NEAR(c.psnr_db, 40.8608, 1e-3);  // 10 log10(65025 * 300 / 1600)

  // Under the tolerance: counted in max diff and PSNR, not in the fraction.
  const Comparison loose = compare(a, b, 40);
  EXPECT_EQ(loose.max_abs_diff, 40);
  EXPECT_EQ(loose.fraction_over, 0.0);
}

TEST(ImageCompare, HandComputedMse) {
  Image8 a;
  a.width = 2;
  a.height = 1;
  a.channels = 3;
  a.pixels = {10, 20, 30, 40, 50, 60};
  Image8 b = a;
  b.pixels = {12, 20, 27, 40, 50, 61};  // diffs 2, 0, 3, 0, 0, 1: squares sum 14
  const Comparison c = compare(a, b, 2);
  const double mse = 14.0 / 6.0;
  EXPECT_NEAR(c.psnr_db, 10.0 * std::log10(65025.0 / mse), 1e-9);
  EXPECT_EQ(c.max_abs_diff, 3);
  EXPECT_DOUBLE_EQ(c.fraction_over, 0.5);
}

TEST(ImageCompare, DifferentSizeOrChannels) {
  const Image8 a = gradient8(10, 10, 3);
  EXPECT_FALSE(compare(a, gradient8(10, 11, 3)).same_size);
  EXPECT_FALSE(compare(a, gradient8(11, 10, 3)).same_size);
  EXPECT_FALSE(compare(a, gradient8(10, 10, 4)).same_size);
}

TEST(ImageDiff, ScaledAndOpaque) {
  const Image8 a = gradient8(6, 5, 3);
  Image8 b = a;
  std::uint8_t& v = b.row(2)[3 * 3 + 0];
  v = static_cast<std::uint8_t>(v >= 3 ? v - 3 : v + 3);  // |d| = 3
  const Image8 d = diff_image(a, b, 8);
  ASSERT_EQ(d.width, 6);
  ASSERT_EQ(d.height, 5);
  ASSERT_EQ(d.channels, 4);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 6; ++x) {
      const std::uint8_t* px = d.row(y) + x * 4;
      EXPECT_EQ(px[3], 255);
      const bool changed = x == 3 && y == 2;
      EXPECT_EQ(px[0], changed ? 24 : 0);
      EXPECT_EQ(px[1], 0);
      EXPECT_EQ(px[2], 0);
    }
  }
  // Clamped at 255.
  Image8 c = a;
  c.row(0)[2] = static_cast<std::uint8_t>(a.row(0)[2] > 127 ? 0 : 255);
  EXPECT_EQ(diff_image(a, c, 8).row(0)[2], 255);
}

TEST(ImageGolden, PassesOnIdentical) {
  const Image8 img = gradient8(24, 16, 3);
  auto png = encode_png(img);
  ASSERT_TRUE(png);
  const std::string golden = out_path("image_test_golden_same.png");
  ASSERT_TRUE(write_file(golden, *png));
  const std::string prefix = out_path("golden_same/result");
  fs::remove(prefix + ".actual.png");
  fs::remove(prefix + ".diff.png");
  Status s = check_golden(img, golden, prefix);
  EXPECT_TRUE(s) << s.error().message;
  EXPECT_FALSE(fs::exists(prefix + ".actual.png"));
  EXPECT_FALSE(fs::exists(prefix + ".diff.png"));

  // An opaque RGBA actual against an RGB golden compares the colour.
  Image8 rgba = gradient8(24, 16, 4);
  for (std::size_t i = 0; i < rgba.pixels.size(); ++i) {
    rgba.pixels[i] = (i % 4 == 3) ? std::uint8_t{255} : img.pixels[i / 4 * 3 + i % 4];
  }
  Status s4 = check_golden(rgba, golden, prefix);
  EXPECT_TRUE(s4) << s4.error().message;
}

TEST(ImageGolden, FailureWritesActualAndDiff) {
  const Image8 img = gradient8(24, 16, 3);
  auto png = encode_png(img);
  ASSERT_TRUE(png);
  const std::string golden = out_path("image_test_golden_diff.png");
  ASSERT_TRUE(write_file(golden, *png));
  Image8 changed = img;
  for (int x = 0; x < 24; ++x)
    changed.row(5)[x * 3] = static_cast<std::uint8_t>(255 - img.row(5)[x * 3]);
  const std::string prefix = out_path("golden_fail/sub/result");
  fs::remove_all(out_path("golden_fail"));
  Status s = check_golden(changed, golden, prefix);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::internal);
  const std::string& m = s.error().message;
  EXPECT_NE(m.find("PSNR"), std::string::npos) << m;
  EXPECT_NE(m.find("max diff"), std::string::npos) << m;
  EXPECT_NE(m.find(prefix + ".actual.png"), std::string::npos) << m;
  EXPECT_NE(m.find(prefix + ".diff.png"), std::string::npos) << m;
  auto actual = read8(prefix + ".actual.png");
  ASSERT_TRUE(actual) << actual.error().message;
  EXPECT_EQ(actual->pixels, changed.pixels);
  auto diff = read8(prefix + ".diff.png");
  ASSERT_TRUE(diff) << diff.error().message;
  EXPECT_EQ(diff->width, 24);
  EXPECT_EQ(diff->height, 16);

  // Within generous tolerances the same images pass.
  GoldenTolerance loose;
  loose.max_fraction = 1.0;
  loose.min_psnr_db = 0.0;
  EXPECT_TRUE(check_golden(changed, golden, prefix, loose));

  // Size mismatch fails.
  Status size = check_golden(gradient8(12, 16, 3), golden, prefix);
  ASSERT_FALSE(size);
  EXPECT_NE(size.error().message.find("size"), std::string::npos) << size.error().message;
}

TEST(ImageGolden, MissingGoldenWritesActual) {
  const Image8 img = gradient8(8, 8, 4);
  const std::string golden = out_path("no_such_golden.png");
  fs::remove(golden);
  const std::string prefix = out_path("golden_missing/result");
  fs::remove_all(out_path("golden_missing"));
  Status s = check_golden(img, golden, prefix);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("does not exist"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find(golden), std::string::npos) << s.error().message;
  auto actual = read8(prefix + ".actual.png");
  ASSERT_TRUE(actual) << actual.error().message;
  EXPECT_EQ(actual->pixels, img.pixels);
}

}  // namespace
}  // namespace terrell::image
