// Terrell scene loader, internal: the node hierarchy. Checks each node (references, transform
// numbers, two parents, cycles, depth), then walks the chosen scene into instances, and cameras
// and lights posed in world space, in scene-graph order.
#pragma once

#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/loader.h"
#include "renderer/scene/scene.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

// `lights` from parse_lights (lights.h), `cameras` from convert_cameras (cameras.h), by index;
// options.scene chooses the scene, options.limits bounds the node count and depth.
Status build_hierarchy(const tinygltf::Model& model, const json& doc, const LoadOptions& options,
                       const std::vector<Light>& lights, const std::vector<Camera>& cameras,
                       Scene& scene);

}  // namespace terrell::scene::detail
