// Terrell GL tests of the methods and effects against analytic results (docs/physics.md): the
// methods cubemap, exact and polygon at beta = 0 equal a plain render; a sphere's outline stays
// a circle on the sky in an equirect panorama at beta = 0.9; a white plane under a blackbody
// illuminant is seen with the chromaticity of a blackbody at D T (Doppler); a uniform sky ahead
// grows by D^4 (searchlight); EXR carries D per pixel. (Markers per method: pipeline_test.cpp.)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/physics/camera.h"
#include "renderer/physics/doppler_color.h"
#include "renderer/physics/projection.h"
#include "renderer/physics/relativity.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "service/render_job.h"
#include "tests/gl/gl_fixture.h"
#include "tests/gl/sky_measures.h"
#include "tests/gl/test_scenes.h"

namespace terrell::testing {
namespace {

using pipeline::Method;

using MethodsTest = GlTest;

TEST_F(MethodsTest, EveryMethodAtBetaZeroEqualsAPlainRender) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::View v;
  v.width = v.height = 1024;
  v.position = glm::dvec3(room.cameras[0].position);
  v.orientation = glm::angleAxis(0.6, glm::dvec3(0, 1, 0));
  pipeline::RenderSettings plain;
  plain.method = Method::plain;
  auto reference = renderer_->render(*gpu, v, plain);
  ASSERT_TRUE(reference) << reference.error().message;
  const image::Image8 ref_small = image::downsample(reference->srgb, 4);
  for (Method m : {Method::cubemap, Method::exact, Method::polygon}) {
    pipeline::RenderSettings s;
    s.method = m;
    auto frame = renderer_->render(*gpu, v, s);
    ASSERT_TRUE(frame) << frame.error().message;
    const image::Image8 small = image::downsample(frame->srgb, 4);
    const auto cmp = image::compare(small, ref_small);
    save_for_review(small, std::string("beta0_") + pipeline::to_string(m));
    std::printf("[ beta 0 ] %s vs plain: PSNR %.2f dB, max diff %d\n", pipeline::to_string(m),
                cmp.psnr_db, cmp.max_abs_diff);
    EXPECT_GE(cmp.psnr_db, 40.0) << pipeline::to_string(m) << ": max diff " << cmp.max_abs_diff;
  }
}

TEST_F(MethodsTest, SphereOutlineStaysCircularInAnEquirectPanorama) {
  // A disk facing the eye subtends the same circle on the sky as a sphere's outline. Placed 70
  // degrees from the motion, 25 degrees in radius: aberration moves and shrinks it a lot.
  const glm::dvec3 beta(0.0, 0.0, -0.9);
  const glm::dvec3 rest_centre =
      glm::normalize(glm::dvec3(std::sin(glm::radians(70.0)), 0.3, -std::cos(glm::radians(70.0))));
  const double alpha = glm::radians(25.0);
  const scene::Scene disk = make_marker_scene({rest_centre}, {alpha});
  pipeline::View v;
  v.projection = physics::Projection::equirect;
  v.width = 2048;
  v.height = 1024;
  v.velocity = beta;
  pipeline::RenderSettings s;
  s.method = Method::exact;
  s.linear_float = true;
  s.face_texels_per_pixel = 2.0;
  auto frame = render(disk, v, s);
  ASSERT_TRUE(frame) << frame.error().message;
  physics::SkyView sky;
  sky.projection = physics::Projection::equirect;
  sky.width = v.width;
  sky.height = v.height;
  const image::ImageF& img = frame->linear;
  const std::vector<glm::dvec3> edge = sky_edge_points(img, sky);
  if (edge.size() <= 200u) {
    image::Image8 look;
    look.width = img.width;
    look.height = img.height;
    look.channels = 4;
    for (float f : img.pixels) {
      look.pixels.push_back(static_cast<std::uint8_t>(std::clamp(f, 0.0f, 1.0f) * 255.0f));
    }
    save_for_review(look, "equirect_circle");
  }
  ASSERT_GT(edge.size(), 200u) << "the disk's outline was not found (" << edge.size()
                               << " edge points)";
  const SkyCircle fit = fit_sky_circle(edge);
  const glm::dvec3 c = fit.centre;
  const double rho = fit.rho, rms = fit.rms, worst = fit.worst;
  const double pixel = 2.0 * 3.14159265358979323846 / v.width;  // one pixel's angle, radians
  // Where the formula puts the circle: the ends of the diameter in the plane of the motion
  // and the rest centre map to the ends of the seen diameter.
  const SkyCircle want = aberrated_circle(rest_centre, alpha, beta);
  const glm::dvec3 want_centre = want.centre;
  const double want_rho = want.rho;
  std::printf(
      "[ equirect circle ] %zu edge points; residual rms %.4f px, max %.4f px; radius %.3f "
      "deg (formula %.3f), centre off by %.4f px\n",
      edge.size(), rms / pixel, worst / pixel, glm::degrees(rho), glm::degrees(want_rho),
      physics::angle_between(c, want_centre) / pixel);
  EXPECT_LT(rms, 0.1 * pixel);
  EXPECT_LT(std::abs(rho - want_rho), 0.25 * pixel);
  EXPECT_LT(physics::angle_between(c, want_centre), 0.25 * pixel);
  EXPECT_LT(want_rho, 0.6 * alpha) << "the test should see a strongly aberrated disk";
}

TEST_F(MethodsTest, DopplerShiftedWhiteFollowsThePlanckianLocus) {
  for (double t : {6500.0, 4000.0}) {
    const physics::DopplerColorModel model(t);
    const scene::Scene plane = make_lit_plane(glm::vec3(model.illuminant_rgb()));
    pipeline::View v;
    v.width = v.height = 33;
    v.fov_y = glm::radians(100.0);
    pipeline::RenderSettings s;
    s.linear_float = true;
    s.effects.doppler = true;
    s.illuminant_k = t;
    const physics::PerspectiveView pv{v.orientation, v.fov_y, v.width, v.height};
    // D = 1: the colour model is the identity.
    {
      auto on = render(plane, v, s);
      pipeline::RenderSettings off = s;
      off.effects.doppler = false;
      auto plain = render(plane, v, off);
      ASSERT_TRUE(on && plain);
      double worst = 0.0;
      for (std::size_t i = 0; i < on->linear.pixels.size(); ++i) {
        worst = std::max(worst, std::abs(static_cast<double>(on->linear.pixels[i]) -
                                         static_cast<double>(plain->linear.pixels[i])));
      }
      EXPECT_LT(worst, 2e-3) << "Doppler at beta = 0 changed a value by " << worst;
    }
    for (Method m : {Method::sphere, Method::exact}) {
      s.method = m;
      for (double b : {0.3, 0.6, 0.9, -0.5}) {
        v.velocity = glm::dvec3(0.0, 0.0, -b);
        auto frame = render(plane, v, s);
        ASSERT_TRUE(frame) << frame.error().message;
        double worst = 0.0, d_lo = 1e9, d_hi = 0.0;
        for (const glm::ivec2 px :
             {glm::ivec2(16, 16), glm::ivec2(4, 16), glm::ivec2(16, 29), glm::ivec2(2, 2)}) {
          const glm::dvec3 seen = physics::pixel_to_direction(pv, glm::dvec2(px) + 0.5);
          // Only pixels that see the plane (rest-frame directions well in front of it).
          if (physics::aberrate_to_rest(seen, v.velocity).z > -0.1) continue;
          const double d = physics::doppler_from_seen(seen, v.velocity);
          const float* rgb =
              frame->linear.pixels.data() + (static_cast<std::size_t>(px.y) * v.width + px.x) * 4;
          const double duv = glm::length(uv_of_rgb(rgb) - uv_of_blackbody(d * t));
          worst = std::max(worst, duv);
          d_lo = std::min(d_lo, d);
          d_hi = std::max(d_hi, d);
          EXPECT_LT(duv, 0.002) << pipeline::to_string(m) << " T " << t << " beta " << b
                                << " pixel (" << px.x << ", " << px.y << ") D " << d;
        }
        std::printf("[ doppler ] %s T %.0f K beta %.1f: D %.3f..%.3f, worst uv distance %.5f\n",
                    pipeline::to_string(m), t, b, d_lo, d_hi, worst);
      }
    }
  }
}

TEST_F(MethodsTest, SearchlightScalesAUniformSkyByDToTheFourth) {
  const scene::Scene sky = make_sky_box(glm::vec3(0.01f, 0.02f, 0.03f));
  pipeline::View v;
  v.width = v.height = 65;
  v.fov_y = glm::radians(90.0);
  const physics::PerspectiveView pv{v.orientation, v.fov_y, v.width, v.height};
  for (Method m : {Method::sphere, Method::exact, Method::cubemap}) {
    pipeline::RenderSettings s;
    s.method = m;
    s.linear_float = true;
    s.effects.searchlight = true;
    auto rest = render(sky, v, s);
    ASSERT_TRUE(rest) << rest.error().message;
    for (double b : {0.5, 0.9}) {
      v.velocity = glm::dvec3(0.0, 0.0, -b);
      auto frame = render(sky, v, s);
      ASSERT_TRUE(frame) << frame.error().message;
      double worst = 0.0;
      for (const glm::ivec2 px : {glm::ivec2(32, 32), glm::ivec2(5, 32), glm::ivec2(60, 60)}) {
        const glm::dvec3 seen = physics::pixel_to_direction(pv, glm::dvec2(px) + 0.5);
        const double d = physics::doppler_from_seen(seen, v.velocity);
        const std::size_t i = (static_cast<std::size_t>(px.y) * v.width + px.x) * 4;
        for (std::size_t k = 0; k < 3; ++k) {
          const double ratio = static_cast<double>(frame->linear.pixels[i + k]) /
                               static_cast<double>(rest->linear.pixels[i + k]);
          const double rel = std::abs(ratio / std::pow(d, 4.0) - 1.0);
          worst = std::max(worst, rel);
          EXPECT_LT(rel, 0.01) << pipeline::to_string(m) << " beta " << b << " pixel (" << px.x
                               << ", " << px.y << ") D^4 " << std::pow(d, 4.0) << " ratio "
                               << ratio;
        }
      }
      std::printf("[ searchlight ] %s beta %.1f: ahead D^4 %.2f, worst relative error %.5f\n",
                  pipeline::to_string(m), b, std::pow(std::sqrt((1 + b) / (1 - b)), 4.0), worst);
    }
    v.velocity = glm::dvec3(0.0);
  }
}

TEST_F(MethodsTest, ExrCarriesTheDopplerFactorPerPixel) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::UploadedScene::upload(*ctx_, room);
  ASSERT_TRUE(gpu);
  api::RenderRequest req;
  req.observer.velocity = glm::dvec3(0.3, 0.0, -0.8);
  req.image.width = 96;
  req.image.height = 64;
  req.image.format = api::ImageFormat::exr;
  req.image.doppler_channel = true;
  auto out = service::render_to_image(*renderer_, *gpu, req);
  ASSERT_TRUE(out) << out.error().message;
  std::vector<std::string> names;
  auto img = image::decodef(out->bytes, 0, &names);
  ASSERT_TRUE(img) << img.error().message;
  ASSERT_EQ(img->channels, 5);
  EXPECT_EQ(names, (std::vector<std::string>{"R", "G", "B", "A", "D"}));
  const physics::PerspectiveView pv{out->view.orientation, out->view.fov_y, 96, 64};
  double worst = 0.0;
  for (int y = 0; y < 64; y += 7) {
    for (int x = 0; x < 96; x += 5) {
      const glm::dvec3 seen = physics::pixel_to_direction(pv, glm::dvec2(x + 0.5, y + 0.5));
      const double d = physics::doppler_from_seen(seen, req.observer.velocity);
      const double got =
          static_cast<double>(img->pixels[(static_cast<std::size_t>(y) * 96 + x) * 5 + 4]);
      worst = std::max(worst, std::abs(got / d - 1.0));
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST_F(MethodsTest, PanoramasOfEveryMethodAgreeWithExact) {
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  for (physics::Projection p : {physics::Projection::equirect, physics::Projection::fisheye}) {
    pipeline::View v;
    v.position = glm::dvec3(room.cameras[0].position);
    v.velocity = glm::dvec3(0.0, 0.0, -0.9);
    v.projection = p;
    v.width = p == physics::Projection::equirect ? 1024 : 512;
    v.height = 512;
    v.fov_y = glm::radians(180.0);
    pipeline::RenderSettings exact;
    exact.method = Method::exact;
    auto reference = renderer_->render(*gpu, v, exact);
    ASSERT_TRUE(reference) << reference.error().message;
    const image::Image8 ref_small = image::downsample(reference->srgb, 2);
    for (Method m : {Method::sphere, Method::cubemap, Method::polygon}) {
      pipeline::RenderSettings s;
      s.method = m;
      auto frame = renderer_->render(*gpu, v, s);
      ASSERT_TRUE(frame) << frame.error().message;
      const image::Image8 small = image::downsample(frame->srgb, 2);
      const auto cmp = image::compare(small, ref_small);
      const std::string tag = std::string(physics::to_string(p)) + "_" + pipeline::to_string(m);
      save_for_review(small, "panorama_" + tag);
      std::printf("[ panorama ] %s vs exact: PSNR %.2f dB\n", tag.c_str(), cmp.psnr_db);
      // The same sky: sphere and cubemap closely; polygon's straight edges cost it more.
      EXPECT_GE(cmp.psnr_db, m == Method::polygon ? 20.0 : 28.0) << tag;
    }
  }
}

TEST_F(MethodsTest, PolygonSubdivisionConvergesToExact) {
  // The box room's walls are a few large triangles: at beta = 0.99 the polygon method's straight
  // edges are badly wrong; splitting each triangle into 4^n brings it toward exact.
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene(gl(), room);
  ASSERT_TRUE(gpu);
  pipeline::View v;
  v.width = v.height = 256;
  v.position = glm::dvec3(room.cameras[0].position);
  v.velocity = glm::dvec3(0.0, 0.0, -0.99);
  pipeline::RenderSettings exact;
  exact.method = Method::exact;
  auto reference = renderer_->render(*gpu, v, exact);
  ASSERT_TRUE(reference) << reference.error().message;
  double last = 0.0;
  for (int n : {0, 2, 4}) {
    pipeline::RenderSettings s;
    s.method = Method::polygon;
    s.polygon_subdivision = n;
    auto frame = renderer_->render(*gpu, v, s);
    ASSERT_TRUE(frame) << frame.error().message;
    const auto cmp = image::compare(frame->srgb, reference->srgb);
    save_for_review(frame->srgb, "polygon_subdivision_" + std::to_string(n));
    std::printf("[ polygon ] subdivision %d (x%d triangles): PSNR %.2f dB vs exact\n", n,
                1 << (2 * n), cmp.psnr_db);
    EXPECT_GT(cmp.psnr_db, last + 3.0) << "subdivision " << n << " did not get closer";
    last = cmp.psnr_db;
  }
  EXPECT_GT(last, 30.0);
  pipeline::RenderSettings bad;
  bad.method = Method::polygon;
  bad.polygon_subdivision = 5;
  auto refused = renderer_->render(*gpu, v, bad);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().field, "render.polygon_subdivision");
}

}  // namespace
}  // namespace terrell::testing
