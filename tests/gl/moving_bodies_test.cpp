// Terrell GL tests: moving bodies against formulas computed here, independently of the
// renderer's light-cone solution: a backward light ray from each sub-pixel intersected with the
// moving, contracted sphere (where the picture must show it), and a Lorentz transformation into
// the sphere's rest frame (the Penrose-Terrell circle: where and how large the outline is).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/projection.h"
#include "renderer/physics/relativity.h"
#include "renderer/pipeline/gpu_scene.h"
#include "tests/gl/gl_fixture.h"
#include "tests/gl/sky_measures.h"
#include "tests/gl/test_scenes.h"

namespace terrell::testing {
namespace {

using pipeline::Method;

// A sphere of radius r, at rest in its own frame, whose centre is at c0 at world time 0 and
// moves with u. Does the light reaching the eye (x_obs, t_obs) from world direction n (unit,
// eye toward the source) come from it? The ray's point at distance s left at t_obs - s; its
// offset from the centre then is A + B s with A = x_obs - c0 - u t_obs, B = n + u; undone
// contraction (the component along u times gamma) it must be within r.
bool ray_hits(const glm::dvec3& n, const glm::dvec3& x_obs, double t_obs, const glm::dvec3& c0,
              const glm::dvec3& u, double r) {
  const double speed = glm::length(u);
  const glm::dvec3 u_hat = u / speed;
  const double g = physics::lorentz_gamma(speed);
  auto to_rest = [&](const glm::dvec3& v) { return v + (g - 1.0) * glm::dot(v, u_hat) * u_hat; };
  const glm::dvec3 a = to_rest(x_obs - c0 - u * t_obs), b = to_rest(n + u);
  const double qa = glm::dot(b, b), qb = 2.0 * glm::dot(a, b), qc = glm::dot(a, a) - r * r;
  const double disc = qb * qb - 4.0 * qa * qc;
  return disc >= 0.0 && (-qb + std::sqrt(disc)) / (2.0 * qa) >= 0.0;
}

struct FlyBy {
  glm::dvec3 beta;  // the observer's velocity
  double x_seen;    // where along its path the sphere is seen (its retarded x)
  const char* name;
};

void PrintTo(const FlyBy& c, std::ostream* os) { *os << c.name; }

class MovingSphereTest : public GlTest, public ::testing::WithParamInterface<FlyBy> {};

// A small sphere flies along x at u = 0.9, 5 m in front of the eye; the observer's time is
// chosen so that it is seen where it was at x = x_seen (t_obs = x_seen / u + distance then).
// The frame's centroid must be where the backward light rays find it, within 0.5 px at 512^2.
TEST_P(MovingSphereTest, SeenWhereItsRetardedPositionSays) {
  const FlyBy c = GetParam();
  const glm::dvec3 u(0.9, 0.0, 0.0), c0(0.0, 0.0, -5.0);
  const double r = 0.12;
  const scene::Scene s = make_spheres({c0}, r);
  auto gpu = pipeline::upload_scene(gl(), s);
  ASSERT_TRUE(gpu);
  const glm::dvec3 seen_at(c.x_seen, 0.0, -5.0);
  const double t_obs = c.x_seen / u.x + glm::length(seen_at);
  pipeline::View v;
  v.width = v.height = 512;
  v.velocity = c.beta;
  pipeline::RenderSettings settings;
  settings.motion.time = t_obs;
  settings.motion.instances = {{u, c0}};
  auto frame = renderer_->render(*gpu, v, settings);
  ASSERT_TRUE(frame) << frame.error().message;
  save_for_review(frame->srgb, std::string("moving_sphere_") + c.name);
  physics::PerspectiveView pv;
  pv.width = v.width;
  pv.height = v.height;
  pv.fov_y = v.fov_y;
  physics::SkyView sky;
  sky.width = v.width;
  sky.height = v.height;
  sky.fov_y = v.fov_y;
  const glm::dvec3 seen_dir = physics::aberrate_to_observer(glm::normalize(seen_at), c.beta);
  const std::optional<glm::dvec2> near = physics::sky_direction_to_pixel(sky, seen_dir);
  ASSERT_TRUE(near && near->x > 30 && near->x < v.width - 30 && near->y > 30 &&
              near->y < v.height - 30)
      << "the test's sphere should be seen well inside the frame";
  // The coverage centroid of the sphere: 8 x 8 backward rays a pixel.
  const glm::dvec2 expect = coverage_centroid(pv, *near, 24, [&](const glm::dvec3& seen) {
    return ray_hits(physics::aberrate_to_rest(seen, c.beta), glm::dvec3(0.0), t_obs, c0, u, r);
  });
  ASSERT_GT(expect.x, 0.0) << "no ray finds the sphere near (" << near->x << ", " << near->y << ")";
  double mass = 0.0;
  const glm::dvec2 got = measured_centroid(frame->srgb, expect, 24, &mass);
  ASSERT_GT(mass, 5.0) << "the sphere is missing near (" << expect.x << ", " << expect.y << ")";
  const double err = glm::length(got - expect);
  std::printf("[ moving sphere %s ] expected (%.2f, %.2f) got (%.2f, %.2f): %.3f px\n", c.name,
              expect.x, expect.y, got.x, got.y, err);
  EXPECT_LE(err, 0.5);
  // Where it would be without the light's delay: far from where it is seen.
  const glm::dvec3 present = c0 + u * t_obs;
  if (auto p = physics::sky_direction_to_pixel(
          sky, physics::aberrate_to_observer(glm::normalize(present), c.beta))) {
    EXPECT_GT(glm::length(*p - expect), 20.0) << "the test should tell delay from none";
  }
}

INSTANTIATE_TEST_SUITE_P(ObserverVelocities, MovingSphereTest,
                         ::testing::Values(FlyBy{{0, 0, 0}, -1.5, "at_rest_left"},
                                           FlyBy{{0, 0, 0}, 0.0, "at_rest_ahead"},
                                           FlyBy{{0, 0, 0}, 2.0, "at_rest_right"},
                                           FlyBy{{0, 0, -0.5}, 1.0, "forward_0_5"},
                                           FlyBy{{0.6, 0, 0}, -1.0, "alongside_0_6"},
                                           FlyBy{{-0.9, 0, 0}, 5.0, "against_0_9"}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

// Penrose (1959), Terrell (1959): a moving sphere's outline is a circle on the sky. Where, and
// how large, comes from the Lorentz transformation into the sphere's rest frame, where the
// sphere is at rest and the observer moves with -u: there the outline is the circle of angular
// radius asin(r / distance) around the centre's direction, and the observer's aberration maps it
// to the circle through the images of its diameter in the plane of the motion.
TEST_F(GlTest, MovingSphereOutlineIsTheLorentzTransformedCircle) {
  const glm::dvec3 u(0.9, 0.0, 0.0), c0(0.0, 0.0, -4.0);
  const double r = 1.0, g = physics::lorentz_gamma(0.9);
  const glm::dvec3 seen_at(1.0, 0.0, -4.0);
  const double t_obs = seen_at.x / u.x + glm::length(seen_at);
  const scene::Scene s = make_spheres({c0}, r, glm::vec3(1.0f), 192);
  auto gpu = pipeline::upload_scene(gl(), s);
  ASSERT_TRUE(gpu);
  pipeline::View v;
  v.projection = physics::Projection::equirect;
  v.width = 2048;
  v.height = 1024;
  pipeline::RenderSettings settings;
  settings.method = Method::exact;
  settings.linear_float = true;
  settings.face_texels_per_pixel = 2.0;
  settings.motion.time = t_obs;
  settings.motion.instances = {{u, c0}};
  auto frame = renderer_->render(*gpu, v, settings);
  ASSERT_TRUE(frame) << frame.error().message;
  physics::SkyView sky;
  sky.projection = physics::Projection::equirect;
  sky.width = v.width;
  sky.height = v.height;
  const std::vector<glm::dvec3> edge = sky_edge_points(frame->linear, sky);
  ASSERT_GT(edge.size(), 200u) << "the sphere's outline was not found";
  const SkyCircle fit = fit_sky_circle(edge);
  const glm::dvec3 c = fit.centre;
  const double rho = fit.rho, rms = fit.rms, worst = fit.worst;
  const double pixel = 2.0 * 3.14159265358979323846 / v.width;
  // The observer's event in the sphere's rest frame (boost by u, origin at the centre at t = 0).
  const glm::dvec3 x = -c0;  // the eye at the origin, from the centre
  const glm::dvec3 u_hat = glm::normalize(u);
  const glm::dvec3 x_rest = x + (g - 1.0) * glm::dot(x, u_hat) * u_hat - g * u * t_obs;
  const glm::dvec3 centre_rest = glm::normalize(-x_rest);
  const double rho_rest = std::asin(r / glm::length(x_rest));
  const glm::dvec3 axis = glm::normalize(glm::cross(centre_rest, u_hat));
  const glm::dvec3 p0 =
      physics::aberrate_to_observer(glm::angleAxis(rho_rest, axis) * centre_rest, -u);
  const glm::dvec3 p1 =
      physics::aberrate_to_observer(glm::angleAxis(-rho_rest, axis) * centre_rest, -u);
  const glm::dvec3 want_centre = glm::normalize(p0 + p1);
  const double want_rho = 0.5 * physics::angle_between(p0, p1);
  std::printf(
      "[ Penrose-Terrell circle ] %zu edge points; residual rms %.4f px, max %.4f px; radius "
      "%.3f deg (formula %.3f; at rest there %.3f), centre off by %.4f px\n",
      edge.size(), rms / pixel, worst / pixel, glm::degrees(rho), glm::degrees(want_rho),
      glm::degrees(std::asin(r / glm::length(seen_at))),
      physics::angle_between(c, want_centre) / pixel);
  EXPECT_LT(rms, 0.1 * pixel);
  EXPECT_LT(std::abs(rho - want_rho), 0.25 * pixel);
  EXPECT_LT(physics::angle_between(c, want_centre), 0.25 * pixel);
  // Not the retarded centre's direction with the rest radius: the test tells the two apart.
  EXPECT_GT(physics::angle_between(want_centre, glm::normalize(seen_at)) +
                std::abs(want_rho - std::asin(r / glm::length(seen_at))),
            4.0 * pixel);
}

}  // namespace
}  // namespace terrell::testing
