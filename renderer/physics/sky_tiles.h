// Terrell physics: the rest-frame sky on a fixed grid, so that frames can share it. The face
// atlas (face_atlas.h) cuts and places tiles afresh for every view, so two frames almost never
// share one. Here every face is cut into the same kSkyTilesPerEdge x kSkyTilesPerEdge tiles of
// its equi-angular grid (kSkyCellsPerTile probe cells an edge) and each tile is rendered whole,
// square, at the texel count the 1/D rule asks for its most magnified seen point (rounded up,
// as the atlas rounds): a tile's texels then depend only on the sky (the scene, the eye, the
// background), its place and its texel count, never on the view, the velocity or the other
// tiles, so a tile rendered for one frame can serve a later frame that needs it at that count or
// a little fewer (pipeline/sky_cache.h). Each tile lives in a square slot of a power of two
// texels (its texels and gutter, rounded up) so that slots pack without gaps. GLM only.
#pragma once

#include "renderer/physics/face_atlas.h"

namespace terrell::physics {

// Tiles per face edge (a divisor of kAtlasProbeCells) and probe cells per tile edge.
inline constexpr int kSkyTilesPerEdge = 16;
inline constexpr int kSkyCellsPerTile = kAtlasProbeCells / kSkyTilesPerEdge;
static_assert(kSkyCellsPerTile * kSkyTilesPerEdge == kAtlasProbeCells);
// The smallest slot edge, texels (gutter included).
inline constexpr int kSkyMinSlot = 8;
// Rendered texels around each tile: the lookup's footprint filter reads up to a texel beyond
// its bilinear tap (pipeline/atlas_pass.cpp), so two keep every read inside the tile's slot.
inline constexpr int kSkyGutter = 2;

// The fewest texels a tile is rendered with: where the sky is squeezed (ahead at speed) hundreds
// of tiles want 2 to 4, and their wants' rounding moves from frame to frame, each move a scene
// draw; at 8 they hold still, and the lookup's footprint filter averages what they hold over the
// pixel.
inline constexpr int kSkyMinTexels = 8;

// Texels an edge for a tile that must hold `want`: rounded up (512.0000001 is 512), at least
// kSkyMinTexels,
// at most what the largest power-of-two slot <= max_slot holds inside its gutter (then coarser
// than wanted, as the atlas clamps at its limit).
int sky_tile_texels(double want, int gutter, int max_slot);

// The slot of a tile of `texels` an edge: the smallest power of two >= texels + 2 gutter, at
// least kSkyMinSlot.
int sky_slot_edge(int texels, int gutter);
inline int sky_slot_of(const AtlasTile& tile, int gutter) {
  return sky_slot_edge(tile.width, gutter);
}

// Grid tile (face, i, j) (i along s, j along t) rendered whole, `texels` an edge, its gutter's
// lower-left corner at atlas texel (x, y): an AtlasTile of the uniform kind
// (tiles = kSkyTilesPerEdge).
AtlasTile sky_tile(int face, int i, int j, int texels, int x = 0, int y = 0);

// The seen grid tiles of a view, each at its texel count: a FaceAtlas of sky_tile()s, not packed
// (x = y = 0, width = height = 0: the sky cache places them). Uses the options' texels_per_pixel,
// gutter, max_size (the largest slot) and scene_cap like plan_face_atlas: tiles farther from the
// cap than scene_margin_texels of the coarsest wanted texel are dropped, and the lookup's cap is
// the scene's widened by that margin (the tiles a cache holds are at least as fine).
FaceAtlas plan_sky_atlas(const FaceAtlasProbes& probes, const FaceAtlasOptions& options);

}  // namespace terrell::physics
