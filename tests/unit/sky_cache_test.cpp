// Terrell pipeline tests: the sky cache's bookkeeping (pipeline/sky_cache.h), GL-free. Plans
// come from the physics (physics::plan_sky_atlas for real views); what is checked is what the
// GL side relies on: a tile is reused only for its own key and at its level or one finer, held
// tiles keep their place from frame to frame (or move by a listed copy), no two tiles of a frame
// overlap or leave the texture, a failed frame leaves nothing half made, and the same sequence
// of frames gives the same placements.
#include <algorithm>
#include <map>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/physics/face_atlas.h"
#include "renderer/physics/sky_tiles.h"
#include "renderer/pipeline/sky_cache.h"

namespace terrell::pipeline {
namespace {

using physics::AtlasTile;
using physics::FaceAtlas;

FaceAtlas plan_at(double beta, double yaw_deg = 0.0, int size = 256, double texels_per_pixel = 1) {
  physics::PerspectiveView v;
  v.width = v.height = size;
  v.orientation = glm::angleAxis(glm::radians(yaw_deg), glm::dvec3(0, 1, 0));
  physics::FaceAtlasOptions o;
  o.texels_per_pixel = texels_per_pixel;
  return physics::plan_sky_atlas(physics::probe_face_atlas({0.0, 0.0, -beta}, v), o);
}

int slot(const AtlasTile& t) { return physics::sky_slot_of(t, 1); }

// No two of the frame's tiles overlap, every one lies in the texture, and each is held with the
// texels its plan asks for or up to kSkyReuseSlack times more.
void expect_placed(const SkyFrameTiles& f, const FaceAtlas& plan, const SkyLayout& layout) {
  ASSERT_EQ(f.atlas.tiles.size(), plan.tiles.size());
  for (std::size_t a = 0; a < f.atlas.tiles.size(); ++a) {
    const AtlasTile& t = f.atlas.tiles[a];
    const int need = plan.tiles[a].width, held = slot(t);
    EXPECT_TRUE(t.width >= need && t.width <= need * kSkyReuseSlack)
        << "held with " << t.width << " texels, needs " << need;
    EXPECT_GE(t.x, 0);
    EXPECT_GE(t.y, 0);
    EXPECT_LE(t.x + held, layout.width());
    EXPECT_LE(t.y + held, layout.height());
    for (std::size_t b = a + 1; b < f.atlas.tiles.size(); ++b) {
      const AtlasTile& u = f.atlas.tiles[b];
      const bool apart =
          t.x + held <= u.x || u.x + slot(u) <= t.x || t.y + held <= u.y || u.y + slot(u) <= t.y;
      ASSERT_TRUE(apart) << "tiles " << a << " and " << b << " overlap";
    }
  }
}

const SkyKey kKey{1, glm::dvec3(0.0), glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), 1};

TEST(SkyLayout, FitsTheBudgetWithTheLargestRoot) {
  const SkyLayout big = sky_layout(std::size_t{128} << 20, 12, 4096);
  EXPECT_EQ(big.root, kSkyRootEdge);
  EXPECT_EQ(big.cols * big.rows, 2) << "two 2048^2 roots of 48 MiB fit in 128 MiB";
  EXPECT_LE(big.texels() * 12, (std::int64_t{128} << 20));
  const SkyLayout small = sky_layout(std::size_t{1} << 20, 12, 4096);
  EXPECT_EQ(small.root, 256);
  EXPECT_EQ(small.cols * small.rows, 1);
  EXPECT_EQ(sky_layout(1000, 12, 4096).root, 0) << "not even a 64^2 root";
  EXPECT_EQ(sky_layout(std::size_t{1} << 30, 12, 1024).root, 1024) << "the GL limit";
}

TEST(SkyCache, ASecondFrameOfTheSameViewRendersNothing) {
  SkyCache cache;
  cache.set_layout(sky_layout(std::size_t{64} << 20, 12, 4096));
  const FaceAtlas plan = plan_at(0.5);
  auto first = cache.acquire(kKey, plan);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->render.size(), plan.tiles.size());
  EXPECT_EQ(first->reused, 0);
  expect_placed(*first, plan, cache.layout());
  cache.commit();
  auto second = cache.acquire(kKey, plan);
  ASSERT_TRUE(second);
  EXPECT_TRUE(second->render.empty());
  EXPECT_EQ(second->reused, static_cast<int>(plan.tiles.size()));
  EXPECT_EQ(second->atlas.tiles, first->atlas.tiles) << "held tiles stay where they are";
}

TEST(SkyCache, AnotherKeyNeverReusesATile) {
  SkyCache cache;
  cache.set_layout(sky_layout(std::size_t{64} << 20, 12, 4096));
  const FaceAtlas plan = plan_at(0.5);
  ASSERT_TRUE(cache.acquire(kKey, plan));
  cache.commit();
  for (SkyKey other : {kKey, kKey, kKey, kKey}) {
    static int which = 0;
    switch (which++) {
      case 0: other.scene = 2; break;
      case 1: other.position.x = 1e-9; break;
      case 2: other.clear.g = 0.5f; break;
      default: other.gutter = 2; break;
    }
    auto f = cache.acquire(other, plan);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->reused, 0);
    EXPECT_EQ(f->render.size(), plan.tiles.size());
    cache.commit();
  }
}

TEST(SkyCache, AFailedFrameLeavesNothingBehind) {
  SkyCache cache;
  cache.set_layout(sky_layout(std::size_t{64} << 20, 12, 4096));
  const FaceAtlas plan = plan_at(0.5);
  ASSERT_TRUE(cache.acquire(kKey, plan));
  cache.abandon();
  EXPECT_EQ(cache.tiles_held(), 0u);
  auto again = cache.acquire(kKey, plan);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->reused, 0) << "tiles never rendered are not served";
}

// Held with 1.2 times the texels, nearly every tile serves (finer, or as many at the fewest
// texels a tile has); held with fewer, the tiles that need more are rendered again (never
// served coarser). Per tile, served exactly when the rule says.
class SkyCacheLevels : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(SkyCacheLevels, ServesAtItsLevelOrOneFinerNeverCoarser) {
  SkyCache cache;
  cache.set_layout(sky_layout(std::size_t{128} << 20, 12, 4096));
  const FaceAtlas first = plan_at(0.9, 0.0, 256, GetParam().first);
  const FaceAtlas then = plan_at(0.9, 0.0, 256, GetParam().second);
  ASSERT_TRUE(cache.acquire(kKey, first));
  cache.commit();
  std::map<std::tuple<int, int, int>, int> held;
  for (const AtlasTile& t : first.tiles) held[{t.face, t.i, t.j}] = t.width;
  const FaceAtlas& slow = then;
  auto f = cache.acquire(kKey, slow);
  ASSERT_TRUE(f);
  expect_placed(*f, slow, cache.layout());
  int reused = 0, finer = 0;
  for (std::size_t k = 0; k < slow.tiles.size(); ++k) {
    const AtlasTile& t = slow.tiles[k];
    const bool rendered = std::count(f->render.begin(), f->render.end(), k) != 0;
    const auto it = held.find({t.face, t.i, t.j});
    const bool servable =
        it != held.end() && it->second >= t.width && it->second <= t.width * kSkyReuseSlack + 1e-9;
    EXPECT_EQ(!rendered, servable) << "tile " << k;
    reused += rendered ? 0 : 1;
    finer += (!rendered && it->second > t.width) ? 1 : 0;
  }
  EXPECT_EQ(reused, f->reused);
  if (GetParam().first > GetParam().second) {
    EXPECT_GT(reused, static_cast<int>(slow.tiles.size()) * 3 / 4);
    EXPECT_GT(finer, 0) << "tiles are served finer";
  } else {
    EXPECT_LT(reused, static_cast<int>(slow.tiles.size())) << "tiles that need more are rendered";
    EXPECT_EQ(finer, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(TexelsPerPixel, SkyCacheLevels,
                         ::testing::Values(std::pair{1.2, 1.0}, std::pair{1.0, 1.2}));

// A velocity sweep and a pan through a cache a few frames big: eviction and repacking keep every
// frame's tiles apart and inside the texture; a held tile keeps its place unless the frame
// lists its move; and a second cache fed the same frames places them identically.
TEST(SkyCache, SmallBudgetEvictsAndRepacksYetEveryFrameIsPlaced) {
  std::vector<FaceAtlas> frames;
  for (int k = 0; k < 24; ++k) frames.push_back(plan_at(std::tanh(2.6 * k / 23.0), 0.0, 128));
  for (int k = 0; k < 12; ++k) frames.push_back(plan_at(0.9, 30.0 * k, 128));
  const SkyLayout layout = sky_layout(std::size_t{6} << 20, 12, 4096);  // two 512^2 roots
  SkyCache cache, twin;
  cache.set_layout(layout);
  twin.set_layout(layout);
  std::map<std::tuple<int, int, int>, std::pair<int, int>> where;  // tile -> its slot's corner
  int served = 0;
  for (const FaceAtlas& plan : frames) {
    auto f = cache.acquire(kKey, plan);
    auto g = twin.acquire(kKey, plan);
    ASSERT_EQ(f.has_value(), g.has_value());
    if (!f) continue;  // bigger than the cache: the frame renders without it
    ++served;
    EXPECT_EQ(f->atlas.tiles, g->atlas.tiles) << "the same frames, the same places";
    EXPECT_EQ(f->render, g->render);
    expect_placed(*f, plan, layout);
    std::map<std::pair<int, int>, std::pair<int, int>> moved;
    for (const SkyMove& m : f->moves) moved[{m.from_x, m.from_y}] = {m.to_x, m.to_y};
    for (std::size_t k = 0; k < plan.tiles.size(); ++k) {
      const AtlasTile& t = f->atlas.tiles[k];
      if (std::count(f->render.begin(), f->render.end(), k) != 0) continue;
      const auto before = where.find({t.face, t.i, t.j});
      ASSERT_NE(before, where.end()) << "a reused tile was never rendered";
      std::pair<int, int> now = before->second;
      if (f->repacked) {
        ASSERT_TRUE(moved.count(now)) << "a held tile moved without a copy";
        now = moved[now];
      }
      EXPECT_EQ(now, std::make_pair(t.x, t.y));
    }
    if (f->repacked) where.clear();
    for (const AtlasTile& t : f->atlas.tiles) where[{t.face, t.i, t.j}] = {t.x, t.y};
    cache.commit();
    twin.commit();
  }
  EXPECT_GT(served, 20);
  EXPECT_GT(cache.evictions(), 0) << "the budget is small enough to evict";
  EXPECT_GT(cache.repacks(), 0) << "and to fragment";
  EXPECT_LE(cache.texels_held(), layout.texels());
}

TEST(SkyCache, APlanLargerThanTheCacheIsRefused) {
  SkyCache cache;
  cache.set_layout(sky_layout(std::size_t{1} << 20, 12, 4096));  // one 256^2 root
  EXPECT_FALSE(cache.acquire(kKey, plan_at(0.99, 0.0, 1024)));
  SkyCache off;
  EXPECT_FALSE(off.acquire(kKey, plan_at(0.0)));
}

}  // namespace
}  // namespace terrell::pipeline
