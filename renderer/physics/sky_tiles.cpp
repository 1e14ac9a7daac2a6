// Terrell physics: the rest-frame sky on a fixed grid (see sky_tiles.h).
#include "renderer/physics/sky_tiles.h"

#include <algorithm>
#include <cmath>

#include "renderer/physics/direction_cap.h"
#include "renderer/physics/sphere_mesh.h"

namespace terrell::physics {

int sky_tile_texels(double want, int gutter, int max_slot) {
  int top = kSkyMinSlot;
  while (top * 2 <= max_slot) top *= 2;
  const int n = static_cast<int>(std::ceil(want * (1.0 - 1e-9)));
  return std::clamp(n, kSkyMinTexels, std::max(kSkyMinTexels, top - 2 * gutter));
}

int sky_slot_edge(int texels, int gutter) {
  int slot = kSkyMinSlot;
  while (slot < texels + 2 * gutter) slot *= 2;
  return slot;
}

AtlasTile sky_tile(int face, int i, int j, int texels, int x, int y) {
  AtlasTile t;
  t.face = face;
  t.tiles = kSkyTilesPerEdge;
  t.i = i;
  t.j = j;
  t.c0 = i * kSkyCellsPerTile;
  t.c1 = t.c0 + kSkyCellsPerTile;
  t.r0 = j * kSkyCellsPerTile;
  t.r1 = t.r0 + kSkyCellsPerTile;
  t.s0 = grid_coordinate(i, kSkyTilesPerEdge);
  t.s1 = grid_coordinate(i + 1, kSkyTilesPerEdge);
  t.t0 = grid_coordinate(j, kSkyTilesPerEdge);
  t.t1 = grid_coordinate(j + 1, kSkyTilesPerEdge);
  t.width = t.height = texels;
  t.x = x;
  t.y = y;
  return t;
}

namespace {

// The texels an edge tile (face, i, j) wants: the largest output pixels per unit of s (t) over
// its seen probe cells times its extent along s (t), times texels per pixel; < 0 when unseen.
double tile_want(const std::vector<AtlasProbeCell>& cells, int i, int j, double quality) {
  double ds = 0.0, dt = 0.0;
  bool seen = false;
  for (int r = j * kSkyCellsPerTile; r < (j + 1) * kSkyCellsPerTile; ++r) {
    for (int c = i * kSkyCellsPerTile; c < (i + 1) * kSkyCellsPerTile; ++c) {
      const AtlasProbeCell& p = cells[static_cast<std::size_t>(r * kAtlasProbeCells + c)];
      if (!p.seen) continue;
      seen = true;
      ds = std::max(ds, p.ds);
      dt = std::max(dt, p.dt);
    }
  }
  if (!seen) return -1.0;
  const double ws = grid_coordinate(i + 1, kSkyTilesPerEdge) - grid_coordinate(i, kSkyTilesPerEdge);
  const double wt = grid_coordinate(j + 1, kSkyTilesPerEdge) - grid_coordinate(j, kSkyTilesPerEdge);
  return std::max(ds * ws, dt * wt) * quality;
}

}  // namespace

FaceAtlas plan_sky_atlas(const FaceAtlasProbes& probes, const FaceAtlasOptions& o) {
  FaceAtlas atlas;
  atlas.gutter = std::max(0, o.gutter);
  const int max_slot = std::max(kSkyMinSlot, o.max_size);
  for (int f = 0; f < kFaceCount; ++f) {
    const auto& cells = probes.cells[static_cast<std::size_t>(f)];
    for (int j = 0; j < kSkyTilesPerEdge; ++j) {
      for (int i = 0; i < kSkyTilesPerEdge; ++i) {
        const double want = tile_want(cells, i, j, o.texels_per_pixel);
        if (want < 0.0) continue;
        atlas.tiles.push_back(sky_tile(f, i, j, sky_tile_texels(want, atlas.gutter, max_slot)));
        atlas.tiles_per_face[static_cast<std::size_t>(f)] = kSkyTilesPerEdge;
      }
    }
  }
  if (!o.scene_cap) return atlas;
  // The margin is that of the coarsest planned texel; a cache serves each tile at its texel
  // count or more, so no texel the lookup reads is coarser.
  const double margin = o.scene_margin_texels * atlas.max_texel_angle();
  const double keep_within = o.scene_cap->radius + margin + 2.0 * kSceneCapSlack;
  std::vector<AtlasTile> kept;
  for (const AtlasTile& t : atlas.tiles) {
    if (angle_to_face_rect(o.scene_cap->axis, t.face, t.s0, t.s1, t.t0, t.t1) <= keep_within) {
      kept.push_back(t);
    } else {
      ++atlas.tiles_dropped;
    }
  }
  atlas.tiles = std::move(kept);
  DirectionCap lookup = *o.scene_cap;
  lookup.radius += margin;
  atlas.scene_cap = lookup;
  return atlas;
}

}  // namespace terrell::physics
