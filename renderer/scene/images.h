// Terrell scene loader, internal: tinygltf's image loader (tinygltf::LoadImageDataFunction).
// Before stb_image decodes an image to RGBA8, its bufferView range is checked, its dimensions are
// read from its header and held against the limits, and its decoded bytes are reserved through
// LoadOptions::reserve_decoded. Images that cannot be read become warnings.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

struct ImageContext {
  const LoadLimits* limits = nullptr;
  const LoadOptions* options = nullptr;    // reserve_decoded, stop
  const tinygltf::Model* model = nullptr;  // the model tinygltf is filling (buffers come first)
  std::uint64_t decoded_bytes = 0;         // RGBA8 bytes over all images so far
  std::optional<Error> error;              // set when the callback refuses an image
  std::vector<std::string> warnings;
};

// `user` is an ImageContext; a refused image sets its `error` and fails the load.
bool load_image(tinygltf::Image* image, int index, std::string* err, std::string*, int, int,
                const unsigned char* bytes, int size, void* user);

}  // namespace terrell::scene::detail
