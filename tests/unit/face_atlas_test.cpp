// Terrell physics tests: the face atlas (physics/face_atlas.h). Expectations come from the
// projection and aberration formulas: at beta = 0 a 90-degree view is one face at its own
// pixel density; at speed every output pixel's rest-frame direction must land in a planned
// tile whose texels are no coarser than the rule asks, for uniform and adaptive splits alike;
// tiles never overlap, nor do their probe cells; the adaptive split costs no more than the
// uniform one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <ostream>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/physics/direction_cap.h"
#include "renderer/physics/face_atlas.h"
#include "renderer/physics/relativity.h"
#include "renderer/physics/sky_tiles.h"
#include "renderer/physics/sphere_mesh.h"

namespace terrell::physics {
namespace {

PerspectiveView view_of(int w, int h, double yaw_deg = 0.0) {
  PerspectiveView v;
  v.width = w;
  v.height = h;
  v.orientation = glm::angleAxis(glm::radians(yaw_deg), glm::dvec3(0, 1, 0));
  return v;
}

// The tile holding face point (s, t), found as the per-pixel lookup finds it: by probe cell
// (cells = atlas_cell_tiles(a)).
const AtlasTile* find_tile(const FaceAtlas& a, const std::vector<int>& cells, int face, double s,
                           double t) {
  const int c = atlas_tile_index(s, kAtlasProbeCells), r = atlas_tile_index(t, kAtlasProbeCells);
  const int k =
      cells[static_cast<std::size_t>((face * kAtlasProbeCells + r) * kAtlasProbeCells + c)];
  return k < 0 ? nullptr : &a.tiles[static_cast<std::size_t>(k)];
}

// What the planner minimises: texels (gutters included) + tiles x the tile cost.
double plan_cost(const FaceAtlas& a, const FaceAtlasOptions& o) {
  return static_cast<double>(a.texels()) + o.tile_cost_texels * static_cast<double>(a.tiles.size());
}

FaceAtlasOptions adaptive_options() {
  FaceAtlasOptions o;
  o.adaptive = true;
  return o;
}

TEST(FaceAtlas, RestFrameForwardViewIsOneFaceAtItsPixelDensity) {
  // beta = 0, 90 degrees, 512 x 512 looking along -Z: the image is face -Z exactly, 256 px per
  // unit of s and t everywhere, so one tile of 512 x 512 is cheapest. The 2-pixel margin
  // reaches a sliver of the four neighbours.
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0), view_of(512, 512));
  EXPECT_EQ(a.tiles_per_face[kNegZ], 1);
  EXPECT_EQ(a.tiles_per_face[kPosZ], 0) << "the face behind is not seen";
  const AtlasTile* t = find_tile(a, atlas_cell_tiles(a), kNegZ, 0.0, 0.0);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->width, 512);
  EXPECT_EQ(t->height, 512);
  EXPECT_DOUBLE_EQ(a.scale, 1.0);
}

TEST(FaceAtlas, UvTransformPutsTheTileEdgesOnItsTexels) {
  AtlasTile t;
  t.s0 = grid_coordinate(1, 4);
  t.s1 = grid_coordinate(2, 4);
  t.t0 = grid_coordinate(3, 4);
  t.t1 = 1.0;
  t.width = 40;
  t.height = 24;
  t.x = 100;
  t.y = 7;
  const glm::dvec4 m = atlas_uv_transform(t, 2, 1000, 500);
  auto au = [&](double s) { return (m.x * 0.5 * (s + 1.0) + m.y) * 1000.0; };
  auto av = [&](double tt) { return (m.z * 0.5 * (tt + 1.0) + m.w) * 500.0; };
  EXPECT_NEAR(au(t.s0), 102.0, 1e-9);
  EXPECT_NEAR(au(t.s1), 142.0, 1e-9);
  EXPECT_NEAR(av(t.t0), 9.0, 1e-9);
  EXPECT_NEAR(av(t.t1), 33.0, 1e-9);
}

TEST(FaceAtlas, TileIndexInvertsTheEquiAngularGrid) {
  for (int n : {1, 2, 4, 8, 16}) {
    for (int k = 0; k < n; ++k) {
      const double mid = 0.5 * (grid_coordinate(k, n) + grid_coordinate(k + 1, n));
      EXPECT_EQ(atlas_tile_index(mid, n), k) << n;
    }
    EXPECT_EQ(atlas_tile_index(-1.0, n), 0);
    EXPECT_EQ(atlas_tile_index(1.0, n), n - 1);
  }
}

struct Case {
  double beta;
  double yaw;  // 0 forward (motion along -Z), 90 sideways, 180 backward
  bool adaptive = false;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << "beta " << c.beta << " yaw " << c.yaw << (c.adaptive ? " adaptive" : " uniform");
}

FaceAtlasOptions options_of(const Case& c) {
  FaceAtlasOptions o;
  o.adaptive = c.adaptive;
  return o;
}

class AtlasAtSpeed : public ::testing::TestWithParam<Case> {};

// Checks that every `step`-th output pixel lands in a planned tile, inside its rendered part,
// and returns the most output pixels one texel step spans there. With `only`, pixels whose rest
// direction lies outside that cap are skipped (they show the background); `checked` counts
// the pixels checked; `steps` gets each checked pixel's texel step, in output pixels.
double check_pixels_in_tiles(const FaceAtlas& a, const PerspectiveView& view,
                             const glm::dvec3& beta, int step,
                             const std::optional<DirectionCap>& only = std::nullopt,
                             int* checked = nullptr, std::vector<double>* steps = nullptr) {
  const std::vector<int> cells = atlas_cell_tiles(a);
  double worst = 0.0;
  for (int y = 0; y < view.height; y += step) {
    for (int x = 0; x < view.width; x += step) {
      const glm::dvec2 px(x + 0.5, y + 0.5);
      const glm::dvec3 rest = aberrate_to_rest(pixel_to_direction(view, px), beta);
      if (only && !cap_contains(*only, rest)) continue;
      if (checked != nullptr) ++*checked;
      const FaceCoord fc = direction_to_face(rest);
      const double s = 2.0 * fc.u - 1.0, t = 2.0 * fc.v - 1.0;
      const AtlasTile* tile = find_tile(a, cells, fc.face, s, t);
      if (tile == nullptr) {
        ADD_FAILURE() << "pixel " << x << "," << y << " on face " << face_name(fc.face)
                      << " has no tile";
        return worst;
      }
      EXPECT_TRUE(s >= tile->s0 - 1e-9 && s <= tile->s1 + 1e-9 && t >= tile->t0 - 1e-9 &&
                  t <= tile->t1 + 1e-9)
          << "pixel " << x << "," << y << " falls outside its tile's rendered part";
      // One texel step along s and t at this point, in output pixels.
      const double hs = (tile->s1 - tile->s0) / tile->width;
      const double ht = (tile->t1 - tile->t0) / tile->height;
      const auto p0 =
          project_to_pixel(view, aberrate_to_observer(face_direction_st(fc.face, s, t), beta));
      const auto ps = project_to_pixel(
          view, aberrate_to_observer(face_direction_st(fc.face, s + 1e-4, t), beta));
      const auto pt = project_to_pixel(
          view, aberrate_to_observer(face_direction_st(fc.face, s, t + 1e-4), beta));
      if (!(p0 && ps && pt)) {
        ADD_FAILURE() << "pixel " << x << "," << y << ": a neighbour falls behind the camera";
        return worst;
      }
      const double here =
          std::max(glm::length(*ps - *p0) / 1e-4 * hs, glm::length(*pt - *p0) / 1e-4 * ht);
      worst = std::max(worst, here);
      if (steps != nullptr) steps->push_back(here);
    }
  }
  return worst;
}

TEST_P(AtlasAtSpeed, EveryPixelLandsInATileFineEnoughForIt) {
  const Case c = GetParam();
  const glm::dvec3 beta(0.0, 0.0, -c.beta);
  const PerspectiveView view = view_of(256, 192, c.yaw);
  const FaceAtlas a = plan_face_atlas(beta, view, options_of(c));
  ASSERT_FALSE(a.tiles.empty());
  EXPECT_EQ(a.adaptive, c.adaptive);
  EXPECT_LE(a.width, 4096);
  EXPECT_LE(a.height, 4096);
  const double worst = check_pixels_in_tiles(a, view, beta, 3);
  // The rule is applied at the probe cells' corners (64 per face edge); between them the
  // magnification may rise a little.
  EXPECT_LE(worst, 1.1) << "a texel covers " << worst << " output pixels";
  EXPECT_GT(worst, 0.5) << "tiles are finer than the rule asks";
}

TEST_P(AtlasAtSpeed, TilesDoNotOverlapAndFitTheAtlas) {
  const Case c = GetParam();
  const FaceAtlas a =
      plan_face_atlas(glm::dvec3(0.0, 0.0, -c.beta), view_of(256, 192, c.yaw), options_of(c));
  const int g = a.gutter;
  for (std::size_t p = 0; p < a.tiles.size(); ++p) {
    const AtlasTile& t = a.tiles[p];
    EXPECT_GE(t.x, 0);
    EXPECT_GE(t.y, 0);
    EXPECT_LE(t.x + t.width + 2 * g, a.width);
    EXPECT_LE(t.y + t.height + 2 * g, a.height);
    for (std::size_t q = p + 1; q < a.tiles.size(); ++q) {
      const AtlasTile& u = a.tiles[q];
      const bool apart = t.x + t.width + 2 * g <= u.x || u.x + u.width + 2 * g <= t.x ||
                         t.y + t.height + 2 * g <= u.y || u.y + u.height + 2 * g <= t.y;
      EXPECT_TRUE(apart) << "tiles " << p << " and " << q << " overlap";
    }
  }
}

TEST_P(AtlasAtSpeed, EveryProbeCellBelongsToOneTileAtMost) {
  const Case c = GetParam();
  const FaceAtlas a =
      plan_face_atlas(glm::dvec3(0.0, 0.0, -c.beta), view_of(256, 192, c.yaw), options_of(c));
  std::vector<int> claims(
      static_cast<std::size_t>(kFaceCount * kAtlasProbeCells * kAtlasProbeCells));
  for (const AtlasTile& t : a.tiles) {
    ASSERT_TRUE(t.c0 >= 0 && t.c0 < t.c1 && t.c1 <= kAtlasProbeCells && t.r0 >= 0 && t.r0 < t.r1 &&
                t.r1 <= kAtlasProbeCells);
    // The rendered part lies inside the tile's cells.
    EXPECT_GE(t.s0, grid_coordinate(t.c0, kAtlasProbeCells) - 1e-12);
    EXPECT_LE(t.s1, grid_coordinate(t.c1, kAtlasProbeCells) + 1e-12);
    EXPECT_GE(t.t0, grid_coordinate(t.r0, kAtlasProbeCells) - 1e-12);
    EXPECT_LE(t.t1, grid_coordinate(t.r1, kAtlasProbeCells) + 1e-12);
    for (int r = t.r0; r < t.r1; ++r)
      for (int q = t.c0; q < t.c1; ++q)
        ++claims[static_cast<std::size_t>((t.face * kAtlasProbeCells + r) * kAtlasProbeCells + q)];
  }
  EXPECT_LE(*std::max_element(claims.begin(), claims.end()), 1) << "two tiles claim one cell";
}

TEST_P(AtlasAtSpeed, CellTableNamesTheTileOfEveryClaimedCell) {
  // atlas_cell_tiles: each probe cell's entry is the tile whose cell rectangle holds it, -1
  // where no tile does.
  const Case c = GetParam();
  const FaceAtlas a =
      plan_face_atlas(glm::dvec3(0.0, 0.0, -c.beta), view_of(256, 192, c.yaw), options_of(c));
  const std::vector<int> cells = atlas_cell_tiles(a);
  ASSERT_EQ(cells.size(),
            static_cast<std::size_t>(kFaceCount * kAtlasProbeCells * kAtlasProbeCells));
  std::size_t claimed = 0;
  for (int f = 0; f < kFaceCount; ++f) {
    for (int r = 0; r < kAtlasProbeCells; ++r) {
      for (int q = 0; q < kAtlasProbeCells; ++q) {
        const int k =
            cells[static_cast<std::size_t>((f * kAtlasProbeCells + r) * kAtlasProbeCells + q)];
        if (k < 0) {
          EXPECT_EQ(k, -1);
          continue;
        }
        ++claimed;
        ASSERT_LT(static_cast<std::size_t>(k), a.tiles.size());
        const AtlasTile& t = a.tiles[static_cast<std::size_t>(k)];
        EXPECT_TRUE(t.face == f && q >= t.c0 && q < t.c1 && r >= t.r0 && r < t.r1)
            << "cell " << q << "," << r << " of face " << face_name(f) << " names tile " << k;
      }
    }
  }
  std::size_t area = 0;
  for (const AtlasTile& t : a.tiles)
    area += static_cast<std::size_t>((t.c1 - t.c0) * (t.r1 - t.r0));
  EXPECT_EQ(claimed, area) << "every cell of every tile is in the table";
}

INSTANTIATE_TEST_SUITE_P(Views, AtlasAtSpeed,
                         ::testing::Values(Case{0.5, 0.0}, Case{0.9, 0.0}, Case{0.99, 0.0},
                                           Case{0.9, 90.0}, Case{0.9, 180.0}, Case{0.99, 90.0},
                                           Case{0.99, 180.0}, Case{0.0, 0.0}, Case{0.0, 45.0},
                                           Case{0.5, 0.0, true}, Case{0.9, 0.0, true},
                                           Case{0.99, 0.0, true}, Case{0.9, 90.0, true},
                                           Case{0.99, 180.0, true}, Case{0.0, 45.0, true}));

TEST(FaceAtlas, UniformTilesCoverTheirTByTCells) {
  // A uniform plan's tile (i, j) of T covers probe cells [i N/T, (i + 1) N/T) and so on.
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.9), view_of(512, 512));
  ASSERT_FALSE(a.adaptive);
  for (const AtlasTile& t : a.tiles) {
    const int per = kAtlasProbeCells / t.tiles;
    EXPECT_EQ(t.c0, t.i * per);
    EXPECT_EQ(t.c1, (t.i + 1) * per);
    EXPECT_EQ(t.r0, t.j * per);
    EXPECT_EQ(t.r1, (t.j + 1) * per);
  }
}

TEST(FaceAtlas, AdaptiveSplitCostsNoMoreThanTheBestUniformOne) {
  // The k-d tree's choices include every uniform T x T split (T <= 64 >= max_tiles), so what it
  // minimises can only fall; at speed it falls a lot: tiles follow the magnification.
  const FaceAtlasOptions uniform;
  const FaceAtlasOptions adaptive = adaptive_options();
  for (const double beta : {0.5, 0.9, 0.99}) {
    for (const double yaw : {0.0, 90.0}) {
      const PerspectiveView view = view_of(512, 512, yaw);
      const FaceAtlas u = plan_face_atlas(glm::dvec3(0.0, 0.0, -beta), view, uniform);
      const FaceAtlas k = plan_face_atlas(glm::dvec3(0.0, 0.0, -beta), view, adaptive);
      EXPECT_LE(plan_cost(k, adaptive), plan_cost(u, uniform) * (1.0 + 1e-9))
          << "beta " << beta << " yaw " << yaw;
      EXPECT_TRUE(std::all_of(k.tiles.begin(), k.tiles.end(),
                              [](const AtlasTile& t) { return t.tiles == 0; }));
    }
  }
  const FaceAtlas u = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.99), view_of(512, 512));
  const FaceAtlas k = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.99), view_of(512, 512), adaptive);
  // 729,287 vs 852,141 texels (default tile cost): the magnified rear of the sky at the image's
  // corners gets small tiles, the rest large ones.
  EXPECT_LT(static_cast<double>(k.texels()), 0.9 * static_cast<double>(u.texels()))
      << "adaptive " << k.texels() << " vs uniform " << u.texels() << " texels at beta 0.99";
}

// A scene seen from outside its box (FaceAtlasOptions::scene_cap): the plan drops the tiles
// through which no pixel can see it, yet every pixel whose rest direction is within the
// lookup's cap still lands in a tile as fine as without the cap; flying at the scene, that is
// a small part of the texels.
struct SceneCase {
  glm::dvec3 eye;
  double half;       // the box [-half, half]^3
  double beta;       // along the direction to the box
  double look_turn;  // radians about +Y from the direction to the box
  int max_size = 4096;
  bool adaptive = false;
};

void PrintTo(const SceneCase& c, std::ostream* os) {
  *os << "beta " << c.beta << " turn " << c.look_turn << " max_size " << c.max_size
      << (c.adaptive ? " adaptive" : " uniform");
}

class AtlasSceneCap : public ::testing::TestWithParam<SceneCase> {};

TEST_P(AtlasSceneCap, DropsOnlyTilesNoPixelSeesTheSceneThrough) {
  const SceneCase c = GetParam();
  const glm::dvec3 toward = glm::normalize(-c.eye);
  const glm::dvec3 beta = c.beta * toward;
  PerspectiveView view = view_of(192, 192);
  const auto q = look_at_orientation(
      c.eye, c.eye + glm::angleAxis(c.look_turn, glm::dvec3(0, 1, 0)) * toward, {0, 1, 0});
  ASSERT_TRUE(q);
  view.orientation = *q;
  const auto cap = box_direction_cap(c.eye, glm::dvec3(-c.half), glm::dvec3(c.half));
  ASSERT_TRUE(cap);
  FaceAtlasOptions o;
  o.max_size = c.max_size;
  o.adaptive = c.adaptive;
  const FaceAtlas whole = plan_face_atlas(beta, view, o);
  o.scene_cap = cap;
  const FaceAtlas culled = plan_face_atlas(beta, view, o);
  EXPECT_FALSE(whole.scene_cap);
  ASSERT_TRUE(culled.scene_cap);
  EXPECT_EQ(culled.scene_cap->axis, cap->axis);
  EXPECT_NEAR(culled.scene_cap->radius, cap->radius + 4.0 * culled.max_texel_angle(), 1e-12);
  EXPECT_LE(culled.texels(), whole.texels());
  EXPECT_EQ(culled.adaptive, c.adaptive);
  EXPECT_EQ(culled.tiles.size() + static_cast<std::size_t>(culled.tiles_dropped),
            whole.tiles.size());
  // The tiles kept are the whole plan's: the same cells and extent, and (at the same scale)
  // the same size.
  for (const AtlasTile& t : culled.tiles) {
    const bool found = std::any_of(whole.tiles.begin(), whole.tiles.end(), [&](const AtlasTile& w) {
      return w.face == t.face && w.c0 == t.c0 && w.c1 == t.c1 && w.r0 == t.r0 && w.r1 == t.r1 &&
             w.s0 == t.s0 && w.s1 == t.s1 && w.t0 == t.t0 && w.t1 == t.t1 &&
             (culled.scale != whole.scale || (w.width == t.width && w.height == t.height));
    });
    EXPECT_TRUE(found) << "a kept tile of face " << face_name(t.face) << " at cells " << t.c0
                       << ".." << t.c1 << " x " << t.r0 << ".." << t.r1
                       << " is not the whole plan's";
  }
  int checked = 0;
  const double worst = check_pixels_in_tiles(culled, view, beta, 2, culled.scene_cap, &checked);
  // (An atlas shrunk to fit max_size is coarser by its scale, with the cap or without.)
  EXPECT_LE(worst, 1.1 / culled.scale) << "a texel covers " << worst << " output pixels";
  std::printf("[ atlas cap ] beta %.2f turn %.2f: %d tiles dropped, %lld -> %lld texels, %d px\n",
              c.beta, c.look_turn, culled.tiles_dropped, whole.texels(), culled.texels(), checked);
  if (c.beta >= 0.9 && c.look_turn == 0.0 && c.max_size == 4096) {
    EXPECT_GT(checked, 0);
    EXPECT_GT(culled.tiles_dropped, 0);
    EXPECT_LT(culled.texels() * 4, whole.texels()) << "flying at the box: a small part";
  }
}

INSTANTIATE_TEST_SUITE_P(Views, AtlasSceneCap,
                         ::testing::Values(SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.0},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.99, 0.0},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.5, 0.0},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.0, 0.0},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.5},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 3.14159},
                                           SceneCase{{3.0, -1.0, 8.0}, 0.3, 0.9, 0.0},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.0, 200},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.0, 4096, true},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.99, 0.0, 4096, true},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.0, 0.0, 4096, true},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.5, 4096, true},
                                           SceneCase{{3.0, -1.0, 8.0}, 0.3, 0.9, 0.0, 4096, true},
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.0, 200, true}));

TEST(FaceAtlas, AdaptiveTilesAreNoCoarserThanUniformOnesWherePixelsNeedThem) {
  // Both splits size a tile for the most magnified probe of its cells. The uniform split's
  // larger tiles overshoot the 1/D rule where the magnification falls across them, and the
  // adaptive split takes back that overshoot, but no more: at every pixel its texel step is no
  // coarser than the uniform one's or than a pixel, whichever is larger.
  for (const double beta : {0.5, 0.9, 0.99}) {
    for (const double yaw : {0.0, 90.0, 180.0}) {
      const glm::dvec3 b(0.0, 0.0, -beta);
      const PerspectiveView view = view_of(256, 192, yaw);
      std::vector<double> uniform, adaptive;
      check_pixels_in_tiles(plan_face_atlas(b, view), view, b, 2, std::nullopt, nullptr, &uniform);
      check_pixels_in_tiles(plan_face_atlas(b, view, adaptive_options()), view, b, 2, std::nullopt,
                            nullptr, &adaptive);
      ASSERT_EQ(uniform.size(), adaptive.size());
      int coarser = 0;  // pixels where the adaptive texel is coarser than both
      for (std::size_t k = 0; k < uniform.size(); ++k)
        coarser += adaptive[k] > std::max(uniform[k], 1.0) ? 1 : 0;
      EXPECT_EQ(coarser, 0) << "beta " << beta << " yaw " << yaw << ": of " << uniform.size();
    }
  }
}

TEST(FaceAtlas, RendersFarFewerTexelsThanWholeFacesAtSpeed) {
  // beta = 0.9 forward, 512^2: the per-face rule sizes each face for its most magnified spot;
  // tiles follow the magnification across the face.
  const glm::dvec3 beta(0.0, 0.0, -0.9);
  const PerspectiveView view = view_of(512, 512);
  const FaceAtlas a = plan_face_atlas(beta, view);
  const auto sizes = plan_face_sizes(beta, view);
  long long faces = 0;
  for (int s : sizes) faces += static_cast<long long>(s) * s;
  EXPECT_LT(a.texels() * 4, faces) << "atlas " << a.texels() << " texels vs faces " << faces;
  // Never fewer texels than output pixels need where the rest frame is magnified most: at
  // least a fraction of the output's own pixel count.
  EXPECT_GT(a.texels(), 512LL * 512 / 8);
}

TEST(FaceAtlas, ShrinksEveryTileAlikeToFitASmallLimit) {
  FaceAtlasOptions o;
  o.max_size = 256;
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.9), view_of(512, 512), o);
  EXPECT_LT(a.scale, 1.0);
  EXPECT_LE(a.width, 256);
  EXPECT_LE(a.height, 256);
}

// A tile wanting far more than the limit is capped and shrinks only once its scaled want falls
// below the cap; an atlas just over the limit then needs many small shrinking steps.
TEST(FaceAtlas, FitsTheLimitWhenATileWantsFarMore) {
  for (const bool adaptive : {false, true}) {
    FaceAtlasOptions o;
    o.max_size = 1024;
    o.tile_cost_texels = 1024.0;  // the renderer's cost for an empty scene
    o.adaptive = adaptive;
    const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.99), view_of(1024, 1024), o);
    EXPECT_LT(a.scale, 1.0) << "adaptive " << adaptive;
    EXPECT_LE(a.width, 1024) << "adaptive " << adaptive;
    EXPECT_LE(a.height, 1024) << "adaptive " << adaptive;
    for (const AtlasTile& t : a.tiles) {
      EXPECT_LE(t.x + t.width + 2 * a.gutter, a.width);
      EXPECT_LE(t.y + t.height + 2 * a.gutter, a.height);
    }
  }
}

TEST(FaceAtlas, GroupByTilesKeepsEveryTriangleInItsTile) {
  SphereMesh mesh = build_sphere_mesh(glm::dvec3(0.0, 0.0, -0.9), {16, 32, 16, 16, 64, 32});
  std::multiset<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> before, after;
  auto collect = [&](std::multiset<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>>& set) {
    for (std::size_t k = 0; k + 2 < mesh.indices.size(); k += 3)
      set.emplace(mesh.indices[k], mesh.indices[k + 1], mesh.indices[k + 2]);
  };
  collect(before);
  const std::array<int, kFaceCount> tiles = {1, 2, 4, 8, 16, 4};
  const auto ranges = group_by_tiles(mesh, tiles);
  collect(after);
  EXPECT_EQ(before, after) << "regrouping lost or changed triangles";
  for (int f = 0; f < kFaceCount; ++f) {
    const int n = tiles[static_cast<std::size_t>(f)];
    const auto& r = ranges[static_cast<std::size_t>(f)];
    ASSERT_EQ(r.size(), static_cast<std::size_t>(n * n));
    std::uint32_t total = 0;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const IndexRange& range = r[static_cast<std::size_t>(j * n + i)];
        total += range.count;
        EXPECT_GT(range.count, 0u);
        for (std::uint32_t k = range.first; k < range.first + range.count; ++k) {
          const glm::dvec2 uv(mesh.texcoords[mesh.indices[k]]);
          // Every vertex of the tile's triangles lies in the tile (edges included).
          const double s = 2.0 * uv.x - 1.0, t = 2.0 * uv.y - 1.0;
          EXPECT_GE(s, grid_coordinate(i, n) - 1e-6);
          EXPECT_LE(s, grid_coordinate(i + 1, n) + 1e-6);
          EXPECT_GE(t, grid_coordinate(j, n) - 1e-6);
          EXPECT_LE(t, grid_coordinate(j + 1, n) + 1e-6);
        }
      }
    }
    EXPECT_EQ(total, mesh.faces[static_cast<std::size_t>(f)].count);
  }
}

// The sky grid (physics/sky_tiles.h): tiles hold what the rule asks for, in slots of powers of
// two.
TEST(SkyTiles, TexelsRoundTheWantUpAndSlotsArePowersOfTwo) {
  for (double want : {0.5, 5.0, 6.0, 6.5, 30.0, 62.0, 62.5, 100.0, 1000.0}) {
    const int texels = sky_tile_texels(want, 1, 4096);
    EXPECT_EQ(texels, std::max(kSkyMinTexels, static_cast<int>(std::ceil(want)))) << want;
    const int slot = sky_slot_edge(texels, 1);
    EXPECT_EQ(slot & (slot - 1), 0) << want;
    EXPECT_GE(slot, kSkyMinSlot);
    EXPECT_GE(slot, texels + 2) << want;
    if (slot > kSkyMinSlot) {
      EXPECT_LT(slot / 2, texels + 2) << want;
    }
  }
  EXPECT_EQ(sky_tile_texels(62.0 + 1e-12, 1, 4096), 62) << "rounding noise is not a texel";
  EXPECT_EQ(sky_tile_texels(0.3, 1, 4096), kSkyMinTexels);
  EXPECT_EQ(sky_tile_texels(5000.0, 1, 3000), 2046) << "what the largest slot holds";
}

TEST(SkyTiles, GridTileIsTheWholeTileOnTheEquiAngularGrid) {
  const AtlasTile t = sky_tile(kPosY, 3, 11, 62, 128, 256);
  EXPECT_EQ(t.tiles, kSkyTilesPerEdge);
  EXPECT_EQ(t.c0, 3 * kSkyCellsPerTile);
  EXPECT_EQ(t.c1, 4 * kSkyCellsPerTile);
  EXPECT_EQ(t.r0, 11 * kSkyCellsPerTile);
  EXPECT_EQ(t.r1, 12 * kSkyCellsPerTile);
  EXPECT_DOUBLE_EQ(t.s0, grid_coordinate(t.c0, kAtlasProbeCells));
  EXPECT_DOUBLE_EQ(t.s1, grid_coordinate(t.c1, kAtlasProbeCells));
  EXPECT_DOUBLE_EQ(t.t0, grid_coordinate(t.r0, kAtlasProbeCells));
  EXPECT_DOUBLE_EQ(t.t1, grid_coordinate(t.r1, kAtlasProbeCells));
  EXPECT_EQ(t.width, 62);
  EXPECT_EQ(sky_slot_of(t, 1), 64);
}

class SkyAtSpeed : public ::testing::TestWithParam<Case> {};

// Every pixel lands in a tile at least as fine as the rule asks, and no more than twice as fine
// as the power-of-two rounding allows (between probe corners the magnification may rise a little).
TEST_P(SkyAtSpeed, EveryPixelLandsInAGridTileAtLeastAsFineAsTheRuleAsks) {
  const Case c = GetParam();
  const glm::dvec3 beta(0.0, 0.0, -c.beta);
  const PerspectiveView view = view_of(256, 192, c.yaw);
  const FaceAtlas a = plan_sky_atlas(probe_face_atlas(beta, view, 2.0, 2), FaceAtlasOptions{});
  ASSERT_FALSE(a.tiles.empty());
  std::vector<double> steps;
  const double worst = check_pixels_in_tiles(a, view, beta, 3, std::nullopt, nullptr, &steps);
  EXPECT_LE(worst, 1.1) << "a texel covers " << worst << " output pixels";
  EXPECT_GT(worst, 0.5) << "tiles are finer than the rule asks";
  for (const AtlasTile& t : a.tiles) {
    EXPECT_EQ(t, sky_tile(t.face, t.i, t.j, t.width)) << "not the grid's own tile";
  }
}

// What makes reuse pay: one step of a 48-frame sweep (by rapidity) changes most tiles' texel
// counts by less than the cache's slack (pipeline/sky_cache.h: 1.25), so they serve again.
TEST(SkyTiles, OneStepOfASweepKeepsMostTilesWithinAQuarterOfTheirTexels) {
  const double eta = std::atanh(0.9), step = std::atanh(0.99) / 47.0;
  const FaceAtlas a =
      plan_sky_atlas(probe_face_atlas({0, 0, -std::tanh(eta)}, view_of(256, 256)), {});
  const FaceAtlas b =
      plan_sky_atlas(probe_face_atlas({0, 0, -std::tanh(eta + step)}, view_of(256, 256)), {});
  int within = 0;
  for (const AtlasTile& t : b.tiles) {
    for (const AtlasTile& u : a.tiles) {
      if (u.face == t.face && u.i == t.i && u.j == t.j && u.width >= t.width &&
          u.width <= 1.25 * t.width) {
        ++within;
      }
    }
  }
  EXPECT_GT(within, static_cast<int>(b.tiles.size()) / 2) << within << " of " << b.tiles.size();
}

INSTANTIATE_TEST_SUITE_P(Speeds, SkyAtSpeed,
                         ::testing::Values(Case{0.0, 0.0}, Case{0.5, 0.0}, Case{0.9, 0.0},
                                           Case{0.99, 0.0}, Case{0.9, 90.0}, Case{0.9, 180.0}));

// With the scene's cap, the tiles dropped lie beyond the lookup's cap, and every pixel inside
// it still finds a tile as fine as it needs.
TEST(SkyTiles, SceneCapDropsOnlyTilesBeyondTheLookupsCap) {
  const glm::dvec3 eye(0.0, 0.0, 5.0), toward(0.0, 0.0, -1.0), beta = 0.5 * toward;
  const auto cap = box_direction_cap(eye, glm::dvec3(-1.0), glm::dvec3(1.0));
  ASSERT_TRUE(cap);
  FaceAtlasOptions o;
  o.scene_cap = cap;
  const PerspectiveView view = view_of(192, 192, 10.0);
  const FaceAtlasProbes probes = probe_face_atlas(beta, view);
  const FaceAtlas whole = plan_sky_atlas(probes, {});
  const FaceAtlas culled = plan_sky_atlas(probes, o);
  ASSERT_TRUE(culled.scene_cap);
  EXPECT_GT(culled.tiles_dropped, 0);
  EXPECT_EQ(culled.tiles.size() + static_cast<std::size_t>(culled.tiles_dropped),
            whole.tiles.size());
  EXPECT_NEAR(culled.scene_cap->radius, cap->radius + 4.0 * whole.max_texel_angle(), 1e-12);
  for (const AtlasTile& t : whole.tiles) {
    const bool kept = std::any_of(culled.tiles.begin(), culled.tiles.end(),
                                  [&](const AtlasTile& k) { return k == t; });
    if (kept) continue;
    EXPECT_GT(angle_to_face_rect(cap->axis, t.face, t.s0, t.s1, t.t0, t.t1),
              culled.scene_cap->radius + kSceneCapSlack);
  }
  int checked = 0;
  EXPECT_LE(check_pixels_in_tiles(culled, view, beta, 1, culled.scene_cap, &checked), 1.1);
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace terrell::physics
