// Terrell scene loader, internal: materials from tinygltf's model into the Scene, with the
// extensions tinygltf leaves in the JSON (KHR_materials_unlit, KHR_materials_emissive_strength,
// KHR_texture_transform). Texture coordinate sets other than 0 and 1 become warnings.
#pragma once

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/scene.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

// `doc` is the document's JSON (gltf_prescan.h has checked it).
Status convert_materials(const tinygltf::Model& model, const json& doc, Scene& scene);

}  // namespace terrell::scene::detail
