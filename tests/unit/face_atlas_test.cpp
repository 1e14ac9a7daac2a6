// Terrell physics tests: the face atlas (physics/face_atlas.h). Expectations come from the
// projection and aberration formulas: at beta = 0 a 90-degree view is one face at its own
// pixel density; at speed every output pixel's rest-frame direction must land in a planned
// tile whose texels are no coarser than the rule asks; tiles never overlap.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <ostream>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "renderer/physics/direction_cap.h"
#include "renderer/physics/face_atlas.h"
#include "renderer/physics/relativity.h"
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

const AtlasTile* find_tile(const FaceAtlas& a, int face, double s, double t) {
  const int n = a.tiles_per_face[static_cast<std::size_t>(face)];
  if (n == 0) return nullptr;
  const int i = atlas_tile_index(s, n), j = atlas_tile_index(t, n);
  for (const AtlasTile& tile : a.tiles) {
    if (tile.face == face && tile.i == i && tile.j == j) return &tile;
  }
  return nullptr;
}

TEST(FaceAtlas, RestFrameForwardViewIsOneFaceAtItsPixelDensity) {
  // beta = 0, 90 degrees, 512 x 512 looking along -Z: the image is face -Z exactly, 256 px per
  // unit of s and t everywhere, so one tile of 512 x 512 is cheapest. The 2-pixel margin
  // reaches a sliver of the four neighbours.
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0), view_of(512, 512));
  EXPECT_EQ(a.tiles_per_face[kNegZ], 1);
  EXPECT_EQ(a.tiles_per_face[kPosZ], 0) << "the face behind is not seen";
  const AtlasTile* t = find_tile(a, kNegZ, 0.0, 0.0);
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
};

class AtlasAtSpeed : public ::testing::TestWithParam<Case> {};

// Checks that every `step`-th output pixel lands in a planned tile, inside its rendered part,
// and returns the most output pixels one texel step spans there. With `only`, pixels whose rest
// direction lies outside that cap are skipped (they show the background); `checked` counts
// the pixels checked.
double check_pixels_in_tiles(const FaceAtlas& a, const PerspectiveView& view,
                             const glm::dvec3& beta, int step,
                             const std::optional<DirectionCap>& only = std::nullopt,
                             int* checked = nullptr) {
  double worst = 0.0;
  for (int y = 0; y < view.height; y += step) {
    for (int x = 0; x < view.width; x += step) {
      const glm::dvec2 px(x + 0.5, y + 0.5);
      const glm::dvec3 rest = aberrate_to_rest(pixel_to_direction(view, px), beta);
      if (only && !cap_contains(*only, rest)) continue;
      if (checked != nullptr) ++*checked;
      const FaceCoord fc = direction_to_face(rest);
      const double s = 2.0 * fc.u - 1.0, t = 2.0 * fc.v - 1.0;
      const AtlasTile* tile = find_tile(a, fc.face, s, t);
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
      worst = std::max(worst, glm::length(*ps - *p0) / 1e-4 * hs);
      worst = std::max(worst, glm::length(*pt - *p0) / 1e-4 * ht);
    }
  }
  return worst;
}

TEST_P(AtlasAtSpeed, EveryPixelLandsInATileFineEnoughForIt) {
  const Case c = GetParam();
  const glm::dvec3 beta(0.0, 0.0, -c.beta);
  const PerspectiveView view = view_of(256, 192, c.yaw);
  const FaceAtlas a = plan_face_atlas(beta, view);
  ASSERT_FALSE(a.tiles.empty());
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
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0, 0.0, -c.beta), view_of(256, 192, c.yaw));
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

INSTANTIATE_TEST_SUITE_P(Views, AtlasAtSpeed,
                         ::testing::Values(Case{0.5, 0.0}, Case{0.9, 0.0}, Case{0.99, 0.0},
                                           Case{0.9, 90.0}, Case{0.9, 180.0}, Case{0.99, 90.0},
                                           Case{0.99, 180.0}, Case{0.0, 0.0}, Case{0.0, 45.0}));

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
};

void PrintTo(const SceneCase& c, std::ostream* os) {
  *os << "beta " << c.beta << " turn " << c.look_turn << " max_size " << c.max_size;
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
  const FaceAtlas whole = plan_face_atlas(beta, view, o);
  o.scene_cap = cap;
  const FaceAtlas culled = plan_face_atlas(beta, view, o);
  EXPECT_FALSE(whole.scene_cap);
  ASSERT_TRUE(culled.scene_cap);
  EXPECT_EQ(culled.scene_cap->axis, cap->axis);
  EXPECT_NEAR(culled.scene_cap->radius, cap->radius + 4.0 * culled.max_texel_angle(), 1e-12);
  EXPECT_LE(culled.texels(), whole.texels());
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
                                           SceneCase{{0.0, 0.45, 1.27}, 0.5, 0.9, 0.0, 200}));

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
  FaceAtlasOptions o;
  o.max_size = 1024;
  o.tile_cost_texels = 1024.0;  // the renderer's cost for an empty scene
  const FaceAtlas a = plan_face_atlas(glm::dvec3(0.0, 0.0, -0.99), view_of(1024, 1024), o);
  EXPECT_LT(a.scale, 1.0);
  EXPECT_LE(a.width, 1024);
  EXPECT_LE(a.height, 1024);
  for (const AtlasTile& t : a.tiles) {
    EXPECT_LE(t.x + t.width + 2 * a.gutter, a.width);
    EXPECT_LE(t.y + t.height + 2 * a.gutter, a.height);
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

}  // namespace
}  // namespace terrell::physics
