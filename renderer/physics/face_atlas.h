// Terrell physics: the face atlas, the paper's "texture resolution adapted to the aberration's
// magnification" taken below the face. Each rest-frame cube face is cut into T x T tiles along
// its equi-angular grid lines (the sphere mesh's lines, so every sphere cell lies in one tile);
// each tile gets the 1/D rule's resolution for its own most magnified point instead of the
// face's, tiles that no output pixel sees are dropped, and the rest are packed into one
// texture with a gutter of rendered texels around each (bilinear filtering never reads a
// neighbour). T is chosen per face, trading texels against the fixed cost of one more scene
// draw per tile; or (adaptive) each face is cut by a k-d tree of halvings along s or t, down
// to single probe cells, wherever a cut saves more texels than a tile costs, so that tiles are
// small where the magnification changes fast and large where it does not. Face-plane
// coordinates s, t in [-1, 1] (cube.h); atlas texels x right, y up (GL's row 0 at the
// bottom). GLM only.
#pragma once

#include <array>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"

namespace terrell::physics {

// The most tiles per face edge the renderer plans (FaceAtlasOptions::max_tiles), and so what
// its per-pixel lookup table holds.
inline constexpr int kMaxAtlasTiles = 16;

// The probe grid: kAtlasProbeCells equi-angular cells per face edge, at whose corners the
// magnification is measured (tiles are unions of probe cells).
inline constexpr int kAtlasProbeCells = 64;

struct AtlasTile {
  int face = 0;
  // Uniform plans: T tiles per edge of this face, this one at column i (along s) and row j
  // (along t), 0..T-1. Adaptive plans: tiles = 0, and only the cell rectangle says where it is.
  int tiles = 1;
  int i = 0, j = 0;
  // The probe cells the tile covers: columns [c0, c1) along s, rows [r0, r1) along t, of the
  // kAtlasProbeCells-per-edge equi-angular grid. Every plan fills these.
  int c0 = 0, c1 = kAtlasProbeCells, r0 = 0, r1 = kAtlasProbeCells;
  // The face-plane extent rendered: the part of the tile some output pixel sees (the bounding
  // box of its seen probe cells). The tile's sphere triangles outside it are off-screen.
  double s0 = -1.0, s1 = 1.0, t0 = -1.0, t1 = 1.0;
  int width = 0, height = 0;  // texels of the tile itself (gutter excluded)
  int x = 0, y = 0;           // atlas texel of the lower-left corner of the tile's gutter
};

struct FaceAtlas {
  // T per face for uniform plans, kAtlasProbeCells (the grid the tiles are cut from) for
  // adaptive ones; 0 when no pixel sees the face.
  std::array<int, kFaceCount> tiles_per_face{};
  bool adaptive = false;
  std::vector<AtlasTile> tiles;  // the tiles to render, any order
  int width = 0, height = 0;     // atlas texels used
  int gutter = 1;                // rendered texels around every tile
  double scale = 1.0;            // < 1 when every tile was shrunk by this factor to fit max_size
  long long texels() const;      // texels rendered: every tile with its gutter
};

struct FaceAtlasOptions {
  double texels_per_pixel = 1.0;  // texels per output pixel where a tile is most magnified
  int gutter = 1;
  int max_size = 4096;  // atlas edge limit (and so a tile's)
  // What one more tile costs, in texels: its scene draw and its sphere draw call. The planner
  // minimises texels + tiles x this per face: over T in {1, 2, 4, ..., max_tiles}, or over the
  // k-d cuts (adaptive).
  double tile_cost_texels = 4096.0;
  int max_tiles = 16;  // a power of two <= kMaxAtlasTiles, at most the sphere's cells per face edge
  double margin_px = 2.0;  // output pixels around the image that count as seen
  // Uniform: every face split T x T (T <= max_tiles). Adaptive: each face split recursively in
  // halves along s or t wherever that saves texels + tile cost (a k-d tree over the probe
  // grid, down to single probe cells; max_tiles does not apply), so tiles follow the
  // magnification's gradient. Adaptive tiles are for the per-pixel lookup, which finds them by
  // probe cell (atlas_cell_tiles), not for the sphere's per-tile triangle groups.
  bool adaptive = false;
};

FaceAtlas plan_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                          const FaceAtlasOptions& options = {});

// The index into atlas.tiles of the tile covering each probe cell, face by face, row r (t)
// major: element (f * kAtlasProbeCells + r) * kAtlasProbeCells + c; -1 where no tile was
// planned. Uniform and adaptive plans alike.
std::vector<int> atlas_cell_tiles(const FaceAtlas& atlas);

// The tile of a T-per-edge split that face-plane coordinate s falls in (equi-angular:
// boundaries at grid_coordinate(k, T)), clamped to 0..T-1.
int atlas_tile_index(double s, int tiles);

// Face texture coordinates (u, v) = ((s + 1) / 2, (t + 1) / 2) -> normalised atlas coordinates
// for a tile, as atlas = scale * uv + offset per axis: (scale_u, offset_u, scale_v, offset_v),
// for an atlas texture of atlas_width x atlas_height texels (which may exceed the atlas used).
glm::dvec4 atlas_uv_transform(const AtlasTile& tile, int gutter, int atlas_width, int atlas_height);

}  // namespace terrell::physics
