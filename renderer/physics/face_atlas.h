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
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"
#include "renderer/physics/direction_cap.h"

namespace terrell::physics {

// The most tiles per face edge the renderer plans in a uniform split
// (FaceAtlasOptions::max_tiles).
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
  bool operator==(const AtlasTile&) const = default;
};

struct FaceAtlas {
  // T per face for uniform plans, kAtlasProbeCells (the grid the tiles are cut from) for
  // adaptive ones; 0 when no pixel sees the face.
  std::array<int, kFaceCount> tiles_per_face{};
  bool adaptive = false;         // FaceAtlasOptions::adaptive
  std::vector<AtlasTile> tiles;  // the tiles to render, any order
  int width = 0, height = 0;     // atlas texels used
  int gutter = 1;                // rendered texels around every tile
  double scale = 1.0;            // < 1 when every tile was shrunk by this factor to fit max_size
  int tiles_dropped = 0;         // tiles dropped outside FaceAtlasOptions::scene_cap
  // With FaceAtlasOptions::scene_cap: that cap widened by scene_margin_texels of this plan's
  // coarsest texel (max_texel_angle). A pixel whose rest direction lies outside it shows the
  // background: no scene texel is within a bilinear sample of it, and every dropped tile lies
  // beyond it by kSceneCapSlack.
  std::optional<DirectionCap> scene_cap;
  long long texels() const;  // texels rendered: every tile with its gutter
  // An upper bound on the angle one texel subtends at the eye, radians: the largest extent of
  // a texel in face-plane units (the face plane lies at unit distance or farther, so an extent
  // there is at least the angle it subtends). 0 without tiles.
  double max_texel_angle() const;
};

// FaceAtlasOptions::scene_margin_texels: the scene's cap of rest directions is widened by this
// many of the plan's coarsest texels. A texel is drawn when its centre is covered (points are 3
// texels wide: up to 2.2 texels from their direction) and a bilinear sample reads texels up to
// 1.5 texels from where it samples, so 4 is enough.
inline constexpr double kSceneCapMarginTexels = 4.0;

struct FaceAtlasOptions {
  double texels_per_pixel = 1.0;  // texels per output pixel where a tile is most magnified
  int gutter = 1;
  int max_size = 4096;  // atlas edge limit (and so a tile's)
  // What one more tile costs, in texels: its scene draw and its sphere draw call. The planner
  // minimises texels + tiles x this per face: over T in {1, 2, 4, ..., max_tiles}, or over the
  // k-d cuts (adaptive).
  double tile_cost_texels = 4096.0;
  int max_tiles = 16;      // uniform: a power of two, at most the sphere's cells per face edge
  double margin_px = 2.0;  // output pixels around the image that count as seen
  // Uniform: every face split T x T (T <= max_tiles). Adaptive: each face split recursively in
  // halves along s or t wherever that saves texels + tile cost (a k-d tree over the probe
  // grid, down to single probe cells; max_tiles does not apply), so tiles follow the
  // magnification's gradient. Adaptive tiles are for the per-pixel lookup, which finds them by
  // probe cell (atlas_cell_tiles), not for the sphere's per-tile triangle groups.
  bool adaptive = false;
  // The rest-frame cap of directions the scene lies in (box_direction_cap), when known. Tiles
  // whose rendered part lies farther from it than scene_margin_texels of the coarsest texel
  // are dropped: no output pixel sees the scene through them, so their pixels show the
  // background (the lookup tests the cap). The tiles kept are those of the plan without the
  // cap, split and sized alike, so they render the same texels. All are kept when the plan's
  // texels come out coarser than that estimate (an atlas shrunk to fit max_size).
  std::optional<DirectionCap> scene_cap;
  double scene_margin_texels = kSceneCapMarginTexels;
  bool operator==(const FaceAtlasOptions&) const = default;
};

// Radians between the lookup's cap (FaceAtlas::scene_cap) and the nearest dropped tile:
// room for the float rounding of the per-pixel lookup's own test against the cap.
inline constexpr double kSceneCapSlack = 1e-5;

// What the probes found in one probe cell of one face: whether some output pixel sees it, the
// largest output pixels per unit of s and of t there, and the seen points' face-plane box.
struct AtlasProbeCell {
  bool seen = false;
  double ds = 0.0, dt = 0.0;
  double s0 = 2.0, s1 = -2.0, t0 = 2.0, t1 = -2.0;
};
// The probe grids of all six faces (kAtlasProbeCells^2 cells each, row t major): the costly
// part of planning, which depends on beta, the view and FaceAtlasOptions::margin_px only.
struct FaceAtlasProbes {
  std::array<std::vector<AtlasProbeCell>, kFaceCount> cells;
};

// `stride` > 1 probes every stride-th corner only, each standing for the stride x stride cells
// around it (a quarter of the work at 2): enough for plans whose tiles span many probe cells
// (the sky grid's, physics/sky_tiles.h), not for the adaptive split down to single cells.
FaceAtlasProbes probe_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                                 double margin_px = FaceAtlasOptions{}.margin_px, int stride = 1);
// The plan from probes (every option but margin_px, which the probes already used).
FaceAtlas plan_face_atlas(const FaceAtlasProbes& probes, const FaceAtlasOptions& options);
// Both steps.
FaceAtlas plan_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                          const FaceAtlasOptions& options = {});

// The index into atlas.tiles of the tile covering each probe cell, face by face, row r (t)
// major: element (f * kAtlasProbeCells + r) * kAtlasProbeCells + c; -1 where no tile was
// planned (or one was dropped outside the scene's cap). Uniform and adaptive plans alike.
std::vector<int> atlas_cell_tiles(const FaceAtlas& atlas);

// The tile of a T-per-edge split that face-plane coordinate s falls in (equi-angular:
// boundaries at grid_coordinate(k, T)), clamped to 0..T-1.
int atlas_tile_index(double s, int tiles);

// Face texture coordinates (u, v) = ((s + 1) / 2, (t + 1) / 2) -> normalised atlas coordinates
// for a tile, as atlas = scale * uv + offset per axis: (scale_u, offset_u, scale_v, offset_v),
// for an atlas texture of atlas_width x atlas_height texels (which may exceed the atlas used).
glm::dvec4 atlas_uv_transform(const AtlasTile& tile, int gutter, int atlas_width, int atlas_height);

}  // namespace terrell::physics
