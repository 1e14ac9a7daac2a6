// Terrell scene loader, internal: meshes and their primitives from tinygltf's model into the
// Scene. Attributes and indices are decoded from validated accessors (accessors.h) and checked
// (finite positions, index ranges, no restart values); primitives without POSITION are skipped
// with a warning.
#pragma once

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"
#include "renderer/scene/scene.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

// Also enforces limits.max_primitives and limits.max_vertices.
Status convert_meshes(const tinygltf::Model& model, const LoadLimits& limits, Scene& scene);

}  // namespace terrell::scene::detail
