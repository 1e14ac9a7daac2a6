// Terrell pipeline tests with a real headless context: method sphere against analytic
// results (markers where the formula puts them, beta = 0 equals a plain render, a uniform sky
// shows no seams or holes), EXR values, determinism and GL object leaks.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/gl/objects.h"
#include "renderer/physics/camera.h"
#include "renderer/physics/relativity.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/scene_pass.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "service/render_job.h"
#include "tests/gl/gl_fixture.h"
#include "tests/gl/reference_frames.h"
#include "tests/gl/sky_measures.h"
#include "tests/gl/test_scenes.h"

namespace terrell::testing {
namespace {

using pipeline::Method;

pipeline::View forward_view(int size = 512) {
  pipeline::View v;
  v.width = v.height = size;
  v.fov_y = glm::radians(90.0);
  return v;
}

physics::PerspectiveView as_perspective(const pipeline::View& v) {
  physics::PerspectiveView p;
  p.orientation = v.orientation;
  p.fov_y = v.fov_y;
  p.width = v.width;
  p.height = v.height;
  return p;
}

using PipelineTest = GlTest;

// At beta = 0 the sphere method only resamples the six faces, so its frame must equal one
// plain perspective render. Both are rendered 4x supersampled and box-filtered to 256^2 before
// comparing, so that the measure sees the picture rather than where each method's aliased
// edge samples happen to fall.
TEST_F(PipelineTest, BetaZeroEqualsAPlainRender) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::View v = forward_view(1024);
  v.position = glm::dvec3(room.cameras[0].position);
  pipeline::RenderSettings plain;
  plain.method = Method::plain;
  int index = 0;
  for (const glm::dquat q : {glm::dquat(1, 0, 0, 0), glm::angleAxis(0.6, glm::dvec3(0, 1, 0)),
                             glm::angleAxis(2.5, glm::normalize(glm::dvec3(0.3, 1, 0.2)))}) {
    v.orientation = q;
    auto reference = renderer_->render(*gpu, v, plain);
    ASSERT_TRUE(reference) << reference.error().message;
    const image::Image8 ref_small = image::downsample(reference->srgb, 4);
    auto frame = renderer_->render(*gpu, v, {});
    ASSERT_TRUE(frame) << frame.error().message;
    const image::Image8 small = image::downsample(frame->srgb, 4);
    const auto cmp = image::compare(small, ref_small);
    const std::string tag = "beta0_" + std::to_string(index++);
    save_for_review(small, tag + "_sphere");
    save_for_review(ref_small, tag + "_plain");
    save_for_review(image::diff_image(small, ref_small), tag + "_diff");
    std::printf("[ beta 0 ] view %d: PSNR %.2f dB, max diff %d, faces up to %d texels\n", index,
                cmp.psnr_db, cmp.max_abs_diff, frame->face_size);
    EXPECT_GE(cmp.psnr_db, 40.0) << "max diff " << cmp.max_abs_diff;
  }
}

// Coverage-weighted centroid, in pixels, of the image of a rest-frame disk (directions within
// `alpha` of `n_rest`) as the aberration formula maps it, supersampled 8x8 per pixel.
glm::dvec2 predicted_centroid(const physics::PerspectiveView& view, const glm::dvec3& beta,
                              const glm::dvec3& n_rest, double alpha, const glm::dvec2& around,
                              int radius) {
  const double cos_alpha = std::cos(alpha);
  return coverage_centroid(view, around, radius, [&](const glm::dvec3& seen) {
    return glm::dot(physics::aberrate_to_rest(seen, beta), n_rest) >= cos_alpha;
  });
}

struct MarkerCase {
  double beta;
  glm::dvec3 axis;  // motion direction
  const char* name;
  Method method = Method::sphere;
  // Largest centroid error allowed, px: 0.5 for sphere (its documented bound at the adaptive
  // tessellation), cubemap and exact; polygon's straight edges are its artifact, measured and
  // printed, bounded only so that a marker in the wrong place still fails.
  double bound_px = 0.5;
  // Through the sky cache: the frame measured is the third at its place, after frames at
  // `before` times its speed, so that it reuses their tiles (held tiles serve needs that fell:
  // speeding up ahead, slowing down behind).
  bool sky_reuse = false;
  std::vector<double> before = {0.8, 0.9};
};

void PrintTo(const MarkerCase& c, std::ostream* os) { *os << c.name; }

class MarkerTest : public PipelineTest, public ::testing::WithParamInterface<MarkerCase> {};

TEST_P(MarkerTest, MarkersAppearWhereTheFormulaPutsThem) {
  const MarkerCase c = GetParam();
  const glm::dvec3 beta = c.beta * c.axis;
  pipeline::View v = forward_view(512);
  const physics::PerspectiveView pv = as_perspective(v);
  const double ppr = physics::pixels_per_radian(pv);
  // Markers placed so that they are *seen* on a 3x3 grid: the rest direction comes from the
  // inverse map; each is sized to about 4 px radius in the output (rest size ~ seen size x D).
  std::vector<glm::dvec3> dirs;
  std::vector<double> alphas;
  std::vector<glm::dvec2> targets;
  for (double fy : {0.2, 0.5, 0.8}) {
    for (double fx : {0.2, 0.5, 0.8}) {
      const glm::dvec2 px(fx * v.width, fy * v.height);
      const glm::dvec3 seen = physics::pixel_to_direction(pv, px);
      const glm::dvec3 rest = physics::aberrate_to_rest(seen, beta);
      const double d = physics::doppler_from_rest(rest, beta);
      dirs.push_back(rest);
      alphas.push_back(4.0 / ppr * d * 0.8);
      targets.push_back(px);
    }
  }
  const scene::Scene markers = make_marker_scene(dirs, alphas);
  auto gpu = pipeline::upload_scene(gl(), markers);
  ASSERT_TRUE(gpu);
  pipeline::RenderSettings settings;
  settings.method = c.method;
  settings.sky_reuse = c.sky_reuse;
  for (double before : c.sky_reuse ? c.before : std::vector<double>{}) {
    v.velocity = before * beta;
    ASSERT_TRUE(renderer_->render(*gpu, v, settings));
  }
  v.velocity = beta;
  auto frame = renderer_->render(*gpu, v, settings);
  ASSERT_TRUE(frame) << frame.error().message;
  if (c.sky_reuse) {
    EXPECT_GT(frame->tiles_reused, 0) << "the measured frame reuses tiles";
  }
  save_for_review(frame->srgb,
                  std::string("markers_") + pipeline::to_string(c.method) + "_" + c.name);
  double worst = 0.0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const glm::dvec2 expect = predicted_centroid(pv, beta, dirs[i], alphas[i], targets[i], 14);
    double mass = 0.0;
    const glm::dvec2 got = measured_centroid(frame->srgb, expect, 14, &mass);
    ASSERT_GT(mass, 5.0) << "marker " << i << " is missing near (" << expect.x << ", " << expect.y
                         << ")";
    const double err = glm::length(got - expect);
    worst = std::max(worst, err);
    EXPECT_LE(err, c.bound_px) << c.name << " marker " << i << " expected (" << expect.x << ", "
                               << expect.y << ") got (" << got.x << ", " << got.y << ")";
  }
  std::printf("[ markers %s %s ] worst centroid error %.3f px\n", pipeline::to_string(c.method),
              c.name, worst);
}

INSTANTIATE_TEST_SUITE_P(
    AlongAndAcross, MarkerTest,
    ::testing::Values(
        MarkerCase{0.5, {0, 0, -1}, "along_0_5"}, MarkerCase{0.9, {0, 0, -1}, "along_0_9"},
        MarkerCase{0.99, {0, 0, -1}, "along_0_99"}, MarkerCase{0.5, {1, 0, 0}, "across_0_5"},
        MarkerCase{0.9, {1, 0, 0}, "across_0_9"}, MarkerCase{0.99, {1, 0, 0}, "across_0_99"},
        MarkerCase{0.9, {0, 0, 1}, "against_0_9"},
        MarkerCase{0.9, {0, 0, -1}, "sky_along_0_9", Method::sphere, 0.5, true},
        MarkerCase{0.99, {1, 0, 0}, "sky_across_0_99", Method::sphere, 0.5, true},
        MarkerCase{0.9, {0, 0, 1}, "sky_against_0_9", Method::sphere, 0.5, true, {1.05, 1.02}}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

MarkerCase with(MarkerCase c, Method m, double bound_px = 0.5) {
  c.method = m;
  c.bound_px = bound_px;
  return c;
}

INSTANTIATE_TEST_SUITE_P(
    OtherMethods, MarkerTest,
    ::testing::Values(with({0.5, {0, 0, -1}, "along_0_5"}, Method::cubemap),
                      with({0.9, {0, 0, -1}, "along_0_9"}, Method::cubemap),
                      with({0.99, {1, 0, 0}, "across_0_99"}, Method::cubemap),
                      with({0.9, {0, 0, 1}, "against_0_9"}, Method::cubemap),
                      with({0.5, {0, 0, -1}, "along_0_5"}, Method::exact),
                      with({0.9, {0, 0, -1}, "along_0_9"}, Method::exact),
                      with({0.99, {0, 0, -1}, "along_0_99"}, Method::exact),
                      with({0.99, {1, 0, 0}, "across_0_99"}, Method::exact),
                      with({0.9, {0, 0, 1}, "against_0_9"}, Method::exact),
                      with({0.9, {0, 0, -1}, "along_0_9"}, Method::polygon, 2.0),
                      with({0.99, {1, 0, 0}, "across_0_99"}, Method::polygon, 2.0)),
    [](const auto& param_info) {
      return std::string(pipeline::to_string(param_info.param.method)) + "_" +
             param_info.param.name;
    });

TEST_F(PipelineTest, UniformSkyHasNoSeamsOrHoles) {
  const glm::vec3 sky(0.3f, 0.5f, 0.7f);
  const scene::Scene box = make_sky_box(sky);
  pipeline::RenderSettings settings;
  settings.uncovered_color = glm::vec4(1, 0, 1, 1);  // magenta shows any hole in the sphere
  const std::uint8_t expect[3] = {
      static_cast<std::uint8_t>(std::lround(image::linear_to_srgb(sky.r) * 255)),
      static_cast<std::uint8_t>(std::lround(image::linear_to_srgb(sky.g) * 255)),
      static_cast<std::uint8_t>(std::lround(image::linear_to_srgb(sky.b) * 255))};
  for (const glm::dvec3 beta : {glm::dvec3(0.0), glm::dvec3(0, 0, -0.9), glm::dvec3(0.6, 0.5, 0.3),
                                glm::dvec3(0, -0.99, 0)}) {
    for (const glm::dquat q :
         {glm::dquat(1, 0, 0, 0), glm::angleAxis(0.785, glm::normalize(glm::dvec3(1, 1, 0))),
          glm::angleAxis(3.0, glm::dvec3(0, 1, 0))}) {
      pipeline::View v = forward_view(256);
      v.velocity = beta;
      v.orientation = q;
      auto frame = render(box, v, settings);
      ASSERT_TRUE(frame) << frame.error().message;
      int bad = 0;
      for (int y = 0; y < frame->height; ++y) {
        for (int x = 0; x < frame->width; ++x) {
          const std::uint8_t* p = frame->srgb.row(y) + x * 4;
          for (int k = 0; k < 3; ++k) bad += std::abs(p[k] - expect[k]) > 1 ? 1 : 0;
        }
      }
      if (bad > 0) save_for_review(frame->srgb, "sky_seams");
      EXPECT_EQ(bad, 0) << "beta (" << beta.x << "," << beta.y << "," << beta.z << ")";
    }
  }
}

TEST_F(PipelineTest, ExrValuesRoundTrip) {
  const glm::vec3 sky(0.25f, 2.5f, 7.0f);  // above 1 must survive in EXR
  const scene::Scene box = make_sky_box(sky);
  scene::Scene s = box;
  pipeline::RenderSettings settings;
  settings.linear_float = true;
  auto frame = render(s, forward_view(64), settings);
  ASSERT_TRUE(frame) << frame.error().message;
  auto bytes = image::encode_exr(frame->linear);
  ASSERT_TRUE(bytes);
  auto back = image::decodef(*bytes);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->width, 64);
  for (std::size_t i = 0; i < back->pixels.size(); i += static_cast<std::size_t>(back->channels)) {
    ASSERT_NEAR(back->pixels[i + 0], 0.25f, 0.25f * 2e-3f);
    ASSERT_NEAR(back->pixels[i + 1], 2.5f, 2.5f * 2e-3f);
    ASSERT_NEAR(back->pixels[i + 2], 7.0f, 7.0f * 2e-3f);
  }
}

// Fresh frames (render.sky_reuse off) are a function of the request alone. (With the sky cache a
// frame at a place seen before reuses tiles other frames rendered: as close to the reference,
// not the same bytes; the same sequence gives the same pixels: tests/gl/sky_reuse_test.cpp.)
TEST_F(PipelineTest, SameRequestSameBytes) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::UploadedScene::upload(*ctx_, room);
  ASSERT_TRUE(gpu);
  api::RenderRequest req;
  req.render.sky_reuse = false;
  req.observer.velocity = glm::dvec3(0.3, 0.1, -0.8);
  req.image.width = 200;
  req.image.height = 120;
  auto a = service::render_to_image(*renderer_, *gpu, req);
  auto b = service::render_to_image(*renderer_, *gpu, req);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->bytes, b->bytes);
}

// ... and of nothing the worker rendered before: frames that need larger atlases, at speed and
// wide, between two renders of a small scene leave its bytes as they were (a texture kept from
// a larger frame would change the lookup's normalised coordinates and, with their rounding, a
// pixel here and there by one step of 8 bits).
TEST_F(PipelineTest, SameRequestSameBytesWhateverCameBefore) {
  const scene::Scene room = scene::make_box_room();
  const scene::Scene grid = make_material_grid(3);
  auto gpu_room = pipeline::UploadedScene::upload(*ctx_, room);
  auto gpu_grid = pipeline::UploadedScene::upload(*ctx_, grid);
  ASSERT_TRUE(gpu_room && gpu_grid);
  api::RenderRequest small;
  small.render.sky_reuse = false;
  small.image.width = small.image.height = 256;
  auto first = service::render_to_image(*renderer_, *gpu_grid, small);
  ASSERT_TRUE(first);
  struct Between {
    glm::dvec3 velocity;
    int width, height;
  };
  for (const Between& b : {Between{{0, 0, -0.9}, 512, 512}, Between{{0, 0, -0.99}, 512, 512},
                           Between{{0.5, 0, -0.5}, 700, 512}, Between{{0, 0.6, 0}, 300, 600}}) {
    api::RenderRequest big;
    big.render.sky_reuse = false;
    big.observer.velocity = b.velocity;
    big.image.width = b.width;
    big.image.height = b.height;
    auto between = service::render_to_image(*renderer_, *gpu_room, big);
    auto again = service::render_to_image(*renderer_, *gpu_grid, small);
    ASSERT_TRUE(between && again);
    EXPECT_GT(between->face_size, first->face_size);
    EXPECT_EQ(first->bytes, again->bytes)
        << "after a " << b.width << "x" << b.height << " frame at beta " << glm::length(b.velocity)
        << " (face " << between->face_size << " vs " << first->face_size << ")";
  }
}

// The performance paths change where texels come from, not what they are: rendering only each
// face's footprint (and skipping unseen faces), rendering straight into the face textures and
// drawing the sphere from buffer objects must give the pixels of the paper's path (all six
// faces whole, glCopyTexSubImage2D, client arrays), for slow and fast motion in every
// direction, with a sentinel colour that would show any hole.
TEST_F(PipelineTest, FastPathsMatchThePapersPath) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::View v = forward_view(256);
  v.position = glm::dvec3(room.cameras[0].position);
  pipeline::RenderSettings paper;
  paper.footprint = false;
  paper.transfer = pipeline::FaceTransfer::copy;
  paper.sphere_arrays = pipeline::SphereArrays::client;
  paper.layout = pipeline::FaceLayout::faces;  // the atlas resamples: its own test follows
  paper.uncovered_color = glm::vec4(1.0f, 0.0f, 1.0f, 1.0f);
  pipeline::RenderSettings fast = paper;
  fast.footprint = true;
  fast.sphere_arrays = pipeline::SphereArrays::buffers;
  pipeline::RenderSettings direct = fast;
  direct.transfer = pipeline::FaceTransfer::direct;
  int index = 0;
  for (double beta : {0.0, 0.5, 0.9, 0.99}) {
    for (double angle : {0.0, 1.5707963267948966, 3.141592653589793, 0.7}) {
      v.velocity = glm::dvec3(0.0, 0.0, -beta);
      const double tilt = angle == 0.7 ? 0.4 : 0.0;
      v.orientation = glm::angleAxis(angle, glm::normalize(glm::dvec3(0.0, 1.0, tilt)));
      auto reference = renderer_->render(*gpu, v, paper);
      ASSERT_TRUE(reference) << reference.error().message;
      for (const auto& settings : {fast, direct}) {
        auto frame = renderer_->render(*gpu, v, settings);
        ASSERT_TRUE(frame) << frame.error().message;
        const auto cmp = image::compare(frame->srgb, reference->srgb, 0);
        const bool is_direct = settings.transfer == pipeline::FaceTransfer::direct;
        EXPECT_EQ(cmp.max_abs_diff, 0)
            << "beta " << beta << ", view angle " << angle << ", direct " << is_direct << ": "
            << cmp.fraction_over << " of pixels differ";
        EXPECT_LE(frame->texels_rendered, reference->texels_rendered);
        if (cmp.max_abs_diff != 0) {
          save_for_review(frame->srgb, "fast_path_" + std::to_string(index) + "_fast");
          save_for_review(reference->srgb, "fast_path_" + std::to_string(index) + "_paper");
        }
      }
      ++index;
    }
  }
}

// The face atlas renders each tile at its own 1/D resolution instead of each face at its most
// magnified point's, so its texels differ from the faces layout's; its picture must stay as
// close to the exact reference (method exact at 2 texels per pixel, rendered at 2x and
// box-filtered) as the faces layout's, show no hole (sentinel colour), and render far fewer
// texels at speed. Copy and direct transfer give the same pixels. The per-pixel lookup on the
// triangles' uniform tiles is at least as close to the reference as the triangles, and the
// default adaptive tiles within 1 dB of the uniform ones.
TEST_F(PipelineTest, FaceAtlasKeepsTheQualityOfWholeFaces) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::RenderSettings atlas;
  atlas.uncovered_color = kHoleColor;
  pipeline::RenderSettings faces = atlas;
  faces.layout = pipeline::FaceLayout::faces;
  pipeline::RenderSettings atlas_copy = atlas;
  atlas_copy.transfer = pipeline::FaceTransfer::copy;
  pipeline::RenderSettings atlas_triangles = atlas;  // the sphere drawn tile by tile
  atlas_triangles.atlas_lookup = pipeline::AtlasLookup::triangles;
  pipeline::RenderSettings atlas_uniform = atlas;  // per pixel, the triangles' T x T tiles
  atlas_uniform.atlas_split = pipeline::AtlasSplit::uniform;
  int index = 0;
  for (double beta : {0.0, 0.5, 0.9, 0.99}) {
    for (double angle : {0.0, 1.5707963267948966, 3.141592653589793, 0.7}) {
      pipeline::View v = forward_view(256);
      v.position = glm::dvec3(room.cameras[0].position);
      v.velocity = glm::dvec3(0.0, 0.0, -beta);
      const double tilt = angle == 0.7 ? 0.4 : 0.0;
      v.orientation = glm::angleAxis(angle, glm::normalize(glm::dvec3(0.0, 1.0, tilt)));
      auto reference = exact_reference(*renderer_, *gpu, v);
      ASSERT_TRUE(reference) << reference.error().message;
      const image::Image8& ref_small = *reference;
      auto a = renderer_->render(*gpu, v, atlas);
      ASSERT_TRUE(a) << a.error().message;
      auto f = renderer_->render(*gpu, v, faces);
      ASSERT_TRUE(f) << f.error().message;
      auto c = renderer_->render(*gpu, v, atlas_copy);
      ASSERT_TRUE(c) << c.error().message;
      auto t = renderer_->render(*gpu, v, atlas_triangles);
      ASSERT_TRUE(t) << t.error().message;
      auto u = renderer_->render(*gpu, v, atlas_uniform);
      ASSERT_TRUE(u) << u.error().message;
      const auto ca = image::compare(a->srgb, ref_small);
      const auto cf = image::compare(f->srgb, ref_small);
      const auto ct = image::compare(t->srgb, ref_small);
      const auto cu = image::compare(u->srgb, ref_small);
      const int holes = count_holes(a->srgb) + count_holes(u->srgb);
      std::printf(
          "[ atlas ] beta %.2f angle %.2f: adaptive %d tiles %.3f Mtexels PSNR %.2f dB; uniform "
          "%d tiles %.3f Mtexels PSNR %.2f dB (as triangles %.2f dB); faces %.3f Mtexels PSNR "
          "%.2f dB\n",
          beta, angle, a->tiles_rendered, static_cast<double>(a->texels_rendered) * 1e-6,
          ca.psnr_db, u->tiles_rendered, static_cast<double>(u->texels_rendered) * 1e-6, cu.psnr_db,
          ct.psnr_db, static_cast<double>(f->texels_rendered) * 1e-6, cf.psnr_db);
      const std::string tag = "atlas_" + std::to_string(index++);
      if (holes > 0 || ca.psnr_db < cf.psnr_db - 3.0) {
        save_for_review(a->srgb, tag + "_atlas");
        save_for_review(f->srgb, tag + "_faces");
        save_for_review(t->srgb, tag + "_triangles");
        save_for_review(u->srgb, tag + "_uniform");
        save_for_review(ref_small, tag + "_reference");
      }
      EXPECT_EQ(holes, 0) << "beta " << beta << ", angle " << angle;
      // The faces layout rounds each face up to a power of two and uses its worst axis for
      // both, so where that doubles its texels it is sharper than the atlas's exact 1/D rule;
      // the atlas must stay within 3 dB of it or reach 40 dB (the goldens' "same picture").
      EXPECT_TRUE(ca.psnr_db >= cf.psnr_db - 3.0 || ca.psnr_db >= 40.0)
          << "beta " << beta << ", angle " << angle << ": atlas " << ca.psnr_db << " dB, faces "
          << cf.psnr_db << " dB";
      // The per-pixel lookup is T_mapping^-1 exactly; the triangles interpolate it (a quarter
      // pixel off at most): per pixel, on the same (uniform) tiles, must be at least as close
      // to the reference.
      EXPECT_GE(cu.psnr_db, ct.psnr_db - 0.25)
          << "beta " << beta << ", angle " << angle << ": per pixel " << cu.psnr_db
          << " dB, triangles " << ct.psnr_db << " dB";
      // Adaptive tiles meet the same 1/D rule with fewer texels where the uniform split
      // overshoots it, so they may lose a little of that overshoot's sharpness, never more
      // than 1 dB.
      EXPECT_GE(ca.psnr_db, cu.psnr_db - 1.0)
          << "beta " << beta << ", angle " << angle << ": adaptive " << ca.psnr_db
          << " dB, uniform " << cu.psnr_db << " dB";
      EXPECT_GT(a->tiles_rendered, 0);
      EXPECT_EQ(image::compare(c->srgb, a->srgb, 0).max_abs_diff, 0) << "copy != direct";
      // Looking along the motion at speed the whole sky crowds into the image and faces are
      // seen whole: the atlas renders under half their texels. Elsewhere the faces' footprint
      // rectangles are small already; the atlas's (whole probe cells, 1/64 of a face edge, and
      // gutters) may exceed them, by at most 2x.
      if (beta >= 0.5 && (angle == 0.0 || angle == 0.7)) {
        EXPECT_LT(a->texels_rendered * 2, f->texels_rendered);
      }
      EXPECT_LE(a->texels_rendered, 2 * f->texels_rendered);
    }
  }
}

// The per-pixel atlas lookup takes its rays from the camera's own aspect and field of view: on
// wide and tall frames it must cover every pixel and, on the triangles' uniform tiles, match the
// exact reference at least as well as the sphere's triangles; the default adaptive tiles within
// 1 dB of the uniform ones.
TEST_F(PipelineTest, AtlasLookupCoversWideAndTallFrames) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::RenderSettings lookup;
  lookup.uncovered_color = kHoleColor;
  pipeline::RenderSettings triangles = lookup;
  triangles.atlas_lookup = pipeline::AtlasLookup::triangles;
  pipeline::RenderSettings uniform = lookup;  // per pixel on the triangles' T x T tiles
  uniform.atlas_split = pipeline::AtlasSplit::uniform;
  struct Case {
    int width, height;
    double fov_deg, beta, yaw;
  };
  for (const Case& k : {Case{320, 180, 60.0, 0.9, 0.0}, Case{120, 200, 100.0, 0.9, 0.6},
                        Case{300, 100, 120.0, 0.5, 2.5}}) {
    pipeline::View v;
    v.width = k.width;
    v.height = k.height;
    v.fov_y = glm::radians(k.fov_deg);
    v.position = glm::dvec3(room.cameras[0].position);
    v.velocity = glm::dvec3(0.0, 0.0, -k.beta);
    v.orientation = glm::angleAxis(k.yaw, glm::dvec3(0.0, 1.0, 0.0));
    auto ref_small = exact_reference(*renderer_, *gpu, v);
    ASSERT_TRUE(ref_small) << ref_small.error().message;
    auto a = renderer_->render(*gpu, v, lookup);
    ASSERT_TRUE(a) << a.error().message;
    auto t = renderer_->render(*gpu, v, triangles);
    ASSERT_TRUE(t) << t.error().message;
    auto u = renderer_->render(*gpu, v, uniform);
    ASSERT_TRUE(u) << u.error().message;
    const double pa = image::compare(a->srgb, *ref_small).psnr_db;
    const double pu = image::compare(u->srgb, *ref_small).psnr_db;
    const double pt = image::compare(t->srgb, *ref_small).psnr_db;
    std::printf(
        "[ atlas ] %dx%d fov %.0f beta %.1f: per pixel %.2f dB (uniform tiles %.2f dB), "
        "triangles %.2f dB\n",
        k.width, k.height, k.fov_deg, k.beta, pa, pu, pt);
    EXPECT_EQ(count_holes(a->srgb), 0) << k.width << "x" << k.height;
    EXPECT_EQ(count_holes(u->srgb), 0) << k.width << "x" << k.height << " uniform tiles";
    EXPECT_GE(pu, pt - 0.25) << k.width << "x" << k.height;
    EXPECT_GE(pa, pu - 1.0) << k.width << "x" << k.height << " adaptive vs uniform tiles";
    EXPECT_GE(pa, 30.0) << k.width << "x" << k.height;
  }
}

// Pixels the scene covers in `full` (the pixel and its eight neighbours are not black) that are
// black in `culled`: scene lost to RenderSettings::scene_footprint. Edge pixels are left out:
// a different plan resamples edges a little differently, but never loses an inside pixel.
int lost_pixels(const image::Image8& culled, const image::Image8& full) {
  auto lit = [](const image::Image8& im, int x, int y, int threshold) {
    const std::uint8_t* p = im.row(y) + x * 4;
    return std::max({p[0], p[1], p[2]}) >= threshold;
  };
  int lost = 0;
  for (int y = 1; y + 1 < full.height; ++y) {
    for (int x = 1; x + 1 < full.width; ++x) {
      bool inside = true;
      for (int dy = -1; dy <= 1 && inside; ++dy)
        for (int dx = -1; dx <= 1 && inside; ++dx) inside = lit(full, x + dx, y + dy, 16);
      if (inside && !lit(culled, x, y, 3)) ++lost;
    }
  }
  return lost;
}

image::Image8 to_srgb8(const image::ImageF& f) {
  image::Image8 out;
  out.width = f.width;
  out.height = f.height;
  out.channels = 4;
  out.pixels.assign(f.pixels.size(), std::uint8_t{0});
  for (std::size_t i = 0; i < f.pixels.size(); ++i) {
    const float v = i % 4 == 3 ? f.pixels[i] : image::linear_to_srgb(f.pixels[i]);
    out.pixels[i] = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(v, 0.0f, 1.0f)));
  }
  return out;
}

// RenderSettings::scene_footprint drops the atlas cells through which no pixel sees the scene's
// box, looks the atlas up only in the box's pixel rectangle and clears the rest to the
// background. The tiles it keeps are the full plan's, packed into a smaller atlas, so the
// picture must be the full plan's up to rasteriser rounding at other atlas offsets: almost no
// pixel more than a level apart, no hole, no inside pixel lost, and in a sample of views no
// further from the exact reference than the full plan by more than 1 dB (or at 40 dB and
// above), in 8-bit, through the effects' half-float path and in float output, on adaptive and
// on uniform tiles. It must actually shrink the work when flying at the scene and empty the
// lookup when the scene is out of view.
TEST_F(PipelineTest, SceneFootprintKeepsThePicture) {
  // Textured, lit, alpha-blended tiles in a plane 5 m ahead, and a single small marker off to
  // one side: two scenes seen from outside their boxes.
  const scene::Scene grid = make_material_grid(4);
  const scene::Scene marker =
      make_marker_scene({glm::normalize(glm::dvec3(0.5, 0.2, -1.0))}, {0.05}, 20.0);
  pipeline::RenderSettings on;
  on.uncovered_color = kHoleColor;
  pipeline::RenderSettings doppler = on;
  doppler.effects.doppler = true;
  pipeline::RenderSettings linear = on;
  linear.linear_float = true;
  // Each with the default adaptive tiles and with uniform ones.
  std::vector<pipeline::RenderSettings> all_settings;
  for (const pipeline::AtlasSplit split :
       {pipeline::AtlasSplit::adaptive, pipeline::AtlasSplit::uniform}) {
    for (pipeline::RenderSettings settings : {on, doppler, linear}) {
      settings.atlas_split = split;
      all_settings.push_back(settings);
    }
  }
  // Per split (0 adaptive, 1 uniform): views where the lookup and the texels fell under a
  // quarter, views where the lookup was empty, views, and the texels rendered with the cap.
  struct Tally {
    int shrunk = 0, emptied = 0, cases = 0;
    long long texels = 0;
  };
  std::array<Tally, 2> tally{};
  int cases = 0, referenced = 0;
  double worst_db = 1e9;  // psnr(on) - psnr(off) against the reference, the least
  for (const scene::Scene* sc : {&grid, &marker}) {
    auto gpu = pipeline::upload_scene(gl(), *sc);
    ASSERT_TRUE(gpu);
    for (double beta : {0.0, 0.5, 0.9, 0.99}) {
      for (const glm::dvec3& motion :
           {glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(0, 1, 1))}) {
        for (double yaw : {0.0, 0.6, 3.14159}) {
          pipeline::View v = forward_view(160);
          v.velocity = beta * motion;
          v.orientation = glm::angleAxis(yaw, glm::dvec3(0.0, 1.0, 0.0));
          std::optional<image::Image8> ref;  // the view's exact reference, when sampled
          for (pipeline::RenderSettings settings : all_settings) {
            const bool uniform = settings.atlas_split == pipeline::AtlasSplit::uniform;
            Tally& t = tally[uniform ? 1 : 0];
            auto a = renderer_->render(*gpu, v, settings);
            ASSERT_TRUE(a) << a.error().message;
            settings.scene_footprint = false;
            auto b = renderer_->render(*gpu, v, settings);
            ASSERT_TRUE(b) << b.error().message;
            ++cases;
            ++t.cases;
            const std::string what = sc->name + " beta " + std::to_string(beta) + " yaw " +
                                     std::to_string(yaw) + (settings.linear_float ? " float" : "") +
                                     (settings.effects.doppler ? " doppler" : "") +
                                     (uniform ? " uniform tiles" : "");
            EXPECT_EQ(b->lookup_pixels, 160 * 160) << what;
            EXPECT_LE(a->texels_rendered, b->texels_rendered) << what;
            const image::Image8 ia = settings.linear_float ? to_srgb8(a->linear) : a->srgb;
            const image::Image8 ib = settings.linear_float ? to_srgb8(b->linear) : b->srgb;
            EXPECT_EQ(count_holes(ia), 0) << what;
            EXPECT_EQ(lost_pixels(ia, ib), 0) << what;
            // The tiles kept are the full plan's, only packed elsewhere in a smaller atlas:
            // the same picture up to the rasteriser's rounding at the new offsets (a level here
            // and there; an edge texel at most where a whole scene shrinks into a few texels).
            EXPECT_LE(image::compare(ia, ib, 1).fraction_over, 0.005) << what;
            // Against the reference in a sample of the views (the reference is slow).
            const bool sample = beta != 0.5 && beta != 0.99 && yaw != 3.14159 && motion.z == -1.0;
            if (!settings.linear_float && !settings.effects.doppler && sample) {
              if (!ref) {
                auto r = exact_reference(*renderer_, *gpu, v);
                ASSERT_TRUE(r) << r.error().message;
                ref = std::move(*r);
              }
              const double pa = image::compare(ia, *ref).psnr_db;
              const double pb = image::compare(ib, *ref).psnr_db;
              ++referenced;
              if (std::isfinite(pa) && std::isfinite(pb)) worst_db = std::min(worst_db, pa - pb);
              std::printf("[ scene footprint ] %s: %.2f dB, full plan %.2f dB\n", what.c_str(), pa,
                          pb);
              EXPECT_TRUE(pa >= pb - 1.0 || pa >= 40.0) << what << ": " << pa << " dB vs " << pb;
            }
            if (::testing::Test::HasFailure()) {
              save_for_review(ia, "scene_footprint_" + std::to_string(cases) + "_on");
              save_for_review(ib, "scene_footprint_" + std::to_string(cases) + "_off");
              return;
            }
            t.texels += a->texels_rendered;
            if (a->lookup_pixels == 0) ++t.emptied;
            if (a->lookup_pixels > 0 && a->lookup_pixels < 160 * 160 / 4 &&
                a->texels_rendered * 4 < b->texels_rendered) {
              ++t.shrunk;
            }
          }
        }
      }
    }
  }
  // Tight: a square whose corners are its box's corners, seen head-on with the camera rolled
  // 45 degrees, so that the corners sit on the cap's rim at the rectangle's very edges.
  scene::Scene square = make_marker_scene({}, {}, 1.0);
  square.name = "square";
  scene::Primitive q;
  q.material = 0;
  for (int k = 0; k < 4; ++k)
    q.positions.emplace_back((k & 1) ? 3.0f : -3.0f, (k & 2) ? 3.0f : -3.0f, -10.0f);
  q.indices = {0, 1, 3, 0, 3, 2};
  square.meshes[0].primitives.push_back(std::move(q));
  square.bounds = scene::compute_bounds(square);
  scene::compute_stats(square);
  auto gpu_square = pipeline::upload_scene(gl(), square);
  ASSERT_TRUE(gpu_square);
  for (double beta : {0.0, 0.5, 0.9, 0.99}) {
    pipeline::View v = forward_view(160);
    v.velocity = glm::dvec3(0.0, 0.0, -beta);
    v.orientation = glm::angleAxis(glm::radians(45.0), glm::dvec3(0.0, 0.0, 1.0));
    for (const pipeline::RenderSettings& with : {all_settings[0], all_settings[3]}) {
      pipeline::RenderSettings settings = with;
      auto a = renderer_->render(*gpu_square, v, settings);
      ASSERT_TRUE(a) << a.error().message;
      settings.scene_footprint = false;
      auto b = renderer_->render(*gpu_square, v, settings);
      ASSERT_TRUE(b) << b.error().message;
      const bool uniform = settings.atlas_split == pipeline::AtlasSplit::uniform;
      EXPECT_EQ(lost_pixels(a->srgb, b->srgb), 0) << "square, beta " << beta << " " << uniform;
      EXPECT_EQ(count_holes(a->srgb), 0) << "square, beta " << beta << " " << uniform;
      EXPECT_GT(a->lookup_pixels, 0);
      EXPECT_LT(a->lookup_pixels, 160 * 160 / 2);
    }
  }
  for (std::size_t k = 0; k < tally.size(); ++k) {
    const Tally& t = tally[k];
    std::printf(
        "[ scene footprint ] %s tiles, %d views: lookup and texels under a quarter in %d, lookup "
        "empty in %d, %.3f Mtexels in all\n",
        k == 0 ? "adaptive" : "uniform", t.cases, t.shrunk, t.emptied,
        static_cast<double>(t.texels) * 1e-6);
    EXPECT_GT(t.emptied, 0) << "no view had the scene wholly out of sight";
  }
  std::printf(
      "[ scene footprint ] against the reference (%d views) at worst %.2f dB from the full plan\n",
      referenced, worst_db);
  // On uniform tiles the work shrinks to under a quarter in more than an eighth of the views.
  // Adaptive tiles start from a leaner full plan (the cap drops whole tiles of it, and a large
  // adaptive tile near the scene is kept whole), so the same views must leave them no more work
  // in all than uniform tiles.
  EXPECT_GT(tally[1].shrunk, tally[1].cases / 8) << "the work shrank in too few views";
  EXPECT_LE(tally[0].texels, tally[1].texels) << "adaptive tiles kept more work than uniform ones";
}

// Each material is drawn by a program compiled for its features, and a draw switches program
// between primitives: every tile of the material grid (121 materials, more feature sets than the
// program cache holds) must come out exactly as when that tile is drawn alone.
TEST_F(PipelineTest, EachMaterialLooksTheSameAloneAndAmongOthers) {
  constexpr int kN = 11, kCell = 20, kSize = kN * kCell;
  pipeline::RenderSettings plain;
  plain.method = Method::plain;
  auto all = render(make_material_grid(kN), forward_view(kSize), plain);
  ASSERT_TRUE(all) << all.error().message;
  EXPECT_LE(renderer_->scene_programs(), pipeline::ScenePass::kMaxVariants);
  EXPECT_GT(renderer_->scene_programs_compiled(), pipeline::ScenePass::kMaxVariants)
      << "the grid should need more programs than are kept";
  int lit_tiles = 0;
  for (int k = 0; k < kN * kN; ++k) {
    auto alone = render(make_material_grid(kN, k), forward_view(kSize), plain);
    ASSERT_TRUE(alone) << alone.error().message;
    const int i = k % kN, j = k / kN;  // column, row from the top (image rows are top-down)
    int differing = 0, covered = 0;
    for (int y = j * kCell; y < (j + 1) * kCell; ++y) {
      for (int x = i * kCell; x < (i + 1) * kCell; ++x) {
        const std::size_t o = (static_cast<std::size_t>(y) * kSize + x) * 4;
        bool same = true, background = true;
        for (int c = 0; c < 4; ++c) {
          same = same && all->srgb.pixels[o + c] == alone->srgb.pixels[o + c];
          background = background && alone->srgb.pixels[o + c] == alone->srgb.pixels[c];
        }
        differing += same ? 0 : 1;
        covered += background ? 0 : 1;
      }
    }
    EXPECT_EQ(differing, 0) << "tile " << k << " differs in " << differing << " pixels";
    EXPECT_GT(covered, kCell * kCell / 5) << "tile " << k << " is not drawn";
    lit_tiles += covered > 0 ? 1 : 0;
  }
  EXPECT_EQ(lit_tiles, kN * kN);
}

// DriverQuirks::fence_every_triangles (llvmpipe's bounded scene memory) only adds fences and
// waits between draws: with a budget small enough to fence after every few primitives, every
// method draws the same pixels as with none.
TEST_F(PipelineTest, QuirkFencesKeepThePixels) {
  const scene::Scene grid = make_material_grid(7);
  const pipeline::DriverQuirks driver = renderer_->quirks();
  for (const Method m : {Method::sphere, Method::plain, Method::polygon}) {
    pipeline::RenderSettings st;
    st.method = m;
    pipeline::View v = forward_view(96);
    v.velocity = glm::dvec3(0.0, 0.0, m == Method::plain ? 0.0 : -0.9);
    renderer_->set_quirks({});
    auto none = render(grid, v, st);
    renderer_->set_quirks({.fence_every_triangles = 5});
    auto often = render(grid, v, st);
    ASSERT_TRUE(none && often);
    EXPECT_EQ(none->quirk_fences, 0);
    EXPECT_GT(often->quirk_fences, 10) << "method " << static_cast<int>(m);
    const image::Comparison c = image::compare(often->srgb, none->srgb);
    EXPECT_TRUE(c.same_size);
    EXPECT_EQ(c.max_abs_diff, 0) << "method " << static_cast<int>(m);
  }
  renderer_->set_quirks(driver);
}

// A frame whose stop token has fired ends with deadline_exceeded, leaks no GL object and leaves
// the renderer as any frame does: the next frame is the same as before, bit for bit. A token
// that can fire but does not (so draws are split into chunks and fenced) changes no pixel.
TEST_F(PipelineTest, StoppedFrameEndsCleanlyAndChangesNothing) {
  const scene::Scene grid = make_material_grid(7);
  auto gpu = pipeline::upload_scene(gl(), grid);
  ASSERT_TRUE(gpu);
  for (const Method m : {Method::sphere, Method::exact, Method::plain, Method::polygon}) {
    pipeline::RenderSettings st;
    st.method = m;
    pipeline::View v = forward_view(96);
    v.velocity = glm::dvec3(0.0, 0.0, m == Method::plain ? 0.0 : -0.9);
    auto before = renderer_->render(*gpu, v, st);
    ASSERT_TRUE(before) << before.error().message;
    const long objects = gl::live_objects();
    std::atomic<bool> fired{true};
    auto stopped =
        renderer_->render(*gpu, v, st, StopToken{StopToken::Clock::time_point::max(), &fired});
    ASSERT_FALSE(stopped) << "method " << static_cast<int>(m);
    EXPECT_EQ(stopped.error().code, ErrorCode::deadline_exceeded);
    auto past = renderer_->render(*gpu, v, st, StopToken{StopToken::Clock::now(), nullptr});
    ASSERT_FALSE(past);
    EXPECT_EQ(past.error().code, ErrorCode::deadline_exceeded);
    EXPECT_EQ(gl::live_objects(), objects);
    fired = false;
    auto armed =
        renderer_->render(*gpu, v, st, StopToken{StopToken::Clock::time_point::max(), &fired});
    auto after = renderer_->render(*gpu, v, st);
    ASSERT_TRUE(armed && after);
    EXPECT_EQ(image::compare(after->srgb, before->srgb).max_abs_diff, 0)
        << "method " << static_cast<int>(m);
    EXPECT_EQ(image::compare(armed->srgb, before->srgb).max_abs_diff, 0)
        << "method " << static_cast<int>(m);
  }
}

TEST_F(PipelineTest, NoGlObjectsLeak) {
  const long before = gl::live_objects();
  {
    auto r = pipeline::Renderer::create(*ctx_);
    ASSERT_TRUE(r);
    const scene::Scene room = scene::make_box_room();
    auto gpu = pipeline::upload_scene(gl(), room);
    ASSERT_TRUE(gpu);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(r->render(*gpu, forward_view(128), {}));
  }
  EXPECT_EQ(gl::live_objects(), before);
}

TEST_F(PipelineTest, RejectsBadFaceSize) {
  const scene::Scene box = make_sky_box(glm::vec3(1.0f));
  pipeline::RenderSettings s;
  s.face_size = 1 << 20;
  auto frame = render(box, forward_view(32), s);
  ASSERT_FALSE(frame);
  EXPECT_EQ(frame.error().field, "render.face_size");
}

}  // namespace
}  // namespace terrell::testing
