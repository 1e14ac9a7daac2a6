// Terrell physics tests: direction caps (physics/direction_cap.h). Expectations come from the
// formulas point by point: a box's directions are sampled and must lie in its cap; the rest
// cap's rim, mapped one direction at a time by aberrate_to_observer, must lie on the observer
// cap's rim and its inside inside; every pixel whose centre sees into a cap, found by visiting
// every pixel, must be in the cap's rectangle; and, end to end, every pixel whose rest-frame
// ray (aberrate_to_rest of its direction) hits a box must be in the rectangle the renderer
// uses for that box.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <glm/gtc/constants.hpp>

#include "renderer/physics/cube.h"
#include "renderer/physics/direction_cap.h"
#include "renderer/physics/relativity.h"

namespace terrell::physics {
namespace {

constexpr double kPi = glm::pi<double>();

glm::dvec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return glm::normalize(glm::dvec3(n(rng), n(rng), n(rng)));
}

// The unit direction at angle `angle` from `axis`, turned by `turn` about it.
glm::dvec3 at_angle(const glm::dvec3& axis, double angle, double turn) {
  const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 e1 = glm::normalize(glm::cross(axis, helper)), e2 = glm::cross(axis, e1);
  return std::cos(angle) * axis + std::sin(angle) * (std::cos(turn) * e1 + std::sin(turn) * e2);
}

// Slab test: does the ray from eye along dir (unit) meet the box [lo, hi]?
bool ray_hits_box(const glm::dvec3& eye, const glm::dvec3& dir, const glm::dvec3& lo,
                  const glm::dvec3& hi) {
  double t0 = 0.0, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-300) {
      if (eye[a] < lo[a] || eye[a] > hi[a]) return false;
      continue;
    }
    double u = (lo[a] - eye[a]) / dir[a], v = (hi[a] - eye[a]) / dir[a];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 > t1) return false;
  }
  return true;
}

PerspectiveView view_toward(const glm::dvec3& forward, int w, int h, double fov_y_deg) {
  PerspectiveView v;
  v.width = w;
  v.height = h;
  v.fov_y = glm::radians(fov_y_deg);
  const glm::dvec3 up = std::abs(forward.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
  const auto q = look_at_orientation(glm::dvec3(0.0), forward, up);
  v.orientation = *q;
  return v;
}

TEST(DirectionCap, BoxCapHoldsEveryPointOfTheBoxAndTouchesAFarthestCorner) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0), size(0.01, 2.0), unit(0.0, 1.0);
  int caps = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const glm::dvec3 lo(u(rng), u(rng), u(rng));
    const glm::dvec3 hi = lo + glm::dvec3(size(rng), size(rng), size(rng));
    const glm::dvec3 eye(u(rng), u(rng), u(rng));
    const auto cap = box_direction_cap(eye, lo, hi);
    const bool inside =
        glm::all(glm::lessThanEqual(lo, eye)) && glm::all(glm::lessThanEqual(eye, hi));
    if (inside) {
      EXPECT_FALSE(cap) << "an eye inside the box sees it all around";
      continue;
    }
    if (!cap) continue;  // corners beyond 90 degrees of the centre's direction
    ++caps;
    EXPECT_LT(cap->radius, 0.5 * kPi);
    double farthest = 0.0;
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 c((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
      farthest = std::max(farthest, angle_between(cap->axis, glm::normalize(c - eye)));
    }
    EXPECT_NEAR(farthest, cap->radius, 1e-12) << "the rim passes through a farthest corner";
    for (int s = 0; s < 300; ++s) {
      const glm::dvec3 p = lo + glm::dvec3(unit(rng), unit(rng), unit(rng)) * (hi - lo);
      EXPECT_TRUE(cap_contains(*cap, glm::normalize(p - eye))) << "trial " << trial;
    }
  }
  EXPECT_GT(caps, 100) << "most random boxes seen from outside have a cap";
}

TEST(DirectionCap, NoCapWhenTheBoxSurroundsOrFlanksTheEye) {
  EXPECT_FALSE(box_direction_cap({0, 0, 0}, {-1, -1, -1}, {1, 1, 1})) << "inside";
  EXPECT_FALSE(box_direction_cap({1, 0, 0}, {-1, -1, -1}, {1, 1, 1})) << "on a face";
  // Beside a long thin slab: its far ends are more than 90 degrees from its centre's direction
  // (centre (2, 0.1, 0); corner (0.1, -9.9, 1): dot product 0.2 - 0.99 < 0).
  EXPECT_FALSE(box_direction_cap({0, 0, 0}, {0.1, -9.9, -1}, {3.9, 10.1, 1}));
  // Far from a small box: a small cap toward it.
  const auto far = box_direction_cap({0, 0, 10}, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  ASSERT_TRUE(far);
  EXPECT_NEAR(glm::dot(far->axis, glm::dvec3(0, 0, -1)), 1.0, 1e-12);
  // The farthest corners in angle are the near ones, (+-0.5, +-0.5, 0.5): atan(0.5 sqrt 2 / 9.5).
  EXPECT_NEAR(far->radius, std::atan(0.5 * std::sqrt(2.0) / 9.5), 1e-12);
}

TEST(DirectionCap, AtRestTheCapIsUnchangedAndACapAboutTheMotionShrinksBySeenAngle) {
  const DirectionCap rest{glm::normalize(glm::dvec3(1, 2, -3)), 0.4};
  const DirectionCap same = aberrate_cap_to_observer(rest, glm::dvec3(0.0));
  EXPECT_NEAR(angle_between(same.axis, rest.axis), 0.0, 1e-12);
  EXPECT_EQ(same.radius, rest.radius);
  // A cap centred on the motion stays centred on it: radius 60 degrees at beta 0.9 is seen at
  // acos((cos 60 + 0.9) / (1 + 0.9 cos 60)) = acos(1.4 / 1.45), about 15.1 degrees.
  const glm::dvec3 beta(0, 0, -0.9);
  const DirectionCap ahead = aberrate_cap_to_observer({glm::dvec3(0, 0, -1), kPi / 3.0}, beta);
  EXPECT_NEAR(angle_between(ahead.axis, glm::dvec3(0, 0, -1)), 0.0, 1e-12);
  EXPECT_NEAR(ahead.radius, std::acos(1.4 / 1.45), 1e-12);
  // Centred against the motion it grows: its rim is 120 degrees from the motion at rest, seen
  // at acos((cos 120 + 0.9) / (1 + 0.9 cos 120)) = acos(0.4 / 0.55), about 43.3 degrees.
  const DirectionCap behind = aberrate_cap_to_observer({glm::dvec3(0, 0, 1), kPi / 3.0}, beta);
  EXPECT_NEAR(angle_between(behind.axis, glm::dvec3(0, 0, 1)), 0.0, 1e-12);
  EXPECT_NEAR(behind.radius, kPi - std::acos(0.4 / 0.55), 1e-12);
}

TEST(DirectionCap, AberratedCapIsTheImageOfTheRestCapPointByPoint) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> radius(0.001, 1.5), turn(0.0, 2.0 * kPi), unit(0.0, 1.0);
  for (double speed : {0.1, 0.5, 0.9, 0.99, 0.999}) {
    for (int trial = 0; trial < 60; ++trial) {
      const DirectionCap rest{random_unit(rng), radius(rng)};
      const glm::dvec3 beta = speed * random_unit(rng);
      const DirectionCap seen = aberrate_cap_to_observer(rest, beta);
      for (int k = 0; k < 64; ++k) {
        const double phi = turn(rng);
        // The rim maps onto the rim.
        const glm::dvec3 rim = aberrate_to_observer(at_angle(rest.axis, rest.radius, phi), beta);
        EXPECT_NEAR(angle_between(seen.axis, rim), seen.radius, 1e-7)
            << "speed " << speed << " trial " << trial;
        // The inside maps inside, the outside outside.
        const glm::dvec3 in =
            aberrate_to_observer(at_angle(rest.axis, rest.radius * unit(rng), phi), beta);
        EXPECT_TRUE(cap_contains(seen, in));
        const double beyond = rest.radius + 0.05 + 0.5 * unit(rng);
        if (beyond < kPi - 0.05) {
          const glm::dvec3 out = aberrate_to_observer(at_angle(rest.axis, beyond, phi), beta);
          EXPECT_GT(angle_between(seen.axis, out), seen.radius);
        }
      }
    }
  }
}

// The bounding rectangle of the pixels whose centre's direction is in the cap, visiting every
// pixel (on_pixel(x, y) is called for each one in it).
template <class Fn>
PixelRect pixels_in_cap(const PerspectiveView& view, const DirectionCap& cap, Fn&& on_pixel) {
  PixelRect r{view.width, view.height, 0, 0};
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < view.width; ++x) {
      if (!cap_contains(cap, pixel_to_direction(view, {x + 0.5, y + 0.5}))) continue;
      on_pixel(x, y);
      r = {std::min(r.x0, x), std::min(r.y0, y), std::max(r.x1, x + 1), std::max(r.y1, y + 1)};
    }
  }
  return r;
}
PixelRect pixels_in_cap(const PerspectiveView& view, const DirectionCap& cap) {
  return pixels_in_cap(view, cap, [](int, int) {});
}

TEST(DirectionCap, PixelRectHoldsEveryPixelThatSeesIntoTheCapAndLittleMore) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> radius(0.002, 0.9), off(0.0, 0.8), turn(0.0, 2.0 * kPi);
  int bounded = 0, in_view = 0, tight = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const glm::dvec3 forward = random_unit(rng);
    const PerspectiveView view = view_toward(forward, 96, 64, 70.0);
    const DirectionCap cap{at_angle(forward, off(rng), turn(rng)), radius(rng)};
    const auto rect = cap_pixel_rect(view, cap, 1.0);
    // Every pixel that sees into the cap must be in the rectangle.
    const PixelRect seen = pixels_in_cap(view, cap, [&](int x, int y) {
      if (rect) {
        EXPECT_TRUE(x >= rect->x0 && x < rect->x1 && y >= rect->y0 && y < rect->y1)
            << "trial " << trial << ": pixel " << x << "," << y << " sees into the cap";
      }
    });
    if (!rect) {
      // Only a cap reaching the camera's plane has no rectangle.
      const glm::dvec3 local = glm::conjugate(view.orientation) * cap.axis;
      EXPECT_GT(std::asin(std::clamp(local.z, -1.0, 1.0)) + cap.radius, -1e-9) << trial;
      continue;
    }
    ++bounded;
    if (seen.empty()) continue;  // no pixel sees into it (it may be just off the image)
    ++in_view;
    // Tight: inside the pixels that see into the enclosing 32-gon's circumscribed cap, grown
    // by the margin and a pixel of rounding.
    const DirectionCap outer{cap.axis, std::atan(std::tan(cap.radius) / std::cos(kPi / 32))};
    const PixelRect o = pixels_in_cap(view, outer);
    // (Only where that cap is wholly in the image: a rectangle clipped to the image is as wide
    // as the whole cap's picture, wider than the part inside.)
    if (o.x0 == 0 || o.y0 == 0 || o.x1 == view.width || o.y1 == view.height) continue;
    ++tight;
    EXPECT_GE(rect->x0, o.x0 - 2) << trial;
    EXPECT_GE(rect->y0, o.y0 - 2) << trial;
    EXPECT_LE(rect->x1, o.x1 + 2) << trial;
    EXPECT_LE(rect->y1, o.y1 + 2) << trial;
  }
  EXPECT_GT(bounded, 50);
  EXPECT_GT(in_view, 30);
  EXPECT_GT(tight, 10);
}

TEST(DirectionCap, PixelRectOfCapsBehindBesideAndAcrossTheCamera) {
  const PerspectiveView view = view_toward({0, 0, -1}, 100, 100, 90.0);
  const auto behind = cap_pixel_rect(view, {glm::dvec3(0, 0, 1), 0.3});
  ASSERT_TRUE(behind);
  EXPECT_TRUE(behind->empty());
  const auto beside = cap_pixel_rect(view, {glm::normalize(glm::dvec3(3, 0, -1)), 0.1});
  ASSERT_TRUE(beside);
  EXPECT_TRUE(beside->empty()) << "wholly right of the 45-degree edge";
  EXPECT_TRUE(cap_pixel_rect(view, {glm::dvec3(1, 0, 0), 0.3})->empty()) << "wholly right";
  // 60 degrees up, 0.6 rad wide: into the image past its top edge, and out past 90 degrees.
  const glm::dvec3 up60(0.0, std::sin(kPi / 3.0), -std::cos(kPi / 3.0));
  EXPECT_FALSE(cap_pixel_rect(view, {up60, 0.6})) << "across the camera's plane";
  EXPECT_FALSE(cap_pixel_rect(view, {glm::dvec3(0, 0, -1), 1.6})) << "more than a hemisphere";
  // Straight ahead, 10 degrees: tan(10 deg) of the half-width 50 px each side of the centre.
  const auto ahead = cap_pixel_rect(view, {glm::dvec3(0, 0, -1), glm::radians(10.0)}, 0.0);
  ASSERT_TRUE(ahead);
  const double half = 50.0 * std::tan(glm::radians(10.0));
  // Around it, no farther out than the enclosing 32-gon's corners.
  const double corner = half / std::cos(kPi / 32);
  EXPECT_LE(ahead->x0, static_cast<int>(std::floor(50.0 - half)));
  EXPECT_GE(ahead->x0, static_cast<int>(std::floor(50.0 - corner)));
  EXPECT_GE(ahead->x1, static_cast<int>(std::ceil(50.0 + half)));
  EXPECT_LE(ahead->x1, static_cast<int>(std::ceil(50.0 + corner)));
  EXPECT_EQ(ahead->x1 - ahead->x0, ahead->y1 - ahead->y0);
}

TEST(DirectionCap, AngleToAFaceRectangleIsTheLeastAngleToItsDirections) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), width(0.01, 1.0);
  constexpr int kGrid = 120;
  for (int trial = 0; trial < 120; ++trial) {
    const int face = trial % kFaceCount;
    const double s0 = std::min(u(rng), 0.98), t0 = std::min(u(rng), 0.98);
    const double s1 = std::min(1.0, s0 + width(rng)), t1 = std::min(1.0, t0 + width(rng));
    // Half the directions near the face, half anywhere.
    const glm::dvec3 dir =
        trial % 2 ? random_unit(rng)
                  : glm::normalize(face_direction_st(face, 1.5 * u(rng), 1.5 * u(rng)) +
                                   0.3 * random_unit(rng));
    double brute = kPi, spacing = 0.0;
    for (int j = 0; j <= kGrid; ++j) {
      for (int i = 0; i <= kGrid; ++i) {
        const glm::dvec3 p =
            face_direction_st(face, s0 + (s1 - s0) * i / kGrid, t0 + (t1 - t0) * j / kGrid);
        brute = std::min(brute, angle_between(dir, p));
      }
    }
    // Samples are at most this far apart (face-plane spacing bounds the angle).
    spacing = std::hypot((s1 - s0) / kGrid, (t1 - t0) / kGrid);
    const double exact = angle_to_face_rect(dir, face, s0, s1, t0, t1);
    EXPECT_LE(exact, brute + 1e-12) << "trial " << trial;
    EXPECT_GE(exact, brute - spacing) << "trial " << trial;
  }
  // Through the rectangle: 0; the face's own axis and a far direction.
  EXPECT_EQ(angle_to_face_rect(face_direction_st(kPosZ, 0.2, -0.1), kPosZ, 0.0, 0.5, -0.5, 0.0),
            0.0);
  EXPECT_NEAR(angle_to_face_rect(-face_basis(kPosZ).forward, kPosZ, -1, 1, -1, 1),
              kPi - std::atan(std::sqrt(2.0)), 1e-12)
      << "opposite the face: its corners are nearest";
}

// End to end, as the renderer uses it: box -> rest cap -> observer cap -> pixels.
TEST(DirectionCap, EveryPixelWhoseRestRayHitsTheBoxIsInItsRect) {
  const glm::dvec3 lo(-0.5, -0.5, -0.5), hi(0.5, 0.5, 0.5);
  const glm::dvec3 eye(0.0, 0.45, 1.27);
  const glm::dvec3 toward = glm::normalize(-eye);
  int tried = 0;
  for (double speed : {0.0, 0.5, 0.9, 0.99}) {
    for (const glm::dvec3& motion :
         {toward, -toward, glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(1, 0, -1))}) {
      const glm::dvec3 beta = speed * motion;
      const auto rest = box_direction_cap(eye, lo, hi);
      ASSERT_TRUE(rest);
      const DirectionCap seen = aberrate_cap_to_observer(*rest, beta);
      for (const glm::dvec3& look : {toward, glm::normalize(glm::dvec3(0.6, -0.2, -0.77))}) {
        PerspectiveView view = view_toward(look, 128, 128, 90.0);
        const auto rect = cap_pixel_rect(view, seen, 1.0);
        if (!rect) continue;  // the whole image is looked up: nothing to check
        ++tried;
        long long hits = 0;
        for (int y = 0; y < view.height; ++y) {
          for (int x = 0; x < view.width; ++x) {
            const glm::dvec3 n =
                aberrate_to_rest(pixel_to_direction(view, {x + 0.5, y + 0.5}), beta);
            if (!ray_hits_box(eye, n, lo, hi)) continue;
            ++hits;
            EXPECT_TRUE(x >= rect->x0 && x < rect->x1 && y >= rect->y0 && y < rect->y1)
                << "speed " << speed << ": pixel " << x << "," << y << " sees the box";
          }
        }
        if (speed >= 0.9 && glm::dot(motion, toward) > 0.99 && glm::dot(look, toward) > 0.99) {
          // Flying at the box it is seen small: the rectangle is a small part of the image.
          EXPECT_GT(hits, 0);
          EXPECT_LT(rect->area(), view.width * view.height / 4) << "speed " << speed;
        }
      }
    }
  }
  EXPECT_GT(tried, 16);
}

}  // namespace
}  // namespace terrell::physics
