// GL-free tests of the output projections and the star field (renderer/physics).
#include <cmath>

#include <gtest/gtest.h>

#include "renderer/physics/projection.h"
#include "renderer/physics/relativity.h"
#include "renderer/physics/star_field.h"

namespace terrell::physics {
namespace {

constexpr double kPi = 3.14159265358979323846;

SkyView tilted(Projection p, int w, int h, double fov) {
  SkyView v;
  v.projection = p;
  v.width = w;
  v.height = h;
  v.fov_y = fov;
  v.orientation = glm::normalize(glm::angleAxis(0.7, glm::normalize(glm::dvec3(0.3, 1.0, -0.2))));
  return v;
}

TEST(Projection, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(*parse_projection("equirect"), Projection::equirect);
  EXPECT_EQ(*parse_projection("fisheye"), Projection::fisheye);
  EXPECT_EQ(*parse_projection("perspective"), Projection::perspective);
  auto bad = parse_projection("cylindrical");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().field, "image.projection");
}

TEST(Projection, PixelDirectionRoundTripsForEveryProjection) {
  for (Projection p : {Projection::perspective, Projection::equirect, Projection::fisheye}) {
    const SkyView v =
        tilted(p, p == Projection::equirect ? 640 : 400, 320, p == Projection::fisheye ? kPi : 1.2);
    for (double x = 3.5; x < v.width; x += 37.0) {
      for (double y = 2.5; y < v.height; y += 29.0) {
        auto d = sky_pixel_to_direction(v, {x, y});
        if (!d) {
          EXPECT_EQ(p, Projection::fisheye) << "only the fisheye has pixels outside its disc";
          continue;
        }
        EXPECT_NEAR(glm::length(*d), 1.0, 1e-12);
        auto px = sky_direction_to_pixel(v, *d);
        ASSERT_TRUE(px) << to_string(p);
        EXPECT_NEAR(px->x, x, 1e-8) << to_string(p);
        EXPECT_NEAR(px->y, y, 1e-8) << to_string(p);
      }
    }
  }
}

TEST(Projection, EquirectCoversTheWholeSkyAroundTheCamera) {
  SkyView v;
  v.projection = Projection::equirect;
  v.width = 800;
  v.height = 400;
  // Centre: the camera's forward (-Z); a quarter to the right: +X; top row: +Y.
  auto centre = *sky_pixel_to_direction(v, {400.0, 200.0});
  EXPECT_NEAR(glm::distance(centre, glm::dvec3(0, 0, -1)), 0.0, 1e-12);
  auto right = *sky_pixel_to_direction(v, {600.0, 200.0});
  EXPECT_NEAR(glm::distance(right, glm::dvec3(1, 0, 0)), 0.0, 1e-12);
  auto top = *sky_pixel_to_direction(v, {400.0, 0.0});
  EXPECT_NEAR(glm::distance(top, glm::dvec3(0, 1, 0)), 0.0, 1e-12);
  auto edge = *sky_pixel_to_direction(v, {0.0, 200.0});
  EXPECT_NEAR(glm::distance(edge, glm::dvec3(0, 0, 1)), 0.0, 1e-12);
  // Pixels per radian: one pixel along the equator is 2 pi / width.
  EXPECT_NEAR(sky_pixels_per_radian(v), 800.0 / (2.0 * kPi), 1e-12);
  const double step = angle_between(*sky_pixel_to_direction(v, {400.0, 200.0}),
                                    *sky_pixel_to_direction(v, {401.0, 200.0}));
  EXPECT_NEAR(step, 2.0 * kPi / 800.0, 1e-12);
}

TEST(Projection, FisheyeIsEquidistant) {
  SkyView v;
  v.projection = Projection::fisheye;
  v.width = v.height = 500;
  v.fov_y = kPi;  // a hemisphere across the height
  for (double r : {0.0, 50.0, 125.0, 249.0}) {
    auto d = *sky_pixel_to_direction(v, {250.0 + r, 250.0});
    const double expected = r / 250.0 * (kPi / 2.0);
    EXPECT_NEAR(angle_between(d, glm::dvec3(0, 0, -1)), expected, 1e-12) << r;
  }
  // Outside pi from the axis there is no sky (the corners of a full-sphere fisheye).
  v.fov_y = 2.0 * kPi;
  EXPECT_FALSE(sky_pixel_to_direction(v, {0.0, 0.0}));
  EXPECT_TRUE(sky_pixel_to_direction(v, {250.0, 1.0}));
}

TEST(StarField, IsDeterministicUniformAndPhysical) {
  const StarField a = make_star_field(20000, 7), b = make_star_field(20000, 7);
  ASSERT_EQ(a.directions.size(), 20000u);
  EXPECT_EQ(a.directions, b.directions);
  EXPECT_EQ(a.flux, b.flux);
  EXPECT_NE(make_star_field(10, 8).directions, make_star_field(10, 7).directions);
  glm::dvec3 mean(0.0);
  int up = 0;
  for (std::size_t i = 0; i < a.directions.size(); ++i) {
    EXPECT_NEAR(glm::length(a.directions[i]), 1.0, 1e-6);
    mean += glm::dvec3(a.directions[i]);
    up += a.directions[i].y > 0.5f ? 1 : 0;
    const glm::dvec3 f(a.flux[i]);
    const double y = 0.2126 * f.r + 0.7152 * f.g + 0.0722 * f.b;
    EXPECT_GE(y, 0.99);
    EXPECT_LE(y, 1000.0 * 1.01);
  }
  // Uniform on the sphere: the mean is near 0 (sd of each component ~ 1/sqrt(3 n)), and a cap
  // y > 0.5 holds a quarter of the stars.
  EXPECT_LT(glm::length(mean / 20000.0), 0.02);
  EXPECT_NEAR(up / 20000.0, 0.25, 0.015);
}

TEST(StarField, HotStarsAreBluerThanCoolOnes) {
  const glm::dvec3 cool = blackbody_rgb(3000.0), hot = blackbody_rgb(12000.0);
  EXPECT_GT(cool.r / cool.b, 1.5);
  EXPECT_LT(hot.r / hot.b, 1.0);
  const glm::dvec3 sun = blackbody_rgb(6500.0);  // near D65: close to grey
  EXPECT_NEAR(sun.r / sun.g, 1.0, 0.1);
  EXPECT_NEAR(sun.b / sun.g, 1.0, 0.1);
}

}  // namespace
}  // namespace terrell::physics
