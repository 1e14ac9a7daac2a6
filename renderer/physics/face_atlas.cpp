// Terrell physics: the face atlas (see face_atlas.h).
#include "renderer/physics/face_atlas.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "renderer/physics/relativity.h"
#include "renderer/physics/sphere_mesh.h"

namespace terrell::physics {

namespace {

constexpr int kCells = kAtlasProbeCells;
constexpr double kStep = 1e-4;  // face-coordinate step of the finite differences

// What the probes found in one probe cell of one face.
struct CellProbe {
  bool seen = false;
  double ds = 0.0, dt = 0.0;  // largest output pixels per unit of s and of t
  // The seen points' bounding box (corners inside the grown image, border samples).
  double s0 = 2.0, s1 = -2.0, t0 = 2.0, t1 = -2.0;
};
using FaceProbes = std::vector<CellProbe>;  // kCells x kCells, row j (t) major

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
  CellProbe& c = cells[static_cast<std::size_t>(cj * kCells + ci)];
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

// What a rectangle of probe cells saw: the cells' CellProbe merged, and the seen cells' box.
struct RegionProbe {
  CellProbe probe;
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
  const CellProbe& c = r.probe;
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

// Texels + tile cost of rendering a need as one tile.
double tile_cost(const TileNeed& n, int max_tile, int g2, double per_tile) {
  return static_cast<double>(texels_for(n.want_w, max_tile) + g2) *
             (texels_for(n.want_h, max_tile) + g2) +
         per_tile;
}

// The adaptive split of a face: a k-d tree over the probe grid's dyadic rectangles, each one
// tile or halved along s or t, whichever of the three costs least (texels + tiles x per_tile).
// Every dyadic rectangle is visited once; its probe summary merges its two halves.
class KdPlanner {
 public:
  KdPlanner(double quality, int max_tile, int g2, double per_tile)
      : quality_(quality),
        max_tile_(max_tile),
        g2_(g2),
        per_tile_(per_tile),
        nodes_(static_cast<std::size_t>(kIds * kIds)) {}

  void plan(int f, const FaceProbes& cells, std::vector<TileNeed>* out) {
    f_ = f;
    cells_ = &cells;
    std::fill(nodes_.begin(), nodes_.end(), Node{});
    solve(0, 0, 0, 0);
    collect(0, 0, 0, 0, out);
  }

 private:
  static constexpr int kLevels = 6;  // 2^6 = kCells probe cells an edge
  static_assert((1 << kLevels) == kCells);
  static constexpr int kIds = 2 * kCells - 1;  // dyadic intervals of the probe grid's edge
  // A dyadic interval: level l (2^l intervals an edge), index k.
  static int id(int l, int k) { return (1 << l) - 1 + k; }
  struct Node {
    bool done = false;
    RegionProbe region;
    double cost = 0.0;
    int choice = -1;  // -1 unseen, 0 one tile, 1 halves along s, 2 halves along t
  };
  Node& node(int ls, int ks, int lt, int kt) {
    return nodes_[static_cast<std::size_t>(id(ls, ks) * kIds + id(lt, kt))];
  }
  TileNeed need(const Node& n, int ls, int ks, int lt, int kt) const {
    const int ws = kCells >> ls, wt = kCells >> lt;
    return region_need(f_, n.region, ks * ws, (ks + 1) * ws, kt * wt, (kt + 1) * wt, quality_);
  }

  // Fills the node's region summary and cheapest cost (and those of every node below it).
  const Node& solve(int ls, int ks, int lt, int kt) {
    Node& n = node(ls, ks, lt, kt);
    if (n.done) return n;
    n.done = true;
    double split_s = -1.0, split_t = -1.0;
    if (ls < kLevels) {
      const Node& a = solve(ls + 1, 2 * ks, lt, kt);
      const Node& b = solve(ls + 1, 2 * ks + 1, lt, kt);
      n.region = merge(a.region, b.region);
      split_s = a.cost + b.cost;
    }
    if (lt < kLevels) {
      const Node& a = solve(ls, ks, lt + 1, 2 * kt);
      const Node& b = solve(ls, ks, lt + 1, 2 * kt + 1);
      if (ls == kLevels) n.region = merge(a.region, b.region);
      split_t = a.cost + b.cost;
    }
    if (ls == kLevels && lt == kLevels) n.region = cell_region(*cells_, ks, kt);
    if (!n.region.probe.seen) return n;  // cost 0, no tile
    n.choice = 0;
    n.cost = tile_cost(need(n, ls, ks, lt, kt), max_tile_, g2_, per_tile_);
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

  void collect(int ls, int ks, int lt, int kt, std::vector<TileNeed>* out) {
    const Node& n = node(ls, ks, lt, kt);
    if (n.choice == 0) {
      TileNeed t = need(n, ls, ks, lt, kt);
      t.tile.tiles = 0;
      out->push_back(t);
    } else if (n.choice == 1) {
      collect(ls + 1, 2 * ks, lt, kt, out);
      collect(ls + 1, 2 * ks + 1, lt, kt, out);
    } else if (n.choice == 2) {
      collect(ls, ks, lt + 1, 2 * kt, out);
      collect(ls, ks, lt + 1, 2 * kt + 1, out);
    }
  }

  double quality_;
  int max_tile_, g2_;
  double per_tile_;
  int f_ = 0;
  const FaceProbes* cells_ = nullptr;
  std::vector<Node> nodes_;
};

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

FaceAtlas plan_face_atlas(const glm::dvec3& beta, const PerspectiveView& view,
                          const FaceAtlasOptions& o) {
  FaceAtlas atlas;
  atlas.gutter = std::max(0, o.gutter);
  const double x0 = -o.margin_px, y0 = -o.margin_px;
  const double x1 = view.width + o.margin_px, y1 = view.height + o.margin_px;
  auto inside = [&](const glm::dvec2& p) {
    return p.x >= x0 && p.y >= y0 && p.x <= x1 && p.y <= y1;
  };

  // 1. Probes at every probe-cell corner: the magnification there, given to the (up to four)
  //    cells around it when the corner is seen.
  std::array<FaceProbes, kFaceCount> probes;
  std::vector<double> grid(kCells + 1);
  for (int i = 0; i <= kCells; ++i) grid[static_cast<std::size_t>(i)] = grid_coordinate(i, kCells);
  for (int f = 0; f < kFaceCount; ++f) {
    FaceProbes& cells = probes[static_cast<std::size_t>(f)];
    cells.assign(static_cast<std::size_t>(kCells * kCells), CellProbe{});
    for (int b = 0; b <= kCells; ++b) {
      for (int a = 0; a <= kCells; ++a) {
        const double s = grid[static_cast<std::size_t>(a)], t = grid[static_cast<std::size_t>(b)];
        const auto p =
            project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s, t), beta));
        if (!p || !inside(*p)) continue;
        double ds = 0.0, dt = 0.0;
        if (!magnification(beta, view, f, s, t, *p, &ds, &dt)) continue;
        for (int cj = b - 1; cj <= b; ++cj)
          for (int ci = a - 1; ci <= a; ++ci) mark(cells, ci, cj, s, t, ds, dt);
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
  for_each_border_point(view, o.margin_px, border);

  // 3. Per face, the split with the fewest texels + tiles x tile cost: T x T for the best T,
  //    or the adaptive k-d split.
  const int max_tile = std::max(2, o.max_size - 2 * atlas.gutter);
  const int g2 = 2 * atlas.gutter;
  const int max_tiles = std::clamp(o.max_tiles, 1, kMaxAtlasTiles);
  atlas.adaptive = o.adaptive;
  std::optional<KdPlanner> kd;  // its node table (about 1.5 MB) only for adaptive plans
  if (o.adaptive) kd.emplace(o.texels_per_pixel, max_tile, g2, o.tile_cost_texels);
  std::vector<TileNeed> needs;
  for (int f = 0; f < kFaceCount; ++f) {
    const FaceProbes& cells = probes[static_cast<std::size_t>(f)];
    std::vector<TileNeed> best;
    if (o.adaptive) {
      kd->plan(f, cells, &best);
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

  // 4. Pack; shrink every tile alike until the atlas fits max_size.
  for (int attempt = 0; attempt < 32; ++attempt) {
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
  return atlas;
}

}  // namespace terrell::physics
