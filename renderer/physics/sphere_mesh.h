// Terrell physics: the paper's tessellated sphere around the eye. Each rest-frame cube face
// is covered by an N x N grid (equi-angular in the face plane); each grid vertex keeps its
// face texture coordinates (u, v) and sits at the *observer-frame* direction of its rest-frame
// direction, so the sphere drawn from its centre shows what the moving eye sees. Texture
// coordinates per vertex are therefore T_mapping^-1 evaluated exactly at the vertex; inside a
// triangle the rasteriser interpolates them (the method's only approximation, measured by
// measure_interpolation_error). GLM only.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"

namespace terrell::physics {

struct IndexRange {
  std::uint32_t first = 0;  // first index into SphereMesh::indices
  std::uint32_t count = 0;  // number of indices
};

struct SphereMesh {
  glm::dvec3 beta{0.0};
  int tessellation = 0;              // grid cells per face edge
  std::vector<glm::vec3> positions;  // unit observer-frame directions, world axes
  std::vector<glm::vec2> texcoords;  // (u, v) in the face texture
  std::vector<std::uint32_t> indices;  // triangles, counter-clockwise seen from the centre
  std::array<IndexRange, kFaceCount> faces;  // which indices belong to which face texture
};

// Builds the sphere for velocity beta with `tessellation` cells per face edge (>= 1).
SphereMesh build_sphere_mesh(const glm::dvec3& beta, int tessellation);

// Grid coordinate s_i in [-1, 1] of line i of n (equi-angular: tan of evenly spaced angles),
// exactly odd-symmetric: grid_coordinate(n - i, n) == -grid_coordinate(i, n).
double grid_coordinate(int i, int n);

struct InterpolationError {
  double max_px = 0.0;      // largest error over the samples that land in the image, pixels
  double mean_px = 0.0;
  std::size_t samples = 0;  // samples that landed in the image
};

// How far the rasteriser's linear (perspective-correct) interpolation of texture coordinates
// across each flat sphere triangle puts a texel from where the exact aberration map puts it,
// in output pixels, for the given view. Samples `per_edge` points along each barycentric axis.
InterpolationError measure_interpolation_error(const SphereMesh& mesh, const PerspectiveView& view,
                                               int per_edge = 6);

}  // namespace terrell::physics
