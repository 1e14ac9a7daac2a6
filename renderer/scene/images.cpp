// Terrell scene loader: images checked, reserved and decoded (see images.h).

#include "renderer/scene/images.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include <stb_image.h>

#include "renderer/scene/accessors.h"
#include "renderer/scene/checked_math.h"
#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

// Width and height from a PNG IHDR chunk (stb refuses huge headers, so read it directly).
bool png_dimensions(const unsigned char* bytes, int size, int& width, int& height) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 24 || std::memcmp(bytes, kSignature, 8) != 0 ||
      std::memcmp(bytes + 12, "IHDR", 4) != 0) {
    return false;
  }
  const auto be32 = [](const unsigned char* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
  };
  const std::uint32_t w = be32(bytes + 16);
  const std::uint32_t h = be32(bytes + 20);
  if (w > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) ||
      h > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    width = height = std::numeric_limits<int>::max();
  } else {
    width = static_cast<int>(w);
    height = static_cast<int>(h);
  }
  return true;
}

}  // namespace

bool load_image(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                const unsigned char* bytes, int size, void* user) {
  auto* ctx = static_cast<ImageContext*>(user);
  const std::string field = at("images", static_cast<std::size_t>(std::max(index, 0)));
  const std::string label = field + (image->name.empty() ? "" : " ('" + image->name + "')");
  const std::string named = image->name.empty() ? "the image" : "image '" + image->name + "'";
  const auto refuse = [&](Error e) {
    if (err) *err += e.message + "\n";
    ctx->error = std::move(e);
    return false;
  };

  // An image in a bufferView: tinygltf hands over &buffer.data[byteOffset] unchecked.
  if (image->bufferView >= 0) {
    const auto& views = ctx->model->bufferViews;
    const auto v = static_cast<std::size_t>(image->bufferView);
    if (v >= views.size() || views[v].buffer < 0 ||
        static_cast<std::size_t>(views[v].buffer) >= ctx->model->buffers.size()) {
      return refuse(scene_error(field + ".bufferView", "bufferView or its buffer does not exist"));
    }
    std::uint64_t end = 0;
    const auto& view = views[v];
    const std::size_t buffer_size =
        ctx->model->buffers[static_cast<std::size_t>(view.buffer)].data.size();
    if (!checked_add(view.byteOffset, view.byteLength, end) || end > buffer_size ||
        view.byteLength > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
      return refuse(
          scene_error(at("bufferViews", v), "byteOffset + byteLength exceeds the buffer's " +
                                                std::to_string(buffer_size) + " bytes"));
    }
  }
  if (bytes == nullptr || size <= 0) {
    ctx->warnings.push_back(label + ": image data is empty; textures using it are ignored");
    return true;
  }

  int width = 0, height = 0, comp = 0;
  if (!png_dimensions(bytes, size, width, height) &&
      stbi_info_from_memory(bytes, size, &width, &height, &comp) == 0) {
    ctx->warnings.push_back(label + ": cannot read the image header (" +
                            std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                            "); textures using it are ignored");
    return true;
  }
  const int max_dim = ctx->limits->max_texture_dimension;
  if (width > max_dim || height > max_dim) {
    return refuse(scene_error(
        field,
        named + " is " + std::to_string(width) + "x" + std::to_string(height) +
            " pixels, over the limit of max_texture_dimension = " + std::to_string(max_dim),
        ErrorCode::limit_exceeded));
  }
  if (width <= 0 || height <= 0) {
    ctx->warnings.push_back(label + ": image has no pixels; textures using it are ignored");
    return true;
  }
  const std::uint64_t rgba_bytes = std::uint64_t(width) * std::uint64_t(height) * 4u;
  if (ctx->decoded_bytes + rgba_bytes > ctx->limits->max_decoded_texture_bytes) {
    return refuse(scene_error(field,
                              named + " would bring decoded textures to " +
                                  std::to_string(ctx->decoded_bytes + rgba_bytes) +
                                  " bytes, over max_decoded_texture_bytes = " +
                                  std::to_string(ctx->limits->max_decoded_texture_bytes),
                              ErrorCode::limit_exceeded));
  }

  if (ctx->options->stop.stop_requested()) {
    return refuse(make_error(ErrorCode::deadline_exceeded,
                             "the request's deadline passed while the scene's images were decoded",
                             field));
  }
  if (ctx->options->reserve_decoded) {
    // stb's working image (up to a byte per pixel per channel it reads), then its RGBA8 result
    // and the copy the model keeps, which convert_textures copies into the scene.
    const std::uint64_t working = std::uint64_t(width) * std::uint64_t(height);
    if (auto st = ctx->options->reserve_decoded(2 * rgba_bytes + working); !st) {
      Error e = st.error();
      e.field = field;
      return refuse(std::move(e));
    }
  }
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load_from_memory(bytes, size, &w, &h, &n, 4);
  if (pixels == nullptr) {
    ctx->warnings.push_back(label + ": cannot decode (" +
                            std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                            "); textures using it are ignored");
    return true;
  }
  if (w != width || h != height) {  // a lying header; refuse rather than trust either
    stbi_image_free(pixels);
    return refuse(scene_error(field, named + ": decoded size differs from the header"));
  }
  ctx->decoded_bytes += rgba_bytes;
  image->width = w;
  image->height = h;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = kUnsignedByte;
  image->image.assign(pixels, pixels + rgba_bytes);
  stbi_image_free(pixels);
  return true;
}

}  // namespace terrell::scene::detail
