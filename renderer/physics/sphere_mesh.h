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
  int tessellation = 0;  // grid cells per face edge (the largest, when adaptive)
  std::array<int, kFaceCount> face_cells{};  // grid cells per edge of each face
  std::vector<glm::vec3> positions;          // unit observer-frame directions, world axes
  std::vector<glm::vec2> texcoords;          // (u, v) in the face texture
  std::vector<std::uint32_t> indices;        // triangles, counter-clockwise seen from the centre
  std::array<IndexRange, kFaceCount> faces;  // which indices belong to which face texture
};

// Builds the sphere for velocity beta with `tessellation` cells per face edge (>= 1).
SphereMesh build_sphere_mesh(const glm::dvec3& beta, int tessellation);

// Builds the sphere with its own cell count per face. Counts should be powers of two (or all
// equal): where a face meets a finer neighbour, its boundary cells take the neighbour's edge
// vertices too (fans), so the faces still share every edge vertex and no crack opens.
SphereMesh build_sphere_mesh(const glm::dvec3& beta, const std::array<int, kFaceCount>& face_cells);

// Sorts each face's triangles by the tile of a T x T split of that face (T = tiles[f], a power
// of two that divides the face's cells; 0 or 1: one tile) holding them, tiles split along the
// same equi-angular lines as the grid (physics/face_atlas.h), so every cell lies in one tile.
// Reorders mesh.indices within each face's range; returns per face the ranges of its tiles,
// indexed j * T + i (i along s, j along t).
std::array<std::vector<IndexRange>, kFaceCount> group_by_tiles(
    SphereMesh& mesh, const std::array<int, kFaceCount>& tiles);

// Adaptive tessellation (the paper's sphere with its resolution chosen per face): measures
// each face's interpolation error for `view` at a coarse grid and picks per face the power of
// two that brings it under `target_px` (error falls as 1/N^2), within [min_cells, max_cells];
// min_cells below the probe resolution (16) would extrapolate downward, which is not safe.
std::array<int, kFaceCount> plan_face_cells(const glm::dvec3& beta, const PerspectiveView& view,
                                            double target_px = 0.25, int min_cells = 16,
                                            int max_cells = 512);

// Grid coordinate s_i in [-1, 1] of line i of n (equi-angular: tan of evenly spaced angles),
// exactly odd-symmetric: grid_coordinate(n - i, n) == -grid_coordinate(i, n).
double grid_coordinate(int i, int n);

// Face texture resolution from the aberration's magnification (the 1/D rule): per face, the
// power of two S at which one texel covers at most `texels_per_pixel`^-1 output pixels
// wherever the face is seen, found from the Jacobian d(pixel)/d(face coordinate) at probe
// points; faces not seen get min_size.
std::array<int, kFaceCount> plan_face_sizes(const glm::dvec3& beta, const PerspectiveView& view,
                                            double texels_per_pixel = 1.0, int min_size = 32,
                                            int max_size = 4096);

// The 1/D rule for an output that shows the whole sky (equirect, fisheye): per face, the power
// of two S at which one texel covers at most `texels_per_pixel`^-1 output pixels, for an output
// of `pixels_per_radian` everywhere (its largest density), using that the observer sees a
// rest-frame angle shrunk by D (docs/physics.md, "Face resolution: the 1/D rule").
std::array<int, kFaceCount> plan_sky_face_sizes(const glm::dvec3& beta, double pixels_per_radian,
                                                double texels_per_pixel = 1.0, int min_size = 32,
                                                int max_size = 4096);

// The part of each rest-frame face that some output pixel looks at: the (u, v) bounding box of
// the face texture that the observer's image rectangle, grown by `margin_px` on every side,
// maps onto through the inverse aberration map. Found from the face probes of
// plan_face_sizes (49 x 49 per face, those landing inside the grown image) and from samples
// every pixel along the grown image's border (mapped to the rest frame): the map is a local
// diffeomorphism, so a face region's extremes in u and v lie on the image border or on the
// face's edges, which the two sample sets cover. The box is NOT padded: callers add at least
// one probe cell (kFootprintProbeCell in u, v) and a texel for bilinear filtering.
struct FaceFootprint {
  bool seen = false;  // false: no output pixel (within margin_px) sees this face
  double u0 = 0.0, v0 = 0.0, u1 = 0.0, v1 = 0.0;
};
inline constexpr int kFootprintProbes = 48;
inline constexpr double kFootprintProbeCell = 1.0 / kFootprintProbes;  // in u and v
std::array<FaceFootprint, kFaceCount> plan_face_footprints(const glm::dvec3& beta,
                                                           const PerspectiveView& view,
                                                           double margin_px = 2.0);

struct InterpolationError {
  double max_px = 0.0;  // largest error over the samples that land in the image, pixels
  double mean_px = 0.0;
  std::size_t samples = 0;  // samples that landed in the image
};

// How far the rasteriser's linear (perspective-correct) interpolation of texture coordinates
// across each flat sphere triangle puts a texel from where the exact aberration map puts it,
// in output pixels, for the given view. Samples `per_edge` points along each barycentric axis.
InterpolationError measure_interpolation_error(const SphereMesh& mesh, const PerspectiveView& view,
                                               int per_edge = 6);
// The same for one face's triangles only.
InterpolationError measure_face_interpolation_error(const SphereMesh& mesh, int face,
                                                    const PerspectiveView& view, int per_edge = 6);

}  // namespace terrell::physics
