// Terrell api tests: batch camera paths (api/batch_path.h): exact endpoints, position lerp,
// shortest-path slerp, velocity interpolated in rapidity, frame counts. GL-free.
#include "api/batch_path.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/quaternion.hpp>

namespace terrell::api {
namespace {

constexpr double kPi = 3.14159265358979323846;

glm::dquat turn_y(double degrees) {
  return glm::angleAxis(glm::radians(degrees), glm::dvec3(0.0, 1.0, 0.0));
}

// Rotation angle between two unit quaternions, radians in [0, pi].
double angle_between(const glm::dquat& a, const glm::dquat& b) {
  const double d = std::min(1.0, std::abs(glm::dot(a, b)));
  return 2.0 * std::acos(d);
}

Keyframe key(const glm::dvec3& position, const glm::dquat& orientation,
             const glm::dvec3& velocity) {
  Keyframe k;
  k.position = position;
  k.orientation = orientation;
  k.velocity = velocity;
  return k;
}

void expect_same(const Keyframe& a, const Keyframe& b) {
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.orientation, b.orientation);
  EXPECT_EQ(a.velocity, b.velocity);
}

TEST(InterpolateVelocity, Endpoints) {
  const glm::dvec3 a(0.1, -0.3, 0.7);
  const glm::dvec3 b(-0.6, 0.2, 0.05);
  EXPECT_EQ(interpolate_velocity(a, b, 0.0), a);
  EXPECT_EQ(interpolate_velocity(a, b, 1.0), b);
  for (double t : {0.0, 0.1, 0.5, 0.77, 1.0}) EXPECT_EQ(interpolate_velocity(a, a, t), a) << t;
  EXPECT_EQ(interpolate_velocity(glm::dvec3(0.0), glm::dvec3(0.0), 0.5), glm::dvec3(0.0));
}

TEST(InterpolateVelocity, RapidityMidpoints) {
  // Opposite speeds cancel.
  const glm::dvec3 m = interpolate_velocity({0.9, 0, 0}, {-0.9, 0, 0}, 0.5);
  EXPECT_NEAR(glm::length(m), 0.0, 1e-15);
  // From rest to 0.99: half the rapidity.
  const glm::dvec3 h = interpolate_velocity({0, 0, 0}, {0.99, 0, 0}, 0.5);
  EXPECT_NEAR(h.x, std::tanh(std::atanh(0.99) / 2.0), 1e-15);
  EXPECT_EQ(h.y, 0.0);
  EXPECT_EQ(h.z, 0.0);
  // Speeds along one line change evenly in rapidity.
  for (double t : {0.25, 0.5, 0.75}) {
    const glm::dvec3 v = interpolate_velocity({0, 0, -0.5}, {0, 0, -0.95}, t);
    const double expected = std::tanh((1.0 - t) * std::atanh(0.5) + t * std::atanh(0.95));
    EXPECT_NEAR(v.z, -expected, 1e-14) << t;
  }
}

TEST(InterpolateVelocity, StaysBelowLight) {
  const double fast = std::nextafter(1.0, 0.0);
  const glm::dvec3 a(fast, 0.0, 0.0);
  const glm::dvec3 b(0.0, 0.0, 0.999999999);
  for (int i = 0; i <= 100; ++i) {
    const double t = i / 100.0;
    EXPECT_LT(glm::length(interpolate_velocity(a, b, t)), 1.0) << t;
    EXPECT_LT(glm::length(interpolate_velocity(a, a * 0.999, t)), 1.0) << t;
  }
}

TEST(SamplePath, EndpointsAreExact) {
  const std::vector<Keyframe> keys = {key({0.1, 0.2, 0.3}, turn_y(10), {0.3, 0.1, 0}),
                                      key({1.7, -2.9, 3.3}, turn_y(-73), {0, -0.8, 0.1}),
                                      key({-5.5, 0.25, 9.1}, turn_y(170), {0.05, 0, -0.6})};
  for (int frames : {2, 3, 7, 100}) {
    const auto out = sample_path(keys, frames);
    ASSERT_EQ(out.size(), static_cast<std::size_t>(frames));
    expect_same(out.front(), keys.front());
    expect_same(out.back(), keys.back());
  }
  // Frames that fall exactly on a keyframe are that keyframe.
  const auto five = sample_path(keys, 5);
  expect_same(five[2], keys[1]);
}

TEST(SamplePath, FrameCounts) {
  const std::vector<Keyframe> one = {key({1, 2, 3}, turn_y(30), {0.5, 0, 0})};
  for (int frames : {1, 2, 9}) {
    const auto out = sample_path(one, frames);
    ASSERT_EQ(out.size(), static_cast<std::size_t>(frames));
    for (const Keyframe& k : out) expect_same(k, one.front());
  }
  const std::vector<Keyframe> two = {key({0, 0, 0}, turn_y(0), {0, 0, 0}),
                                     key({1, 0, 0}, turn_y(0), {0, 0, 0})};
  const auto single = sample_path(two, 1);
  ASSERT_EQ(single.size(), 1u);
  expect_same(single.front(), two.front());
  EXPECT_TRUE(sample_path(two, 0).empty());
  EXPECT_TRUE(sample_path({}, 5).empty());
}

TEST(SamplePath, PositionsAreLinear) {
  const std::vector<Keyframe> keys = {key({0, 0, 0}, turn_y(0), {0, 0, 0}),
                                      key({10, 0, 0}, turn_y(0), {0, 0, 0}),
                                      key({10, 0, -20}, turn_y(0), {0, 0, 0})};
  const auto out = sample_path(keys, 9);  // t = i/8: segment = floor(t * 2)
  ASSERT_EQ(out.size(), 9u);
  for (int i = 0; i <= 4; ++i) {
    EXPECT_NEAR(out[static_cast<std::size_t>(i)].position.x, 2.5 * i, 1e-12) << i;
    EXPECT_NEAR(out[static_cast<std::size_t>(i)].position.z, 0.0, 1e-12) << i;
  }
  for (int i = 4; i <= 8; ++i) {
    EXPECT_NEAR(out[static_cast<std::size_t>(i)].position.x, 10.0, 1e-12) << i;
    EXPECT_NEAR(out[static_cast<std::size_t>(i)].position.z, -5.0 * (i - 4), 1e-12) << i;
  }
}

TEST(SamplePath, SlerpMidpointOfAQuarterTurn) {
  const std::vector<Keyframe> keys = {key({0, 0, 0}, turn_y(0), {0, 0, 0}),
                                      key({0, 0, 0}, turn_y(90), {0, 0, 0})};
  const auto out = sample_path(keys, 3);
  ASSERT_EQ(out.size(), 3u);
  const glm::dquat mid = out[1].orientation;
  EXPECT_NEAR(glm::length(mid), 1.0, 1e-12);
  EXPECT_NEAR(angle_between(mid, keys[0].orientation), kPi / 4.0, 1e-12);
  EXPECT_NEAR(angle_between(mid, keys[1].orientation), kPi / 4.0, 1e-12);
  // The camera's forward (-Z) is turned 45 degrees about +Y.
  const glm::dvec3 forward = mid * glm::dvec3(0, 0, -1);
  EXPECT_NEAR(forward.x, -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(forward.z, -std::sqrt(0.5), 1e-12);

  // The same rotation given with the opposite sign still takes the short way.
  const std::vector<Keyframe> flipped = {keys[0], key({0, 0, 0}, -turn_y(90), {0, 0, 0})};
  const auto out2 = sample_path(flipped, 3);
  EXPECT_NEAR(angle_between(out2[1].orientation, keys[0].orientation), kPi / 4.0, 1e-12);
  const glm::dvec3 forward2 = out2[1].orientation * glm::dvec3(0, 0, -1);
  EXPECT_NEAR(forward2.x, -std::sqrt(0.5), 1e-12);
}

TEST(SamplePath, VelocityByRapidity) {
  const std::vector<Keyframe> keys = {key({0, 0, 0}, turn_y(0), {0, 0, 0}),
                                      key({0, 0, 0}, turn_y(0), {0.99, 0, 0})};
  const auto out = sample_path(keys, 3);
  EXPECT_NEAR(out[1].velocity.x, std::tanh(std::atanh(0.99) / 2.0), 1e-15);
}

// A timed path at constant speed: frames evenly spaced in world time, proper time t / gamma.
TEST(SamplePath, TimedAtConstantSpeed) {
  Keyframe a, b;
  a.velocity = b.velocity = {0.6, 0.0, 0.0};
  a.time = 2.0;
  b.time = 12.0;
  b.position = {6.0, 0.0, 0.0};
  const auto out = sample_path({a, b}, 6, true);
  ASSERT_EQ(out.size(), 6u);
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_NEAR(out[k].time, 2.0 + 2.0 * static_cast<double>(k), 1e-12);
    EXPECT_NEAR(out[k].proper_time, 2.0 * static_cast<double>(k) * 0.8, 1e-12);
  }
  // Untimed, every time (and proper time) is 0, as before times existed.
  for (const Keyframe& k : sample_path({a, b}, 4)) {
    EXPECT_EQ(k.time, 0.0);
    EXPECT_EQ(k.proper_time, 0.0);
  }
}

// Speeding up from rest to 0.9 with the rapidity linear in time, eta = a t: gamma = cosh(a t),
// so tau = integral of dt / cosh(a t) = (2 / a) atan(tanh(a t / 2)).
TEST(SamplePath, ProperTimeOfAnAcceleration) {
  Keyframe a, b;
  b.velocity = {0.0, 0.0, -0.9};
  b.time = 10.0;
  const double rate = std::atanh(0.9) / 10.0;
  const auto out = sample_path({a, b}, 11, true);
  for (const Keyframe& k : out) {
    const double want = 2.0 / rate * std::atan(std::tanh(rate * k.time / 2.0));
    EXPECT_NEAR(k.proper_time, want, 1e-9) << "t = " << k.time;
  }
  EXPECT_LT(out.back().proper_time, 10.0);
  // Spaced evenly in proper time: equal steps of tau, the ends at the keyframes.
  const auto even = sample_path({a, b}, 11, true, PathSpacing::proper_time);
  const double total = even.back().proper_time;
  EXPECT_NEAR(total, out.back().proper_time, 1e-12);
  EXPECT_EQ(even.back().time, 10.0);
  for (std::size_t k = 0; k < even.size(); ++k) {
    EXPECT_NEAR(even[k].proper_time, total * static_cast<double>(k) / 10.0, 1e-6) << k;
    // The world time of that proper time, from the closed form's inverse.
    const double t = 2.0 / rate * std::atanh(std::tan(rate * even[k].proper_time / 2.0));
    EXPECT_NEAR(even[k].time, t, 1e-4) << k;
  }
  // Later frames run slower in tau: the world-time steps grow.
  EXPECT_GT(even[10].time - even[9].time, even[1].time - even[0].time);
}

}  // namespace
}  // namespace terrell::api
