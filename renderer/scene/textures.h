// Terrell scene loader, internal: images, samplers and textures from tinygltf's model into the
// Scene. Decoded pixels are moved out of the model, not copied; a texture whose image could not
// be decoded keeps no image.
#pragma once

#include "renderer/core/result.h"
#include "renderer/scene/scene.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

Status convert_textures(tinygltf::Model& model, Scene& scene);

}  // namespace terrell::scene::detail
