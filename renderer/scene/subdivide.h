// Terrell scene: midpoint subdivision of triangle meshes, for the polygon method's optional
// refinement (its artifacts are straight edges between aberrated vertices; smaller triangles
// bend closer to the true image). Plain data in, plain data out.
#pragma once

#include <cstddef>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/scene.h"

namespace terrell::scene {

// Each triangle-list primitive split `levels` times into four (4^levels triangles each, output
// non-indexed); every attribute interpolated linearly (normals and tangent directions
// renormalised). Other primitive modes are copied unchanged. Fails when the result would hold
// more than max_triangles triangles.
Result<std::vector<Mesh>> subdivide_meshes(const std::vector<Mesh>& meshes, int levels,
                                           std::size_t max_triangles = 4u << 20);

}  // namespace terrell::scene
