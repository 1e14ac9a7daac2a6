// Terrell GL tests: moving bodies against formulas computed here, independently of the
// renderer's light-cone solution: a backward light ray from each sub-pixel intersected with the
// moving, contracted sphere (where the picture must show it), and a Lorentz transformation into
// the sphere's rest frame (the Penrose-Terrell circle: where and how large the outline is).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/doppler_color.h"
#include "renderer/physics/motion.h"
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
  const SkyCircle want = aberrated_circle(centre_rest, rho_rest, -u);
  const glm::dvec3 want_centre = want.centre;
  const double want_rho = want.rho;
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

// A moving emissive blackbody: an unlit sphere whose colour is the illuminant's, B(T), is seen
// with the colour of B(D T), D = gamma_b (1 + b.n) / (gamma_u (1 + u.n)) for the direction n a
// pixel's backward ray takes in the world frame (the ray must hit the sphere, here and at the
// pixel's neighbours, so that no edge is measured).
TEST_F(GlTest, MovingBlackbodyIsSeenAtTheShiftedTemperature) {
  const double t = 4000.0;
  const physics::DopplerColorModel model(t);
  const glm::dvec3 c0(0.0, 0.0, -6.0);
  const double r = 1.5;
  const scene::Scene s = make_spheres({c0}, r, glm::vec3(model.illuminant_rgb()));
  auto gpu = pipeline::upload_scene(gl(), s);
  ASSERT_TRUE(gpu);
  struct Case {
    glm::dvec3 u, beta;
    const char* name;
  };
  for (const Case& c :
       {Case{{0, 0, 0.6}, {0, 0, 0}, "approaching 0.6"},
        Case{{0, 0, -0.5}, {0, 0, 0}, "receding 0.5"}, Case{{0.8, 0, 0}, {0, 0, 0}, "across 0.8"},
        Case{{0.5, 0, 0}, {0, 0, -0.5}, "across 0.5, observer 0.5 ahead"}}) {
    for (Method m : {Method::sphere, Method::exact}) {
      // At t_obs = 6 the eye sees the light the centre sent from c0 at time 0.
      const double t_obs = 6.0;
      pipeline::View v;
      v.width = v.height = 65;
      v.fov_y = glm::radians(60.0);
      v.velocity = c.beta;
      pipeline::RenderSettings settings;
      settings.method = m;
      settings.linear_float = true;
      settings.effects.doppler = true;
      settings.illuminant_k = t;
      settings.motion.time = t_obs;
      settings.motion.instances = {{c.u, c0}};
      auto frame = renderer_->render(*gpu, v, settings);
      ASSERT_TRUE(frame) << frame.error().message;
      const physics::PerspectiveView pv{v.orientation, v.fov_y, v.width, v.height};
      auto hit = [&](const glm::dvec2& p, glm::dvec3* n) {
        *n = physics::aberrate_to_rest(physics::pixel_to_direction(pv, p), c.beta);
        return ray_hits(*n, glm::dvec3(0.0), t_obs, settings.motion.instances[0].origin, c.u, r);
      };
      double worst = 0.0, d_lo = 1e9, d_hi = 0.0;
      int measured = 0;
      for (int y = 2; y < v.height - 2; y += 2) {
        for (int x = 2; x < v.width - 2; x += 2) {
          glm::dvec3 n, unused;
          const glm::dvec2 p(x + 0.5, y + 0.5);
          if (!hit(p, &n) || !hit(p + glm::dvec2(2, 0), &unused) ||
              !hit(p - glm::dvec2(2, 0), &unused) || !hit(p + glm::dvec2(0, 2), &unused) ||
              !hit(p - glm::dvec2(0, 2), &unused)) {
            continue;
          }
          const double d = physics::doppler_moving(n, c.beta, c.u);
          const float* rgb =
              frame->linear.pixels.data() + (static_cast<std::size_t>(y) * v.width + x) * 4;
          const double duv = glm::length(uv_of_rgb(rgb) - uv_of_blackbody(d * t));
          worst = std::max(worst, duv);
          d_lo = std::min(d_lo, d);
          d_hi = std::max(d_hi, d);
          ++measured;
          EXPECT_LT(duv, 0.002) << pipeline::to_string(m) << " " << c.name << " pixel (" << x
                                << ", " << y << ") D " << d;
        }
      }
      ASSERT_GT(measured, 20) << c.name << ": the sphere should fill much of the frame";
      std::printf("[ moving blackbody ] %s %s: %d pixels, D %.3f..%.3f, worst uv distance %.5f\n",
                  pipeline::to_string(m), c.name, measured, d_lo, d_hi, worst);
    }
  }
}

// Terrell (1959): a distant cube moving across the view is seen turned, not squashed: its face
// toward the eye Lorentz-contracted to a / gamma = a cos(theta) and its trailing face, hidden at
// rest, a u = a sin(theta) wide, theta = arcsin u. Measured across the middle rows of the frame
// (each face its own colour) against the edges' retarded places (physics/motion.h, tested
// against bisection) and against the rotation formula.
TEST_F(GlTest, MovingCubeShowsItsTrailingFaceTurnedByArcsinU) {
  const double half = 0.5, distance = 40.0;
  const glm::dvec3 c0(0.0, 0.0, -distance);
  const scene::Scene cube =
      make_face_coloured_cube(c0, half,
                              {glm::vec3(0, 0, 1), glm::vec3(0, 1, 0), glm::vec3(0.2f),
                               glm::vec3(0.2f), glm::vec3(1, 0, 0), glm::vec3(0.2f)});
  auto gpu = pipeline::upload_scene(gl(), cube);
  ASSERT_TRUE(gpu);
  pipeline::View v;
  v.width = v.height = 512;
  v.fov_y = glm::radians(2.5);
  physics::SkyView sky;
  sky.width = v.width;
  sky.height = v.height;
  sky.fov_y = v.fov_y;
  for (double speed : {0.5, 0.9}) {
    const glm::dvec3 u(speed, 0.0, 0.0);
    pipeline::RenderSettings settings;
    settings.method = Method::polygon;
    settings.linear_float = true;
    settings.motion.time = distance;  // the centre seen where it was at time 0, straight ahead
    settings.motion.instances = {{u, c0}};
    auto frame = renderer_->render(*gpu, v, settings);
    ASSERT_TRUE(frame) << frame.error().message;
    // Widths in pixels: summed red (the face toward the eye) and green (the trailing face) over
    // the middle rows.
    double red = 0.0, green = 0.0;
    const int rows = 64;
    for (int y = v.height / 2 - rows / 2; y < v.height / 2 + rows / 2; ++y) {
      for (int x = 0; x < v.width; ++x) {
        const float* p =
            frame->linear.pixels.data() + (static_cast<std::size_t>(y) * v.width + x) * 4;
        red += static_cast<double>(p[0]);
        green += static_cast<double>(p[1]);
      }
    }
    red /= rows;
    green /= rows;
    // The vertical edges' retarded places, at the height of the eye.
    auto edge_x = [&](double ox, double oz) {
      const glm::dvec3 x0 = c0 + physics::contract(glm::dvec3(ox, 0.0, oz), u);
      const glm::dvec3 seen = physics::retarded_point(x0, u, distance, glm::dvec3(0.0)).position;
      return physics::sky_direction_to_pixel(sky, glm::normalize(seen))->x;
    };
    const double want_red = std::abs(edge_x(half, half) - edge_x(-half, half));
    const double want_green = std::abs(edge_x(-half, half) - edge_x(-half, -half));
    const double pixel = v.fov_y / v.height;              // radians a pixel, near the axis
    const double side = 2.0 * half / (distance * pixel);  // the cube's edge at rest, in pixels
    const double theta = std::asin(speed);
    std::printf(
        "[ Terrell rotation u %.1f ] front %.1f px (edges %.1f, a cos(theta) %.1f), trailing "
        "%.1f px (edges %.1f, a sin(theta) %.1f)\n",
        speed, red, want_red, side * std::cos(theta), green, want_green, side * std::sin(theta));
    EXPECT_NEAR(red, want_red, 1.5);
    EXPECT_NEAR(green, want_green, 1.5);
    EXPECT_NEAR(red / side, std::cos(theta), 0.03);
    EXPECT_NEAR(green / side, std::sin(theta), 0.03);
  }
}

// The face of a moving cube (half-size h, centre c0 at time 0, velocity u) a backward light ray
// from the eye at (x_obs, t_obs) along world direction n meets first, or -1: the ray, a straight
// null line, taken into the cube's rest frame by the Lorentz transformation, against the cube's
// six slabs there. Faces as make_face_coloured_cube numbers them (+X, -X, +Y, -Y, +Z, -Z).
int ray_traced_face(const glm::dvec3& n, const glm::dvec3& x_obs, double t_obs,
                    const glm::dvec3& c0, const glm::dvec3& u, double h) {
  const double g = physics::lorentz_gamma(glm::length(u));
  const glm::dvec3 u_hat = glm::length(u) > 0.0 ? glm::normalize(u) : glm::dvec3(1, 0, 0);
  // The event at distance s: t = t_obs - s, x = x_obs + n s, from the centre's event at t = 0.
  auto rest = [&](double t, const glm::dvec3& x) {
    return x + (g - 1.0) * glm::dot(x, u_hat) * u_hat - g * u * t;
  };
  const glm::dvec3 a = rest(t_obs, x_obs - c0), b = rest(t_obs - 1.0, x_obs - c0 + n) - a;
  double enter = 0.0, leave = 1e30;
  int face = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(b[i]) < 1e-300) {
      if (std::abs(a[i]) > h) return -1;
      continue;
    }
    double s0 = (-h - a[i]) / b[i], s1 = (h - a[i]) / b[i];
    int f = 2 * i + 1;  // entering through -h
    if (s0 > s1) {
      std::swap(s0, s1);
      f = 2 * i;  // through +h
    }
    if (s0 > enter) {
      enter = s0;
      face = f;
    }
    leave = std::min(leave, s1);
  }
  return enter <= leave ? face : -1;
}

// Straight edges between retarded vertices stand for curved images. A cube 1 m across passing
// 2.5 m in front of the eye at u = 0.9, each face its colour, against the ray-traced reference
// (pixel centres): the pixels whose face differs, for each subdivision of the moving triangles.
TEST_F(GlTest, MovingCubeEdgesAgainstARayTracedReference) {
  const double half = 0.5;
  const glm::dvec3 c0(0.0, 0.0, -2.5), u(0.9, 0.0, 0.0);
  const std::array<glm::vec3, 6> colours = {glm::vec3(1, 0, 0), glm::vec3(0, 1, 0),
                                            glm::vec3(0, 0, 1), glm::vec3(1, 1, 0),
                                            glm::vec3(1, 0, 1), glm::vec3(0, 1, 1)};
  const scene::Scene cube = make_face_coloured_cube(c0, half, colours);
  auto gpu = pipeline::upload_scene(gl(), cube);
  ASSERT_TRUE(gpu);
  pipeline::View v;
  v.width = v.height = 256;
  v.fov_y = glm::radians(90.0);
  // Seen 0.4 m below its path and turned a little, so that three faces show.
  v.position = glm::dvec3(0.0, -0.4, 0.0);
  const double t_obs = glm::length(c0 - v.position);
  const physics::PerspectiveView pv{v.orientation, v.fov_y, v.width, v.height};
  // The reference: the face each pixel centre's backward ray meets (-1: none).
  auto reference = [&](const glm::dvec3& vel) {
    std::vector<int> faces(static_cast<std::size_t>(v.width * v.height));
    for (int y = 0; y < v.height; ++y) {
      for (int x = 0; x < v.width; ++x) {
        const glm::dvec3 n = physics::pixel_to_direction(pv, {x + 0.5, y + 0.5});
        faces[static_cast<std::size_t>(y * v.width + x)] =
            ray_traced_face(n, v.position, t_obs, c0, vel, half);
      }
    }
    return faces;
  };
  // Pixels whose face (the nearest of the six colours and black) differs from the reference's:
  // all of them, and those more than a pixel from any edge of the reference (all 8 neighbours
  // show the same face): edges misplaced by more than the sampling can explain.
  struct Differ {
    int all = 0, inner = 0, covered = 0;
  };
  auto differ = [&](const glm::dvec3& vel, int levels) {
    const std::vector<int> want = reference(vel);
    pipeline::RenderSettings s;
    s.method = Method::exact;
    s.linear_float = true;
    s.face_texels_per_pixel = 2.0;
    s.polygon_subdivision = levels;
    if (vel != glm::dvec3(0.0)) {
      s.motion.time = t_obs;
      s.motion.instances = {{vel, c0}};
    }
    Differ d;
    auto frame = renderer_->render(*gpu, v, s);
    if (!frame) return Differ{-1, -1, 0};
    auto at = [&](int x, int y) { return want[static_cast<std::size_t>(y * v.width + x)]; };
    for (int y = 1; y + 1 < v.height; ++y) {
      for (int x = 1; x + 1 < v.width; ++x) {
        d.covered += at(x, y) >= 0 ? 1 : 0;
        const float* p =
            frame->linear.pixels.data() + (static_cast<std::size_t>(y) * v.width + x) * 4;
        int got = -1;
        double best = static_cast<double>(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (int f = 0; f < 6; ++f) {
          const glm::vec3 e = glm::vec3(p[0], p[1], p[2]) - colours[static_cast<std::size_t>(f)];
          if (static_cast<double>(glm::dot(e, e)) < best) {
            best = static_cast<double>(glm::dot(e, e));
            got = f;
          }
        }
        if (got == at(x, y)) continue;
        ++d.all;
        bool inner = true;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) inner = inner && at(x + dx, y + dy) == at(x, y);
        }
        d.inner += inner ? 1 : 0;
      }
    }
    return d;
  };
  const Differ still = differ(glm::dvec3(0.0), 0);
  std::printf("[ moving cube edges ] at rest: %d of %d covered pixels differ, %d off an edge\n",
              still.all, still.covered, still.inner);
  std::vector<Differ> moving;
  for (int levels = 0; levels <= 3; ++levels) {
    moving.push_back(differ(u, levels));
    std::printf(
        "[ moving cube edges ] u 0.9, subdivision %d (%d triangles a face): %d of %d "
        "covered pixels differ from the ray-traced reference, %d more than a pixel from "
        "its edges\n",
        levels, 2 << (2 * levels), moving.back().all, moving.back().covered, moving.back().inner);
  }
  ASSERT_GT(moving[0].covered, 2000) << "the cube should fill part of the frame";
  EXPECT_EQ(still.inner, 0);
  // Unsplit, edges bend away from where they are seen by more than a pixel; split, every
  // difference is an edge pixel's sampling.
  EXPECT_GT(moving[0].inner, 0);
  EXPECT_EQ(moving[2].inner, 0);
  EXPECT_EQ(moving[3].inner, 0);
  EXPECT_LT(moving[3].all, moving[0].all / 2);
}

// Only relative motion matters: one sphere seen (a) by an observer moving with -u past it at
// rest and (b) by an observer at rest with the sphere moving with u. The two observers' events
// are related by the Lorentz transformation: (a)'s event (t_a, x_a) in the sphere's frame is,
// in the world of (b), the event t_b = gamma (t_a + u.x_a'), x_b = boost of x_a. Directions are
// then measured in each observer's own frame, which the boost takes into each other: the same
// picture.
TEST_F(GlTest, MovingObserverAndMovingBodyGiveTheSamePicture) {
  const glm::dvec3 u(0.8, 0.0, 0.0);
  const double g = physics::lorentz_gamma(0.8);
  const glm::dvec3 c0(2.0, 0.0, -5.0);  // off the line across the motion: t' and x' differ
  const scene::Scene s = make_spheres({c0}, 1.5, glm::vec3(1.0f));
  auto gpu = pipeline::upload_scene(gl(), s);
  ASSERT_TRUE(gpu);
  pipeline::View va;
  va.width = va.height = 256;
  va.fov_y = glm::radians(70.0);
  // The camera turns to where the moving observer sees the sphere's centre.
  const glm::dvec3 seen = physics::aberrate_to_observer(glm::normalize(c0), -u);
  va.orientation = glm::angleAxis(std::atan2(-seen.x, -seen.z), glm::dvec3(0.0, 1.0, 0.0));
  // (a): the sphere at rest at c0; the observer moving with -u, at the origin at time 0.
  va.velocity = -u;
  pipeline::RenderSettings sa;
  sa.method = Method::exact;
  sa.linear_float = true;
  auto a = renderer_->render(*gpu, va, sa);
  // (b): the same event in the frame where that observer is at rest (boost by -u): the origin at
  // time 0 again; the sphere moves with u and its centre, at c0 at (a)'s time 0 everywhere, is
  // at x' = c0 + (gamma - 1)(c0.u_hat)u_hat at t' = gamma (u.c0) in (b)'s frame, so at time 0
  // it was at x' - u t'.
  const glm::dvec3 u_hat = glm::normalize(u);
  const glm::dvec3 xb = c0 + (g - 1.0) * glm::dot(c0, u_hat) * u_hat;
  const double tb = g * glm::dot(u, c0);
  // The body's pose places its origin where it is at time 0: the same sphere, placed there.
  const glm::dvec3 origin_b = xb - u * tb;
  const scene::Scene moving = make_spheres({origin_b}, 1.5, glm::vec3(1.0f));
  auto gpu_b = pipeline::upload_scene(gl(), moving);
  ASSERT_TRUE(gpu_b);
  pipeline::View vb = va;
  vb.velocity = glm::dvec3(0.0);
  pipeline::RenderSettings sb = sa;
  sb.motion.time = 0.0;
  sb.motion.instances = {{u, origin_b}};
  auto b = renderer_->render(*gpu_b, vb, sb);
  ASSERT_TRUE(a && b) << (a ? b.error().message : a.error().message);
  double sum2 = 0.0, worst = 0.0, lit = 0.0;
  for (std::size_t i = 1; i < a->linear.pixels.size(); i += 4) {
    const double d = static_cast<double>(a->linear.pixels[i] - b->linear.pixels[i]);
    sum2 += d * d;
    worst = std::max(worst, std::abs(d));
    lit += static_cast<double>(a->linear.pixels[i]);
  }
  const double pixels = static_cast<double>(a->linear.pixels.size() / 4);
  std::printf("[ equivalence ] rms %.5f, largest %.3f, covered %.0f of %.0f pixels\n",
              std::sqrt(sum2 / pixels), worst, lit, pixels);
  EXPECT_GT(lit, 0.05 * pixels) << "the sphere should be in view";
  EXPECT_LT(std::sqrt(sum2 / pixels), 0.02);
}

}  // namespace
}  // namespace terrell::testing
