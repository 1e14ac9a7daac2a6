// Terrell physics tests: moving bodies. Each expectation is computed in the test from its
// definition (the light-cone condition solved by bisection, the contraction of a sphere, the
// Lorentz invariance of the frequency ratio), not from the closed forms under test.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "renderer/physics/motion.h"
#include "renderer/physics/relativity.h"

namespace terrell::physics {
namespace {

glm::dvec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return glm::normalize(glm::dvec3(n(rng), n(rng), n(rng)));
}

// The emission time by bisection on f(t) = |x0 + u t - x_obs| - (t_obs - t), which rises
// strictly with t (slope >= 1 - |u| > 0), from a bracket wide enough for the inputs here.
double retarded_time_by_bisection(const glm::dvec3& x0, const glm::dvec3& u, double t_obs,
                                  const glm::dvec3& x_obs) {
  double lo = t_obs - 1e6, hi = t_obs;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double f = glm::length(x0 + u * mid - x_obs) - (t_obs - mid);
    (f > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(Motion, RetardedTimeSolvesTheLightCone) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (double speed : {0.0, 0.1, 0.5, 0.9, 0.99, 0.999}) {
    for (int k = 0; k < 200; ++k) {
      const glm::dvec3 u = speed * random_unit(rng);
      const glm::dvec3 x0(20 * unit(rng), 20 * unit(rng), 20 * unit(rng));
      const glm::dvec3 x_obs(5 * unit(rng), 5 * unit(rng), 5 * unit(rng));
      const double t_obs = 30 * unit(rng);
      const RetardedPoint p = retarded_point(x0, u, t_obs, x_obs);
      const double t_e = retarded_time_by_bisection(x0, u, t_obs, x_obs);
      const double scale = 1.0 + glm::length(x0 - x_obs) + std::abs(t_obs);
      ASSERT_NEAR(p.emitted_at, t_e, 1e-9 * scale / (1.0 - speed)) << speed;
      EXPECT_NEAR(glm::length(p.position - (x0 + u * p.emitted_at)), 0.0, 1e-9 * scale);
      EXPECT_NEAR(glm::length(p.position - x_obs), p.distance, 1e-9 * scale);
      EXPECT_NEAR(p.distance, t_obs - p.emitted_at, 1e-12 * scale);
      EXPECT_GE(p.distance, 0.0);
    }
  }
}

// The two forms of the root meet where present . u changes sign; far along or against the
// motion the result keeps its relative digits (a point 1e6 m ahead of a body at 0.999).
TEST(Motion, LightTravelTimeKeepsItsDigits) {
  const glm::dvec3 u(0.999, 0, 0);
  for (double x : {1e-6, 1.0, 1e6}) {
    // Ahead on the line of motion: |x - u tau| = tau gives tau = x / (1 + u).
    EXPECT_NEAR(light_travel_time({x, 0, 0}, u), x / 1.999, 1e-14 * x);
    // Behind: tau = x / (1 - u).
    EXPECT_NEAR(light_travel_time({-x, 0, 0}, u), x / 0.001, 1e-9 * x / 0.001);
  }
  // Across the line: tau^2 (1 - u^2) = d^2, tau = gamma d.
  EXPECT_NEAR(light_travel_time({0, 3, 0}, u), 3 * lorentz_gamma(0.999), 1e-12);
  EXPECT_EQ(light_travel_time({0, 0, 0}, u), 0.0);
}

// A unit sphere's points, contracted, lie on the ellipsoid with semi-axis 1 / gamma along u and
// 1 across; and nothing changes at u = 0.
TEST(Motion, ContractionMakesASphereAnEllipsoid) {
  std::mt19937_64 rng(3);
  for (double speed : {0.5, 0.9, 0.99}) {
    const glm::dvec3 u_hat = random_unit(rng);
    const double g = 1.0 / std::sqrt(1.0 - speed * speed);
    for (int k = 0; k < 100; ++k) {
      const glm::dvec3 p = random_unit(rng);
      const glm::dvec3 q = contract(p, speed * u_hat);
      const double along = glm::dot(q, u_hat);
      const glm::dvec3 across = q - along * u_hat;
      EXPECT_NEAR(along * along * g * g + glm::dot(across, across), 1.0, 1e-12);
      EXPECT_NEAR(glm::length(across - (p - glm::dot(p, u_hat) * u_hat)), 0.0, 1e-12);
    }
  }
  EXPECT_EQ(contract({1, 2, 3}, {0, 0, 0}), glm::dvec3(1, 2, 3));
}

// The frequency ratio is the same whichever frame is taken as at rest: an observer moving with
// -u past a source at rest (rest-frame direction n) measures what an observer at rest measures
// from a source moving with u, seen along the aberrated direction.
TEST(Motion, FrequencyRatioIsFrameIndependent) {
  std::mt19937_64 rng(11);
  for (double speed : {0.3, 0.9, 0.99}) {
    for (int k = 0; k < 100; ++k) {
      const glm::dvec3 u = speed * random_unit(rng);
      const glm::dvec3 n_source_frame = random_unit(rng);
      const double observer_moves = doppler_from_rest(n_source_frame, -u);
      const glm::dvec3 n_observer_frame = aberrate_to_observer(n_source_frame, -u);
      const double source_moves = doppler_moving(n_observer_frame, {0, 0, 0}, u);
      EXPECT_NEAR(source_moves / observer_moves, 1.0, 1e-10);
    }
  }
  // u = 0 is the static Doppler factor; beta = 0 the source factor alone.
  const glm::dvec3 n = glm::normalize(glm::dvec3(1, 2, -2)), b(0.1, -0.5, 0.3);
  EXPECT_DOUBLE_EQ(doppler_moving(n, b, {0, 0, 0}), doppler_from_rest(n, b));
  EXPECT_DOUBLE_EQ(doppler_moving(n, {0, 0, 0}, b), source_factor(n, b));
  // Head-on approach at 0.6 (u . n = -0.6): sqrt((1 + 0.6) / (1 - 0.6)) = 2.
  EXPECT_NEAR(source_factor({1, 0, 0}, {-0.6, 0, 0}), 2.0, 1e-12);
}

// Every point of a box, moving, is seen inside retarded_bounds.
TEST(Motion, RetardedBoundsHoldEveryRetardedPoint) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (double speed : {0.5, 0.9, 0.99}) {
    const glm::dvec3 u = speed * random_unit(rng);
    const Box box{{-1, 2, -8}, {3, 4, -5}};
    const glm::dvec3 eye(0.5, 0, 0);
    const double t_obs = 2.0;
    const Box b = retarded_bounds(box, u, t_obs, eye);
    for (int k = 0; k < 2000; ++k) {
      const glm::dvec3 x0 =
          box.min + (box.max - box.min) * glm::dvec3(unit(rng), unit(rng), unit(rng));
      const glm::dvec3 p = retarded_point(x0, u, t_obs, eye).position;
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(p[i], b.min[i] - 1e-9);
        EXPECT_LE(p[i], b.max[i] + 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace terrell::physics
