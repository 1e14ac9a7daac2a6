// Terrell image: PNG/EXR encoding to memory and decoding from memory through OpenImageIO (an
// IOProxy passed as the "oiio:ioproxy" hint, so no temporary files), the sRGB transfer
// functions, and the comparisons behind the golden-image tests.
//
// Conventions (see image.h for the contract):
//  - Nothing here throws: OpenImageIO and allocation failures become Errors.
//  - PNG alpha is straight (unassociated): it is written and read as is, never premultiplied.
//  - decode8 of a float format (EXR, HDR) converts linear values to 8 bit by clamping to [0, 1]
//    and scaling by 255, with no sRGB encoding; call decodef and linear_to_srgb for that.
//  - decode8 returns 3 or 4 channels: grey is expanded to RGB, grey+alpha to RGBA, and
//    channels past the fourth are dropped. decodef keeps 1..4 channels as stored (first 4).
#include "renderer/image/image.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <new>
#include <sstream>
#include <string_view>
#include <utility>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#pragma GCC diagnostic pop

namespace terrell::image {

namespace {

namespace fs = std::filesystem;

// Largest width or height accepted for encoding or decoding.
constexpr int kMaxDimension = 16384;
// Largest decoded file read8 accepts (a 16384 x 16384 RGBA PNG compresses far below this).
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{1} << 31;

std::size_t pixel_count(int width, int height) {
  return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
}

// Validates dimensions and buffer size of an image about to be encoded.
Status check_buffer(int width, int height, int channels, std::size_t size, int min_channels,
                    int max_channels) {
  if (width <= 0 || height <= 0) {
    return make_error(ErrorCode::invalid_argument, "image size " + std::to_string(width) + "x" +
                                                       std::to_string(height) +
                                                       " is empty or negative");
  }
  if (width > kMaxDimension || height > kMaxDimension) {
    return make_error(ErrorCode::limit_exceeded,
                      "image size " + std::to_string(width) + "x" + std::to_string(height) +
                          " exceeds the limit of " + std::to_string(kMaxDimension) + " per side");
  }
  if (channels < min_channels || channels > max_channels) {
    return make_error(ErrorCode::invalid_argument,
                      "image has " + std::to_string(channels) + " channels, expected " +
                          std::to_string(min_channels) + ".." + std::to_string(max_channels));
  }
  const std::size_t expected = pixel_count(width, height) * static_cast<std::size_t>(channels);
  if (size != expected) {
    return make_error(ErrorCode::invalid_argument,
                      "image pixel buffer holds " + std::to_string(size) + " values, expected " +
                          std::to_string(expected) + " (width * height * channels)");
  }
  return {};
}

// The pending error of an ImageInput/ImageOutput, or of OIIO globally, never empty.
template <class T>
std::string oiio_error(const T& io) {
  std::string message = io.geterror();
  if (message.empty()) message = OIIO::geterror();
  if (message.empty()) message = "unknown OpenImageIO error";
  return message;
}

std::string global_oiio_error() {
  std::string message = OIIO::geterror();
  if (message.empty()) message = "unknown OpenImageIO error";
  return message;
}

// Writes `spec` + `data` with the named OIIO writer into a byte vector.
Result<std::vector<std::uint8_t>> encode_to_memory(const char* format, const char* fake_name,
                                                   OIIO::ImageSpec& spec, OIIO::TypeDesc type,
                                                   const void* data) {
  std::vector<unsigned char> buffer;
  OIIO::Filesystem::IOVecOutput proxy(buffer);
  OIIO::Filesystem::IOProxy* proxy_ptr = &proxy;
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(format);
  if (!out) {
    return make_error(ErrorCode::internal, std::string("OpenImageIO has no ") + format +
                                               " writer: " + global_oiio_error());
  }
  if (!out->supports("ioproxy")) {
    return make_error(ErrorCode::unsupported,
                      std::string("the OpenImageIO ") + format + " writer cannot write to memory");
  }
  spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  // OpenEXR's writer stamps the current time (capDate) unless DateTime is set; an empty one
  // keeps the same request giving the same bytes.
  if (std::string_view(format) == "openexr") spec.attribute("DateTime", "");
  if (!out->open(fake_name, spec)) {
    return make_error(ErrorCode::internal,
                      std::string("cannot start ") + format + " encoding: " + oiio_error(*out));
  }
  if (!out->write_image(type, data)) {
    std::string message = oiio_error(*out);
    out->close();
    return make_error(ErrorCode::internal,
                      std::string("cannot encode ") + format + " image: " + message);
  }
  if (!out->close()) {
    return make_error(ErrorCode::internal,
                      std::string("cannot finish ") + format + " encoding: " + oiio_error(*out));
  }
  return std::vector<std::uint8_t>(buffer.begin(), buffer.end());
}

// The OIIO reader name for well-known signatures, or empty to let OIIO probe every reader.
std::string sniff_format(const std::vector<std::uint8_t>& b) {
  auto starts = [&b](std::string_view magic) {
    return b.size() >= magic.size() && std::memcmp(b.data(), magic.data(), magic.size()) == 0;
  };
  if (starts("\x89PNG\r\n\x1a\n")) return "png";
  if (starts("\x76\x2f\x31\x01")) return "openexr";
  if (starts("\xff\xd8\xff")) return "jpeg";
  if (starts("II*") || starts("MM\x00*")) return "tiff";
  if (starts("GIF87a") || starts("GIF89a")) return "gif";
  if (starts("#?RADIANCE") || starts("#?RGBE")) return "hdr";
  if (b.size() >= 12 && starts("RIFF") && std::memcmp(b.data() + 8, "WEBP", 4) == 0) return "webp";
  if (starts("BM")) return "bmp";
  return {};
}

// A decoded image before conversion to the public types.
struct Decoded {
  int width = 0;
  int height = 0;
  int channels = 0;  // 1..4 (5 when asked)
  std::vector<std::string> channel_names;
};

// Opens `bytes` with OIIO and reads the first subimage as `type` (UINT8 or FLOAT), keeping at
// most 4 channels. `out` receives width * height * channels values.
template <class T>
Result<Decoded> decode_to(const std::vector<std::uint8_t>& bytes, OIIO::TypeDesc type,
                          std::vector<T>& out, long long max_pixels = 0, int max_channels = 4) {
  if (bytes.empty()) return make_error(ErrorCode::invalid_argument, "image data is empty");
  OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
  OIIO::Filesystem::IOProxy* proxy_ptr = &proxy;
  OIIO::ImageSpec config;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  config.attribute("oiio:UnassociatedAlpha", 1);  // keep straight alpha as stored

  std::string format = sniff_format(bytes);
  if (format.empty()) {
    // Unknown signature: let OIIO try every reader on the proxy, then reopen by format name.
    std::unique_ptr<OIIO::ImageInput> probe =
        OIIO::ImageInput::create("terrell-memory-image", true, &config, &proxy);
    if (!probe) {
      OIIO::geterror();  // clear the "file does not exist" noise
      return make_error(ErrorCode::invalid_argument,
                        "image data is not in a format OpenImageIO can read");
    }
    format = probe->format_name();
    probe.reset();
    proxy.seek(0);
  }
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::create(format);
  if (!in) {
    return make_error(ErrorCode::unsupported,
                      "OpenImageIO has no " + format + " reader: " + global_oiio_error());
  }
  if (!in->supports("ioproxy")) {
    return make_error(ErrorCode::unsupported,
                      "the OpenImageIO " + format + " reader cannot read from memory");
  }
  OIIO::ImageSpec spec;
  if (!in->open("terrell-memory-image", spec, config)) {
    return make_error(ErrorCode::invalid_argument,
                      "cannot decode " + format + " image: " + oiio_error(*in));
  }
  if (spec.deep) {
    return make_error(ErrorCode::unsupported, "deep images are not supported");
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1 || spec.nchannels <= 0) {
    return make_error(ErrorCode::invalid_argument,
                      "decoded image has an invalid size " + std::to_string(spec.width) + "x" +
                          std::to_string(spec.height) + "x" + std::to_string(spec.depth) +
                          " with " + std::to_string(spec.nchannels) + " channels");
  }
  if (spec.width > kMaxDimension || spec.height > kMaxDimension) {
    return make_error(ErrorCode::limit_exceeded,
                      "decoded image size " + std::to_string(spec.width) + "x" +
                          std::to_string(spec.height) + " exceeds the limit of " +
                          std::to_string(kMaxDimension) + " per side");
  }
  if (max_pixels > 0 && static_cast<long long>(spec.width) * spec.height > max_pixels) {
    return make_error(ErrorCode::limit_exceeded,
                      "decoded image size " + std::to_string(spec.width) + "x" +
                          std::to_string(spec.height) + " exceeds the limit of " +
                          std::to_string(max_pixels) + " pixels");
  }
  Decoded d;
  d.width = spec.width;
  d.height = spec.height;
  d.channels = std::min(spec.nchannels, max_channels);
  d.channel_names.assign(
      spec.channelnames.begin(),
      spec.channelnames.begin() +
          std::min<std::size_t>(spec.channelnames.size(), static_cast<std::size_t>(d.channels)));
  out.assign(pixel_count(d.width, d.height) * static_cast<std::size_t>(d.channels), T{});
  if (!in->read_image(0, 0, 0, d.channels, type, out.data())) {
    return make_error(ErrorCode::invalid_argument,
                      "cannot read " + format + " pixels: " + oiio_error(*in));
  }
  in->close();
  return d;
}

std::string format_double(double value, int precision = 3) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << value;
  return s.str();
}

// Drops the alpha channel of an RGBA image.
Image8 without_alpha(const Image8& image) {
  Image8 rgb;
  rgb.width = image.width;
  rgb.height = image.height;
  rgb.channels = 3;
  const std::size_t n = pixel_count(image.width, image.height);
  rgb.pixels.resize(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 3; ++c) rgb.pixels[i * 3 + c] = image.pixels[i * 4 + c];
  }
  return rgb;
}

bool well_formed(const Image8& image) {
  return image.width > 0 && image.height > 0 && image.channels > 0 &&
         image.pixels.size() ==
             pixel_count(image.width, image.height) * static_cast<std::size_t>(image.channels);
}

Error exception_error(const char* what_function, const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) {
    return make_error(ErrorCode::limit_exceeded, std::string(what_function) + ": out of memory");
  }
  return make_error(ErrorCode::internal, std::string(what_function) + ": " + e.what());
}

constexpr int kPngFilterNone = 0x08;  // libpng's PNG_FILTER_NONE, as OIIO's "png:filter" takes it

}  // namespace

Result<std::vector<std::uint8_t>> encode_png(const Image8& image, const PngOptions& options) {
  try {
    if (Status s =
            check_buffer(image.width, image.height, image.channels, image.pixels.size(), 3, 4);
        !s) {
      return s.error();
    }
    if (options.compression_level < 0 || options.compression_level > 9) {
      return make_error(
          ErrorCode::invalid_argument,
          "PNG compression level " + std::to_string(options.compression_level) + " is outside 0..9",
          "compression_level");
    }
    const int out_channels = options.alpha ? 4 : 3;
    // Pixels in the layout written: drop alpha through the stride, or add an opaque one.
    std::vector<std::uint8_t> expanded;
    const std::uint8_t* data = image.pixels.data();
    if (out_channels != image.channels) {
      const std::size_t n = pixel_count(image.width, image.height);
      const auto in_c = static_cast<std::size_t>(image.channels);
      const auto out_c = static_cast<std::size_t>(out_channels);
      expanded.resize(n * out_c);
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t c = 0; c < 3; ++c) expanded[i * out_c + c] = image.pixels[i * in_c + c];
        if (out_c == 4) expanded[i * out_c + 3] = 255;
      }
      data = expanded.data();
    }
    OIIO::ImageSpec spec(image.width, image.height, out_channels, OIIO::TypeDesc::UINT8);
    if (out_channels == 4) spec.alpha_channel = 3;
    spec.attribute("png:compressionLevel", options.compression_level);
    // Row filters: libpng tries all five on every row unless told otherwise. On rendered frames
    // "none" was 2-3x faster at zlib levels 1-6 and smaller or within 1 % at 1-3 (box room and
    // BoxTextured, 1024²); levels 6-9 keep libpng's adaptive choice, for those who ask for size.
    if (options.compression_level < 6) spec.attribute("png:filter", kPngFilterNone);
    spec.attribute("oiio:UnassociatedAlpha", 1);  // our alpha is straight: no un-premultiply
    spec.attribute("oiio:ColorSpace", "sRGB");
    return encode_to_memory("png", "terrell-memory.png", spec, OIIO::TypeDesc::UINT8, data);
  } catch (const std::exception& e) {
    return exception_error("encode_png", e);
  }
}

bool is_exr_compression(std::string_view name) {
  static constexpr std::string_view kCompressions[] = {"none",  "rle", "zip",  "zips", "piz",
                                                       "pxr24", "b44", "b44a", "dwaa", "dwab"};
  return std::find(std::begin(kCompressions), std::end(kCompressions), name) !=
         std::end(kCompressions);
}

Result<std::vector<std::uint8_t>> encode_exr(const ImageF& image, const ExrOptions& options) {
  try {
    if (Status s =
            check_buffer(image.width, image.height, image.channels, image.pixels.size(), 1, 5);
        !s) {
      return s.error();
    }
    if (!is_exr_compression(options.compression)) {
      return make_error(ErrorCode::invalid_argument,
                        "unknown OpenEXR compression '" + options.compression + "'", "compression");
    }
    // Always RGB or RGBA: grey is replicated, a second grey channel is alpha, a missing alpha
    // is 1. Five channels are RGBA and the extra channel named options.extra_channel.
    if (image.channels == 5) {
      const OIIO::TypeDesc type = options.half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
      OIIO::ImageSpec spec(image.width, image.height, 5, type);
      spec.channelnames = {"R", "G", "B", "A", options.extra_channel};
      spec.alpha_channel = 3;
      // The extra channel keeps full float precision (a ratio such as D needs more than half).
      spec.channelformats = {type, type, type, type, OIIO::TypeDesc::FLOAT};
      spec.attribute("compression", options.compression);
      spec.attribute("oiio:ColorSpace", "linear");
      return encode_to_memory("openexr", "terrell-memory.exr", spec, OIIO::TypeDesc::FLOAT,
                              image.pixels.data());
    }
    const int out_channels = options.alpha ? 4 : 3;
    const std::size_t n = pixel_count(image.width, image.height);
    const auto in_c = static_cast<std::size_t>(image.channels);
    const auto out_c = static_cast<std::size_t>(out_channels);
    const float* data = image.pixels.data();
    std::vector<float> converted;
    if (image.channels != out_channels) {
      converted.resize(n * out_c);
      for (std::size_t i = 0; i < n; ++i) {
        const float* src = image.pixels.data() + i * in_c;
        float* dst = converted.data() + i * out_c;
        const bool grey = in_c <= 2;
        for (std::size_t c = 0; c < 3; ++c) dst[c] = grey ? src[0] : src[c];
        if (out_c == 4) {
          if (in_c == 2) {
            dst[3] = src[1];
          } else if (in_c == 4) {
            dst[3] = src[3];
          } else {
            dst[3] = 1.0f;
          }
        }
      }
      data = converted.data();
    }
    const OIIO::TypeDesc channel_type = options.half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(image.width, image.height, out_channels, channel_type);
    if (out_channels == 4) spec.alpha_channel = 3;
    spec.attribute("compression", options.compression);
    spec.attribute("oiio:ColorSpace", "linear");
    return encode_to_memory("openexr", "terrell-memory.exr", spec, OIIO::TypeDesc::FLOAT, data);
  } catch (const std::exception& e) {
    return exception_error("encode_exr", e);
  }
}

Result<Image8> decode8(const std::vector<std::uint8_t>& bytes) {
  try {
    std::vector<std::uint8_t> raw;
    Result<Decoded> d = decode_to(bytes, OIIO::TypeDesc::UINT8, raw);
    if (!d) return d.error();
    Image8 image;
    image.width = d->width;
    image.height = d->height;
    if (d->channels >= 3) {
      image.channels = d->channels;
      image.pixels = std::move(raw);
      return image;
    }
    // Grey -> RGB, grey + alpha -> RGBA.
    const auto in_c = static_cast<std::size_t>(d->channels);
    image.channels = d->channels == 1 ? 3 : 4;
    const auto out_c = static_cast<std::size_t>(image.channels);
    const std::size_t n = pixel_count(image.width, image.height);
    image.pixels.resize(n * out_c);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t grey = raw[i * in_c];
      for (std::size_t c = 0; c < 3; ++c) image.pixels[i * out_c + c] = grey;
      if (out_c == 4) image.pixels[i * out_c + 3] = raw[i * in_c + 1];
    }
    return image;
  } catch (const std::exception& e) {
    return exception_error("decode8", e);
  }
}

Result<ImageF> decodef(const std::vector<std::uint8_t>& bytes, long long max_pixels,
                       std::vector<std::string>* channel_names) {
  try {
    ImageF image;
    Result<Decoded> d = decode_to(bytes, OIIO::TypeDesc::FLOAT, image.pixels, max_pixels,
                                  channel_names != nullptr ? 5 : 4);
    if (d && channel_names != nullptr) *channel_names = d->channel_names;
    if (!d) return d.error();
    image.width = d->width;
    image.height = d->height;
    image.channels = d->channels;
    return image;
  } catch (const std::exception& e) {
    return exception_error("decodef", e);
  }
}

Result<Image8> read8(const std::string& path) {
  try {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) {
      return make_error(ErrorCode::io, "cannot read image '" + path + "': " + ec.message());
    }
    if (size > kMaxFileBytes) {
      return make_error(ErrorCode::limit_exceeded, "image file '" + path + "' is too large (" +
                                                       std::to_string(size) + " bytes)");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) return make_error(ErrorCode::io, "cannot open image '" + path + "' for reading");
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (in.gcount() != static_cast<std::streamsize>(bytes.size())) {
      return make_error(ErrorCode::io, "cannot read image '" + path + "': short read");
    }
    Result<Image8> image = decode8(bytes);
    if (!image) {
      Error error = image.error();
      error.message = "image '" + path + "': " + error.message;
      return error;
    }
    return image;
  } catch (const std::exception& e) {
    return exception_error("read8", e);
  }
}

Status write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  try {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) return make_error(ErrorCode::io, "cannot open '" + path + "' for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) return make_error(ErrorCode::io, "cannot write '" + path + "'");
    return {};
  } catch (const std::exception& e) {
    return make_error(ErrorCode::io, "cannot write '" + path + "': " + e.what());
  }
}

float srgb_to_linear(float encoded) {
  if (!(encoded > 0.0f)) return 0.0f;  // also maps NaN to 0
  if (encoded >= 1.0f) return 1.0f;
  if (encoded <= 0.04045f) return encoded / 12.92f;
  return std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float linear) {
  if (!(linear > 0.0f)) return 0.0f;  // also maps NaN to 0
  if (linear >= 1.0f) return 1.0f;
  if (linear <= 0.0031308f) return linear * 12.92f;
  return 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

Comparison compare(const Image8& a, const Image8& b, int tolerance) {
  Comparison result;
  result.tolerance = tolerance;
  if (a.width != b.width || a.height != b.height || a.channels != b.channels || !well_formed(a) ||
      !well_formed(b)) {
    return result;
  }
  result.same_size = true;
  const std::size_t n = pixel_count(a.width, a.height);
  const auto channels = static_cast<std::size_t>(a.channels);
  double sum_squared = 0.0;
  int max_diff = 0;
  std::size_t over = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool pixel_over = false;
    for (std::size_t c = 0; c < channels; ++c) {
      const int d = std::abs(int{a.pixels[i * channels + c]} - int{b.pixels[i * channels + c]});
      sum_squared += static_cast<double>(d * d);
      max_diff = std::max(max_diff, d);
      if (d > tolerance) pixel_over = true;
    }
    if (pixel_over) ++over;
  }
  result.max_abs_diff = max_diff;
  result.fraction_over = static_cast<double>(over) / static_cast<double>(n);
  if (sum_squared == 0.0) {
    result.psnr_db = std::numeric_limits<double>::infinity();
  } else {
    const double mse = sum_squared / static_cast<double>(n * channels);
    result.psnr_db = 10.0 * std::log10(255.0 * 255.0 / mse);
  }
  return result;
}

// RGBA output, opaque. RGB holds the per-channel differences times `gain`; a difference in
// alpha (a missing alpha counts as 255) is added to all three so alpha-only changes show.
// Where the images do not overlap (different sizes) or a buffer is malformed, pixels are
// magenta.
Image8 downsample(const Image8& in, int k) {
  Image8 out;
  if (k < 1) return out;
  out.width = in.width / k;
  out.height = in.height / k;
  out.channels = in.channels;
  const auto c = static_cast<std::size_t>(in.channels);
  out.pixels.resize(static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height) * c);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      for (std::size_t ch = 0; ch < c; ++ch) {
        double sum = 0.0;
        for (int dy = 0; dy < k; ++dy) {
          for (int dx = 0; dx < k; ++dx) {
            const std::uint8_t v =
                in.row(y * k + dy)[static_cast<std::size_t>(x * k + dx) * c + ch];
            sum += static_cast<double>(srgb_to_linear(v / 255.0f));
          }
        }
        const float mean = static_cast<float>(sum / (k * k));
        out.row(y)[static_cast<std::size_t>(x) * c + ch] =
            static_cast<std::uint8_t>(std::lround(255.0f * linear_to_srgb(mean)));
      }
    }
  }
  return out;
}

Image8 diff_image(const Image8& a, const Image8& b, int gain) {
  Image8 out;
  out.width = std::max(std::max(a.width, b.width), 0);
  out.height = std::max(std::max(a.height, b.height), 0);
  out.channels = 4;
  try {
    out.pixels.assign(pixel_count(out.width, out.height) * 4, 0);
  } catch (const std::exception&) {
    out.width = out.height = 0;
    out.pixels.clear();
    return out;
  }
  const bool a_ok = well_formed(a) && a.channels >= 3;
  const bool b_ok = well_formed(b) && b.channels >= 3;
  auto value = [](const Image8& img, int x, int y, int c) -> int {
    if (c == 3 && img.channels < 4) return 255;
    return img.row(y)[static_cast<std::size_t>(x) * static_cast<std::size_t>(img.channels) +
                      static_cast<std::size_t>(c)];
  };
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      std::uint8_t* px = out.row(y) + static_cast<std::size_t>(x) * 4;
      px[3] = 255;
      const bool inside =
          a_ok && b_ok && x < a.width && x < b.width && y < a.height && y < b.height;
      if (!inside) {
        px[0] = 255;
        px[1] = 0;
        px[2] = 255;
        continue;
      }
      const int alpha_diff = std::abs(value(a, x, y, 3) - value(b, x, y, 3));
      for (int c = 0; c < 3; ++c) {
        const long d = std::abs(value(a, x, y, c) - value(b, x, y, c)) + alpha_diff;
        const long scaled = std::clamp(d * static_cast<long>(std::max(gain, 0)), 0L, 255L);
        px[c] = static_cast<std::uint8_t>(scaled);
      }
    }
  }
  return out;
}

Status check_golden(const Image8& actual, const std::string& golden_path,
                    const std::string& out_prefix, const GoldenTolerance& tol) {
  try {
    const std::string actual_path = out_prefix + ".actual.png";
    const std::string diff_path = out_prefix + ".diff.png";
    const fs::path parent = fs::path(out_prefix).parent_path();
    if (!parent.empty()) {
      std::error_code ec;
      fs::create_directories(parent, ec);
      if (ec) {
        return make_error(ErrorCode::io,
                          "cannot create output folder '" + parent.string() + "': " + ec.message());
      }
    }
    // Writes an image as PNG (alpha kept when present), returns a note on failure.
    auto write_png = [](const Image8& image, const std::string& path) -> std::string {
      PngOptions png;
      png.alpha = image.channels == 4;
      Result<std::vector<std::uint8_t>> bytes = encode_png(image, png);
      if (!bytes) return " (could not encode '" + path + "': " + bytes.error().message + ")";
      Status s = write_file(path, *bytes);
      if (!s) return " (" + s.error().message + ")";
      return {};
    };

    std::error_code ec;
    if (!fs::exists(golden_path, ec)) {
      const std::string note = write_png(actual, actual_path);
      return make_error(ErrorCode::not_found,
                        "golden image '" + golden_path +
                            "' does not exist; wrote the actual "
                            "image to '" +
                            actual_path + "'" + note +
                            ". To accept it as the golden, review it and copy it to '" +
                            golden_path + "'");
    }
    Result<Image8> golden = read8(golden_path);
    if (!golden) {
      const std::string note = write_png(actual, actual_path);
      return make_error(ErrorCode::internal, "cannot read golden: " + golden.error().message +
                                                 "; wrote the actual image to '" + actual_path +
                                                 "'" + note);
    }
    // A golden stored without alpha is compared with the RGB of an RGBA actual and vice versa.
    const Image8* lhs = &actual;
    const Image8* rhs = &*golden;
    Image8 stripped;
    if (actual.channels == 4 && golden->channels == 3 && well_formed(actual)) {
      stripped = without_alpha(actual);
      lhs = &stripped;
    } else if (actual.channels == 3 && golden->channels == 4) {
      stripped = without_alpha(*golden);
      rhs = &stripped;
    }
    const Comparison cmp = compare(*lhs, *rhs, tol.tolerance);
    if (cmp.same_size && cmp.fraction_over <= tol.max_fraction && cmp.psnr_db >= tol.min_psnr_db) {
      return {};
    }
    std::string message;
    std::string notes = write_png(actual, actual_path);
    if (!cmp.same_size) {
      message = "image differs in size from golden '" + golden_path + "': actual " +
                std::to_string(actual.width) + "x" + std::to_string(actual.height) + "x" +
                std::to_string(actual.channels) + ", golden " + std::to_string(golden->width) +
                "x" + std::to_string(golden->height) + "x" + std::to_string(golden->channels);
    } else {
      message = "image differs from golden '" + golden_path + "': PSNR " +
                format_double(cmp.psnr_db, 2) + " dB (min " + format_double(tol.min_psnr_db, 2) +
                "), max diff " + std::to_string(cmp.max_abs_diff) + ", fraction of pixels over " +
                std::to_string(tol.tolerance) + ": " + format_double(cmp.fraction_over, 6) +
                " (max " + format_double(tol.max_fraction, 6) + ")";
    }
    notes += write_png(diff_image(*lhs, *rhs), diff_path);
    message += "; wrote '" + actual_path + "' and '" + diff_path + "'" + notes;
    return make_error(ErrorCode::internal, std::move(message));
  } catch (const std::exception& e) {
    return exception_error("check_golden", e);
  }
}

}  // namespace terrell::image
