// Terrell GL tests: the sky cache (RenderSettings::sky_reuse). The first frame at a place renders
// fresh (the cache admits a place on its second frame). Frames that reuse rest-frame sky tiles
// from earlier frames, through a velocity sweep and a pan at one place, must be as close
// to the exact reference as the same frames rendered fresh (PSNR within 0.5 dB) and show no
// hole; the same sequence gives the same pixels; a small budget evicts and repacks without
// losing truth or leaking GL objects; and a change of scene, light, background or place never
// reuses a tile.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/pipeline/gpu_scene.h"
#include "renderer/scene/box_room.h"
#include "tests/gl/gl_fixture.h"
#include "tests/gl/reference_frames.h"

namespace terrell::testing {
namespace {

using SkyReuseTest = GlTest;

struct Step {
  double beta;
  double yaw_deg;
};

// A sweep from rest to 0.99 looking ahead (16 frames evenly spaced in rapidity), then a look
// around at 0.99 (12 steps of 10 degrees).
std::vector<Step> sweep_and_pan() {
  std::vector<Step> steps;
  for (int k = 0; k < 16; ++k) steps.push_back({std::tanh(std::atanh(0.99) * k / 15.0), 0.0});
  for (int k = 1; k <= 12; ++k) steps.push_back({0.99, 10.0 * k});
  return steps;
}

pipeline::View view_of(const scene::Scene& room, const Step& s, int size = 256) {
  pipeline::View v;
  v.width = v.height = size;
  v.fov_y = glm::radians(90.0);
  v.position = glm::dvec3(room.cameras[0].position);
  v.velocity = glm::dvec3(0.0, 0.0, -s.beta);
  v.orientation = glm::angleAxis(glm::radians(s.yaw_deg), glm::dvec3(0.0, 1.0, 0.0));
  return v;
}

pipeline::RenderSettings with_reuse(bool on) {
  pipeline::RenderSettings s;
  s.sky_reuse = on;
  s.uncovered_color = kHoleColor;
  return s;
}

// The references of the sequence's views (method exact at 2x, box-filtered).
std::vector<image::Image8> references(pipeline::Renderer& r, const pipeline::GpuScene& gpu,
                                      const scene::Scene& room, const std::vector<Step>& steps) {
  std::vector<image::Image8> refs;
  for (const Step& s : steps) {
    auto ref = exact_reference(r, gpu, view_of(room, s));
    EXPECT_TRUE(ref) << ref.error().message;
    refs.push_back(ref ? *ref : image::Image8{});
  }
  return refs;
}

std::string tag_of(const Step& s) {
  char t[64];
  std::snprintf(t, sizeof t, "sky_reuse_beta_%.2f_yaw_%03.0f", s.beta, s.yaw_deg);
  return t;
}

TEST_F(SkyReuseTest, SweepAndPanFramesAreAsCloseToTheReferenceAsFreshOnes) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  const std::vector<Step> steps = sweep_and_pan();
  const std::vector<image::Image8> refs = references(*renderer_, *gpu, room, steps);
  long long reused = 0, rendered = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const pipeline::View v = view_of(room, steps[k]);
    auto fresh = renderer_->render(*gpu, v, with_reuse(false));
    ASSERT_TRUE(fresh) << fresh.error().message;
    auto kept = renderer_->render(*gpu, v, with_reuse(true));
    ASSERT_TRUE(kept) << kept.error().message;
    EXPECT_EQ(kept->sky_cached, k > 0) << "the first frame at a place is fresh";
    EXPECT_FALSE(fresh->sky_cached);
    const auto cf = image::compare(fresh->srgb, refs[k]);
    const auto ck = image::compare(kept->srgb, refs[k]);
    std::printf("[ sky reuse ] beta %.2f yaw %3.0f: fresh %.2f dB; reused %d of %d tiles %.2f dB\n",
                steps[k].beta, steps[k].yaw_deg, cf.psnr_db, kept->tiles_reused,
                kept->tiles_reused + kept->tiles_rendered, ck.psnr_db);
    if (k == 0 || k == 15 || k == steps.size() - 1) save_for_review(kept->srgb, tag_of(steps[k]));
    if (ck.psnr_db < cf.psnr_db - 0.5) {
      save_for_review(kept->srgb, tag_of(steps[k]) + "_reused");
      save_for_review(fresh->srgb, tag_of(steps[k]) + "_fresh");
      save_for_review(refs[k], tag_of(steps[k]) + "_reference");
    }
    EXPECT_EQ(count_holes(kept->srgb), 0) << tag_of(steps[k]);
    // Within 0.5 dB of the fresh frame, or 45 dB or more from the reference (the same picture:
    // the goldens' bar is 40 dB), which views of little but one magnified wall reach.
    EXPECT_GE(ck.psnr_db, std::min(cf.psnr_db - 0.5, 45.0)) << tag_of(steps[k]);
    if (k > 1) {
      EXPECT_GT(kept->tiles_reused, 0) << tag_of(steps[k]);
    }
    reused += kept->tiles_reused;
    rendered += kept->tiles_rendered;
  }
  EXPECT_GT(reused, 2 * rendered) << "most tiles of the sequence are reused";
}

TEST_F(SkyReuseTest, TheSameSequenceGivesTheSamePixels) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  auto twin = pipeline::Renderer::create(*ctx_);
  ASSERT_TRUE(twin);
  for (const Step& s : sweep_and_pan()) {
    auto a = renderer_->render(*gpu, view_of(room, s), with_reuse(true));
    auto b = twin->render(*gpu, view_of(room, s), with_reuse(true));
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->tiles_reused, b->tiles_reused);
    EXPECT_TRUE(a->srgb.pixels == b->srgb.pixels) << tag_of(s);
  }
}

// Two 1024^2 roots (24 MiB): the sweep and pan evict and repack, every frame stays as close to
// the reference as a fresh one, and in a second round the live GL objects stay as many as after
// the first (objects made once, on first need, are made in the first).
TEST_F(SkyReuseTest, ASmallBudgetEvictsAndRepacksYetFramesStayTrueAndGlObjectsFlat) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  const std::vector<Step> steps = sweep_and_pan();
  const std::vector<image::Image8> refs = references(*renderer_, *gpu, room, steps);
  std::vector<double> fresh_db;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    auto fresh = renderer_->render(*gpu, view_of(room, steps[k]), with_reuse(false));
    ASSERT_TRUE(fresh);
    fresh_db.push_back(image::compare(fresh->srgb, refs[k]).psnr_db);
  }
  renderer_->set_sky_cache_bytes(std::size_t{24} << 20);
  long objects = -1;
  for (int round = 0; round < 2; ++round) {
    for (std::size_t k = 0; k < steps.size(); ++k) {
      auto f = renderer_->render(*gpu, view_of(room, steps[k]), with_reuse(true));
      ASSERT_TRUE(f) << f.error().message;
      EXPECT_EQ(f->sky_cached, round > 0 || k > 0) << tag_of(steps[k]) << ": fits the small cache";
      EXPECT_GE(image::compare(f->srgb, refs[k]).psnr_db, std::min(fresh_db[k] - 0.5, 45.0))
          << tag_of(steps[k]);
      EXPECT_EQ(count_holes(f->srgb), 0);
      if (round == 1) {
        EXPECT_EQ(pipeline::live_gl_objects(), objects) << "after " << tag_of(steps[k]);
      }
    }
    objects = pipeline::live_gl_objects();
  }
  const auto stats = renderer_->sky_cache_stats();
  std::printf("[ sky reuse ] 24 MiB: %lld evictions, %lld repacks, %zu tiles held, %zu bytes\n",
              stats.evictions, stats.repacks, stats.tiles, stats.bytes);
  EXPECT_GT(stats.evictions, 0);
  EXPECT_LE(stats.bytes, std::size_t{24} << 20);
}

// Tiles are reused only for the same scene upload, eye and background: a scene with other
// lights, the same scene uploaded again, another background colour or a millimetre's move all
// render every tile afresh, and give the picture a cold renderer gives (to within the float
// rounding of where in the texture the tiles happen to lie: a stale tile would differ by tens of
// levels where the light changed).
TEST_F(SkyReuseTest, ASceneLightBackgroundOrPlaceChangeNeverReusesATile) {
  scene::Scene room = scene::make_box_room();
  scene::Scene relit = room;
  ASSERT_FALSE(relit.lights.empty());
  relit.lights[0].color = glm::vec3(1.0f, 0.3f, 0.1f);
  auto a = pipeline::upload_scene(gl(), room);
  auto b = pipeline::upload_scene(gl(), relit);
  auto a_again = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(a && b && a_again);
  const pipeline::View v = view_of(room, {0.5, 0.0});
  pipeline::View moved = v;
  moved.position.x += 1e-3;
  pipeline::RenderSettings blue = with_reuse(true);
  blue.background.kind = pipeline::Background::Kind::color;
  blue.background.color = glm::vec3(0.0f, 0.0f, 0.5f);
  // The first frame at a place is fresh, the second fills the cache, the third reuses it.
  auto admitted = renderer_->render(*a, v, with_reuse(true));
  ASSERT_TRUE(admitted);
  EXPECT_FALSE(admitted->sky_cached);
  auto first = renderer_->render(*a, v, with_reuse(true));
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->sky_cached);
  auto same = renderer_->render(*a, v, with_reuse(true));
  ASSERT_TRUE(same);
  EXPECT_EQ(same->tiles_rendered, 0) << "the same frame again reuses every tile";
  struct Case {
    const char* what;
    const pipeline::GpuScene& gpu;
    pipeline::View view;
    pipeline::RenderSettings settings;
  };
  const Case cases[] = {{"other lights", *b, v, with_reuse(true)},
                        {"uploaded again", *a_again, v, with_reuse(true)},
                        {"background colour", *a, v, blue},
                        {"moved 1 mm", *a, moved, with_reuse(true)}};
  for (const Case& c : cases) {
    // Twice each: the second frame goes through the cache, which must hold nothing for it.
    ASSERT_TRUE(renderer_->render(c.gpu, c.view, c.settings)) << c.what;
    auto f = renderer_->render(c.gpu, c.view, c.settings);
    ASSERT_TRUE(f) << c.what;
    EXPECT_TRUE(f->sky_cached) << c.what;
    EXPECT_EQ(f->tiles_reused, 0) << c.what;
    auto cold = pipeline::Renderer::create(*ctx_);
    ASSERT_TRUE(cold);
    ASSERT_TRUE(cold->render(c.gpu, c.view, c.settings));
    auto expect = cold->render(c.gpu, c.view, c.settings);
    ASSERT_TRUE(expect);
    const auto cmp = image::compare(f->srgb, expect->srgb);
    EXPECT_LE(cmp.max_abs_diff, 2) << c.what;
    EXPECT_GE(cmp.psnr_db, 50.0) << c.what;
  }
  auto relit_frame = renderer_->render(*b, v, with_reuse(true));
  ASSERT_TRUE(relit_frame);
  EXPECT_LT(image::compare(relit_frame->srgb, first->srgb).psnr_db, 30.0)
      << "the light change shows";
}

}  // namespace
}  // namespace terrell::testing
