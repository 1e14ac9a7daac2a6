// Terrell physics: the face atlas (see face_atlas.h).
#include "renderer/physics/face_atlas.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "renderer/physics/relativity.h"
#include "renderer/physics/sphere_mesh.h"

namespace terrell::physics {

namespace {

constexpr int kCells = kAtlasProbeCells;
constexpr double kStep = 1e-4;  // face-coordinate step of the finite differences

using FaceProbes = std::vector<AtlasProbeCell>;  // kCells x kCells, row j (t) major

struct TileNeed {
  AtlasTile tile;
  double want_w = 0.0, want_h = 0.0;  // texels the rule asks for, before rounding
};

// Output pixels per unit of s and of t at face point (s, t); false when a neighbour falls
// behind the camera.
bool magnification(const glm::dvec3& beta, const PerspectiveView& view, int f, double s, double t,
                   const glm::dvec2& p, double* ds, double* dt) {
  const double hs = s < 0 ? kStep : -kStep, ht = t < 0 ? kStep : -kStep;
  const auto ps =
      project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s + hs, t), beta));
  const auto pt =
      project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s, t + ht), beta));
  if (!ps || !pt) return false;
  *ds = glm::length(*ps - p) / kStep;
  *dt = glm::length(*pt - p) / kStep;
  return true;
}

void mark(FaceProbes& cells, int ci, int cj, double s, double t, double ds, double dt) {
  if (ci < 0 || cj < 0 || ci >= kCells || cj >= kCells) return;
  AtlasProbeCell& c = cells[static_cast<std::size_t>(cj * kCells + ci)];
  c.seen = true;
  c.ds = std::max(c.ds, ds);
  c.dt = std::max(c.dt, dt);
  c.s0 = std::min(c.s0, s);
  c.s1 = std::max(c.s1, s);
  c.t0 = std::min(c.t0, t);
  c.t1 = std::max(c.t1, t);
}

int texels_for(double want, int max_texels) {
  // 512.0000001 is 512: the rule's product carries rounding noise.
  const int n = static_cast<int>(std::ceil(want * (1.0 - 1e-9)));
  return std::clamp(n, 2, std::max(2, max_texels));
}

// What a rectangle of probe cells saw: the cells' AtlasProbeCell merged, and the seen cells'
// box.
struct RegionProbe {
  AtlasProbeCell probe;
  int ci0 = kCells, ci1 = -1, cj0 = kCells, cj1 = -1;  // seen cells, inclusive
};

RegionProbe merge(const RegionProbe& a, const RegionProbe& b) {
  if (!a.probe.seen) return b;
  if (!b.probe.seen) return a;
  RegionProbe m;
  m.probe.seen = true;
  m.probe.ds = std::max(a.probe.ds, b.probe.ds);
  m.probe.dt = std::max(a.probe.dt, b.probe.dt);
  m.probe.s0 = std::min(a.probe.s0, b.probe.s0);
  m.probe.s1 = std::max(a.probe.s1, b.probe.s1);
  m.probe.t0 = std::min(a.probe.t0, b.probe.t0);
  m.probe.t1 = std::max(a.probe.t1, b.probe.t1);
  m.ci0 = std::min(a.ci0, b.ci0);
  m.ci1 = std::max(a.ci1, b.ci1);
  m.cj0 = std::min(a.cj0, b.cj0);
  m.cj1 = std::max(a.cj1, b.cj1);
  return m;
}

RegionProbe cell_region(const FaceProbes& cells, int ci, int cj) {
  RegionProbe r;
  r.probe = cells[static_cast<std::size_t>(cj * kCells + ci)];
  if (r.probe.seen) {
    r.ci0 = r.ci1 = ci;
    r.cj0 = r.cj1 = cj;
  }
  return r;
}

// What probe cells [ci0, ci1) x [cj0, cj1) of face f, which saw `r`, need as one tile.
TileNeed region_need(int f, const RegionProbe& r, int ci0, int ci1, int cj0, int cj1,
                     double quality) {
  TileNeed n;
  n.tile.face = f;
  n.tile.c0 = ci0;
  n.tile.c1 = ci1;
  n.tile.r0 = cj0;
  n.tile.r1 = cj1;
  const AtlasProbeCell& c = r.probe;
  // The seen points' box padded by two texels (the grown image's margin already covers the
  // pixels between samples), within the seen cells' box: where the view is magnified far
  // beyond a probe cell, the points are what bound it.
  const double pad_s = 2.0 / (c.ds * quality), pad_t = 2.0 / (c.dt * quality);
  n.tile.s0 = std::max(grid_coordinate(r.ci0, kCells), c.s0 - pad_s);
  n.tile.s1 = std::min(grid_coordinate(r.ci1 + 1, kCells), c.s1 + pad_s);
  n.tile.t0 = std::max(grid_coordinate(r.cj0, kCells), c.t0 - pad_t);
  n.tile.t1 = std::min(grid_coordinate(r.cj1 + 1, kCells), c.t1 + pad_t);
  n.want_w = c.ds * (n.tile.s1 - n.tile.s0) * quality;
  n.want_h = c.dt * (n.tile.t1 - n.tile.t0) * quality;
  return n;
}

// The tiles of face f split T x T, with what they need; only tiles some probe cell sees.
std::vector<TileNeed> face_tiles(int f, const FaceProbes& cells, int tiles, double quality) {
  std::vector<TileNeed> out;
  const int per = kCells / tiles;
  for (int j = 0; j < tiles; ++j) {
    for (int i = 0; i < tiles; ++i) {
      RegionProbe r;
      for (int cj = j * per; cj < (j + 1) * per; ++cj)
        for (int ci = i * per; ci < (i + 1) * per; ++ci) r = merge(r, cell_region(cells, ci, cj));
      if (!r.probe.seen) continue;
      TileNeed n = region_need(f, r, i * per, (i + 1) * per, j * per, (j + 1) * per, quality);
      n.tile.tiles = tiles;
      n.tile.i = i;
      n.tile.j = j;
      out.push_back(n);
    }
  }
  return out;
}

// What the planners minimise for a need rendered as one tile: its texels (gutter included)
// + the tile cost.
double tile_cost(const TileNeed& n, int max_tile, int g2, double per_tile) {
  return static_cast<double>(texels_for(n.want_w, max_tile) + g2) *
             (texels_for(n.want_h, max_tile) + g2) +
         per_tile;
}

// The adaptive split of a face: a k-d tree over the probe grid's dyadic rectangles, each one
// tile or halved along s or t, whichever of the three costs least (texels + tiles x the tile
// cost). Every dyadic rectangle is solved once; its probe summary merges its two halves.
constexpr int kLevels = 6;  // 2^6 = kCells probe cells an edge
static_assert((1 << kLevels) == kCells);
constexpr int kIntervals = 2 * kCells - 1;  // dyadic intervals of the probe grid's edge

// A dyadic rectangle: 2^ls intervals along s, the ks-th of them; likewise along t.
struct Dyadic {
  int ls = 0, ks = 0, lt = 0, kt = 0;
};

struct KdNode {
  bool done = false;
  RegionProbe region;
  double cost = 0.0;
  int choice = -1;  // -1 unseen, 0 one tile, 1 halves along s, 2 halves along t
};

// One face's k-d plan in the making: what it costs, and a node per dyadic rectangle (about
// 1.5 MB, made only for adaptive plans and reused face after face).
struct KdPlan {
  int face = 0;
  const FaceProbes* cells = nullptr;
  double quality = 1.0;
  int max_tile = 2, g2 = 0;
  double per_tile = 0.0;
  std::vector<KdNode> nodes;
};

KdNode& kd_node(KdPlan& kd, const Dyadic& d) {
  const int is = (1 << d.ls) - 1 + d.ks, it = (1 << d.lt) - 1 + d.kt;
  return kd.nodes[static_cast<std::size_t>(is * kIntervals + it)];
}

TileNeed kd_need(const KdPlan& kd, const KdNode& n, const Dyadic& d) {
  const int ws = kCells >> d.ls, wt = kCells >> d.lt;
  return region_need(kd.face, n.region, d.ks * ws, (d.ks + 1) * ws, d.kt * wt, (d.kt + 1) * wt,
                     kd.quality);
}

// Fills the node's region summary and cheapest cost (and those of every node below it).
const KdNode& kd_solve(KdPlan& kd, const Dyadic& d) {
  KdNode& n = kd_node(kd, d);
  if (n.done) return n;
  n.done = true;
  double split_s = -1.0, split_t = -1.0;
  if (d.ls < kLevels) {
    const KdNode& a = kd_solve(kd, {d.ls + 1, 2 * d.ks, d.lt, d.kt});
    const KdNode& b = kd_solve(kd, {d.ls + 1, 2 * d.ks + 1, d.lt, d.kt});
    n.region = merge(a.region, b.region);
    split_s = a.cost + b.cost;
  }
  if (d.lt < kLevels) {
    const KdNode& a = kd_solve(kd, {d.ls, d.ks, d.lt + 1, 2 * d.kt});
    const KdNode& b = kd_solve(kd, {d.ls, d.ks, d.lt + 1, 2 * d.kt + 1});
    if (d.ls == kLevels) n.region = merge(a.region, b.region);
    split_t = a.cost + b.cost;
  }
  if (d.ls == kLevels && d.lt == kLevels) n.region = cell_region(*kd.cells, d.ks, d.kt);
  if (!n.region.probe.seen) return n;  // cost 0, no tile
  n.choice = 0;
  n.cost = tile_cost(kd_need(kd, n, d), kd.max_tile, kd.g2, kd.per_tile);
  if (split_s >= 0.0 && split_s < n.cost) {
    n.cost = split_s;
    n.choice = 1;
  }
  if (split_t >= 0.0 && split_t < n.cost) {
    n.cost = split_t;
    n.choice = 2;
  }
  return n;
}

// The tiles of the solved node's cheapest split.
void kd_collect(KdPlan& kd, const Dyadic& d, std::vector<TileNeed>* out) {
  const KdNode& n = kd_node(kd, d);
  if (n.choice == 0) {
    TileNeed t = kd_need(kd, n, d);
    t.tile.tiles = 0;
    out->push_back(t);
  } else if (n.choice == 1) {
    kd_collect(kd, {d.ls + 1, 2 * d.ks, d.lt, d.kt}, out);
    kd_collect(kd, {d.ls + 1, 2 * d.ks + 1, d.lt, d.kt}, out);
  } else if (n.choice == 2) {
    kd_collect(kd, {d.ls, d.ks, d.lt + 1, 2 * d.kt}, out);
    kd_collect(kd, {d.ls, d.ks, d.lt + 1, 2 * d.kt + 1}, out);
  }
}

// The adaptive tiles of face f (none when no probe cell of it is seen).
std::vector<TileNeed> adaptive_face_tiles(KdPlan& kd, int f, const FaceProbes& cells) {
  std::vector<TileNeed> out;
  if (std::none_of(cells.begin(), cells.end(), [](const AtlasProbeCell& c) { return c.seen; })) {
    return out;
  }
  kd.face = f;
  kd.cells = &cells;
  std::fill(kd.nodes.begin(), kd.nodes.end(), KdNode{});
  kd_solve(kd, {});
  kd_collect(kd, {}, &out);
  return out;
}

// Step 3 of planning: per face, the split with the fewest texels + tiles x tile cost: T x T for
// the best T, or the adaptive k-d split. Fills the atlas's tiles_per_face and adaptive flag.
std::vector<TileNeed> plan_tiles(const std::array<FaceProbes, kFaceCount>& probes,
                                 const FaceAtlasOptions& o, int max_tile, int g2,
                                 FaceAtlas& atlas) {
  const int max_tiles = std::min(o.max_tiles, kCells);
  atlas.adaptive = o.adaptive;
  KdPlan kd{0, nullptr, o.texels_per_pixel, max_tile, g2, o.tile_cost_texels, {}};
  if (o.adaptive) kd.nodes.resize(static_cast<std::size_t>(kIntervals * kIntervals));
  std::vector<TileNeed> needs;
  for (int f = 0; f < kFaceCount; ++f) {
    const FaceProbes& cells = probes[static_cast<std::size_t>(f)];
    std::vector<TileNeed> best;
    if (o.adaptive) {
      best = adaptive_face_tiles(kd, f, cells);
      if (best.empty()) continue;
      atlas.tiles_per_face[static_cast<std::size_t>(f)] = kCells;
    } else {
      double best_cost = 0.0;
      for (int tiles = 1; tiles <= max_tiles; tiles *= 2) {
        std::vector<TileNeed> cand = face_tiles(f, cells, tiles, o.texels_per_pixel);
        if (cand.empty()) break;  // the face is not seen at all
        double cost = 0.0;
        for (const TileNeed& n : cand) cost += tile_cost(n, max_tile, g2, o.tile_cost_texels);
        if (best.empty() || cost < best_cost) {
          best = std::move(cand);
          best_cost = cost;
        }
      }
      if (best.empty()) continue;
      atlas.tiles_per_face[static_cast<std::size_t>(f)] = best.front().tile.tiles;
    }
    needs.insert(needs.end(), best.begin(), best.end());
  }
  return needs;
}

// Shelf packing, tallest first, into rows `width` texels wide; returns the height used.
int pack(std::vector<AtlasTile>& tiles, int gutter, int width) {
  std::vector<std::size_t> order(tiles.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (tiles[a].height != tiles[b].height) return tiles[a].height > tiles[b].height;
    return tiles[a].width > tiles[b].width;
  });
  int x = 0, y = 0, shelf = 0;
  for (std::size_t k : order) {
    AtlasTile& t = tiles[k];
    const int w = t.width + 2 * gutter, h = t.height + 2 * gutter;
    if (x > 0 && x + w > width) {
      y += shelf;
      x = 0;
      shelf = 0;
    }
    t.x = x;
    t.y = y;
    x += w;
    shelf = std::max(shelf, h);
  }
  return y + shelf;
}

}  // namespace

long long FaceAtlas::texels() const {
  long long n = 0;
  for (const AtlasTile& t : tiles) {
    n += static_cast<long long>(t.width + 2 * gutter) * (t.height + 2 * gutter);
  }
  return n;
}

double FaceAtlas::max_texel_angle() const {
  double a = 0.0;
  for (const AtlasTile& t : tiles) {
    if (t.width > 0) a = std::max(a, (t.s1 - t.s0) / t.width);
    if (t.height > 0) a = std::max(a, (t.t1 - t.t0) / t.height);
  }
  return a;
}

std::vector<int> atlas_cell_tiles(const FaceAtlas& atlas) {
  constexpr int kFace = kAtlasProbeCells * kAtlasProbeCells;
  std::vector<int> cells(static_cast<std::size_t>(kFaceCount * kFace), -1);
  for (std::size_t k = 0; k < atlas.tiles.size(); ++k) {
    const AtlasTile& t = atlas.tiles[k];
    if (t.face < 0 || t.face >= kFaceCount) continue;
    for (int r = std::max(0, t.r0); r < std::min(kAtlasProbeCells, t.r1); ++r) {
      for (int c = std::max(0, t.c0); c < std::min(kAtlasProbeCells, t.c1); ++c) {
        cells[static_cast<std::size_t>(t.face * kFace + r * kAtlasProbeCells + c)] =
            static_cast<int>(k);
      }
    }
  }
  return cells;
}

int atlas_tile_index(double s, int tiles) {
  const double k = std::floor(0.5 * (std::atan(s) / 0.7853981633974483 + 1.0) * tiles);
  return std::clamp(static_cast<int>(k), 0, tiles - 1);
}

glm::dvec4 atlas_uv_transform(const AtlasTile& tile, int gutter, int atlas_width,
                              int atlas_height) {
  // Texel x inside the tile = (s - s0) / (s1 - s0) * width, s = 2u - 1.
  const double kx = tile.width / (tile.s1 - tile.s0), ky = tile.height / (tile.t1 - tile.t0);
  const double aw = atlas_width, ah = atlas_height;
  return {2.0 * kx / aw, (tile.x + gutter - (1.0 + tile.s0) * kx) / aw, 2.0 * ky / ah,
          (tile.y + gutter - (1.0 + tile.t0) * ky) / ah};
}

FaceAtlasProbes probe_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                                 double margin_px, int stride) {
  stride = std::clamp(stride, 1, kCells);
  const double x0 = -margin_px, y0 = -margin_px;
  const double x1 = view.width + margin_px, y1 = view.height + margin_px;
  auto inside = [&](const glm::dvec2& p) {
    return p.x >= x0 && p.y >= y0 && p.x <= x1 && p.y <= y1;
  };

  // 1. Probes at every probe-cell corner: the magnification there, given to the (up to four)
  //    cells around it when the corner is seen.
  FaceAtlasProbes result;
  std::array<FaceProbes, kFaceCount>& probes = result.cells;
  std::vector<double> grid(kCells + 1);
  for (int i = 0; i <= kCells; ++i) grid[static_cast<std::size_t>(i)] = grid_coordinate(i, kCells);
  for (int f = 0; f < kFaceCount; ++f) {
    FaceProbes& cells = probes[static_cast<std::size_t>(f)];
    cells.assign(static_cast<std::size_t>(kCells * kCells), AtlasProbeCell{});
    for (int b = 0; b <= kCells; b += stride) {
      for (int a = 0; a <= kCells; a += stride) {
        const double s = grid[static_cast<std::size_t>(a)], t = grid[static_cast<std::size_t>(b)];
        const auto p =
            project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s, t), beta));
        if (!p || !inside(*p)) continue;
        double ds = 0.0, dt = 0.0;
        if (!magnification(beta, view, f, s, t, *p, &ds, &dt)) continue;
        for (int cj = b - stride; cj < b + stride; ++cj)
          for (int ci = a - stride; ci < a + stride; ++ci) mark(cells, ci, cj, s, t, ds, dt);
      }
    }
  }
  // 2. The grown image's border, at most a pixel apart, mapped back to the rest frame: finds
  //    the cells the image reaches into without covering a corner (the map is a local
  //    diffeomorphism, so a region's extremes lie on the image border or on cell edges).
  auto border = [&](double x, double y) {
    const glm::dvec3 rest = aberrate_to_rest(pixel_to_direction(view, glm::dvec2(x, y)), beta);
    const FaceCoord c = direction_to_face(rest);
    const double s = 2.0 * c.u - 1.0, t = 2.0 * c.v - 1.0;
    const auto p =
        project_to_pixel(view, aberrate_to_observer(face_direction_st(c.face, s, t), beta));
    double ds = 0.0, dt = 0.0;
    if (!p || !magnification(beta, view, c.face, s, t, *p, &ds, &dt)) return;
    mark(probes[static_cast<std::size_t>(c.face)], atlas_tile_index(s, kCells),
         atlas_tile_index(t, kCells), s, t, ds, dt);
  };
  for_each_border_point(view, margin_px, border);
  return result;
}

FaceAtlas plan_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                          const FaceAtlasOptions& o) {
  return plan_face_atlas(probe_face_atlas(beta, view, o.margin_px), o);
}

// Step 4's tries: each shrinks by at least 2 % (0.98^400 < 1e-3).
constexpr int kMaxPackAttempts = 400;

FaceAtlas plan_face_atlas(const FaceAtlasProbes& seen_probes, const FaceAtlasOptions& o) {
  FaceAtlas atlas;
  atlas.gutter = std::max(0, o.gutter);
  const std::array<FaceProbes, kFaceCount>& probes = seen_probes.cells;

  // 3. Per face, the split with the fewest texels + tiles x tile cost.
  const int max_tile = std::max(2, o.max_size - 2 * atlas.gutter);
  const int g2 = 2 * atlas.gutter;
  std::vector<TileNeed> needs = plan_tiles(probes, o, max_tile, g2, atlas);

  // The scene's cap: tiles whose rendered part lies wholly farther from it than the margin are
  // dropped; the others keep the split and extent they have without the cap (so they render the
  // same texels). The margin is scene_margin_texels of the coarsest texel of any tile at full
  // scale: no texel is coarser unless the atlas is shrunk (checked at the end).
  double nearest_dropped = 4.0;  // radians, more than pi: none dropped
  if (o.scene_cap) {
    double coarsest = 0.0;
    for (const TileNeed& n : needs) {
      coarsest = std::max({coarsest, (n.tile.s1 - n.tile.s0) / texels_for(n.want_w, max_tile),
                           (n.tile.t1 - n.tile.t0) / texels_for(n.want_h, max_tile)});
    }
    const double keep_within =
        o.scene_cap->radius + o.scene_margin_texels * coarsest + 2.0 * kSceneCapSlack;
    std::vector<TileNeed> kept;
    for (const TileNeed& n : needs) {
      const double away = angle_to_face_rect(o.scene_cap->axis, n.tile.face, n.tile.s0, n.tile.s1,
                                             n.tile.t0, n.tile.t1);
      if (away <= keep_within) {
        kept.push_back(n);
      } else {
        ++atlas.tiles_dropped;
        nearest_dropped = std::min(nearest_dropped, away);
      }
    }
    needs = std::move(kept);
  }

  // 4. Pack; shrink every tile alike until the atlas fits max_size. A tile capped at max_tile
  // shrinks only once its scaled want falls below the cap, so an atlas just over the limit
  // (small steps) with such a tile can need many steps: enough that any want reaches the cap.
  for (int attempt = 0; attempt < kMaxPackAttempts; ++attempt) {
    atlas.tiles.clear();
    long long area = 0;
    int widest = 0;
    for (const TileNeed& n : needs) {
      AtlasTile t = n.tile;
      t.width = texels_for(n.want_w * atlas.scale, max_tile);
      t.height = texels_for(n.want_h * atlas.scale, max_tile);
      area += static_cast<long long>(t.width + g2) * (t.height + g2);
      widest = std::max(widest, t.width + g2);
      atlas.tiles.push_back(t);
    }
    const int side = static_cast<int>(std::ceil(std::sqrt(1.1 * static_cast<double>(area))));
    const int width = std::min(o.max_size, std::max(widest, (side + 7) / 8 * 8));
    const int height = atlas.tiles.empty() ? 0 : pack(atlas.tiles, atlas.gutter, width);
    atlas.width = atlas.tiles.empty() ? 0 : width;
    atlas.height = height;
    if (height <= o.max_size) break;
    atlas.scale *= std::max(0.5, 0.98 * std::sqrt(static_cast<double>(o.max_size) / height));
  }
  if (o.scene_cap) {
    // Dropped tiles must lie beyond the margin the final texels need (by the slack), else the
    // plan keeps them all. The lookup's cap: the scene's widened by that margin.
    const double margin_now = o.scene_margin_texels * atlas.max_texel_angle();
    if (atlas.tiles_dropped > 0 &&
        !(o.scene_cap->radius + margin_now + kSceneCapSlack < nearest_dropped)) {
      FaceAtlasOptions keep = o;
      keep.scene_cap.reset();
      atlas = plan_face_atlas(seen_probes, keep);
    }
    DirectionCap lookup = *o.scene_cap;
    lookup.radius += o.scene_margin_texels * atlas.max_texel_angle();
    atlas.scene_cap = lookup;
  }
  return atlas;
}

}  // namespace terrell::physics
