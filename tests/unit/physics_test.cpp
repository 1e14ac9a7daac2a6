// Terrell physics tests: aberration, Doppler, cube faces, camera and the aberrated sphere.
// Expectations are computed from the formulas in docs/physics.md, and cross-checked
// against its worked numbers.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"
#include "renderer/physics/relativity.h"
#include "renderer/physics/sphere_mesh.h"

namespace terrell::physics {
namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double r) { return r * 180.0 / kPi; }
double rad(double d) { return d * kPi / 180.0; }

glm::dvec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return glm::normalize(glm::dvec3(n(rng), n(rng), n(rng)));
}

TEST(Aberration, WorkedNumbersFromPhysicsMd) {
  EXPECT_NEAR(deg(seen_angle(rad(90), 0.5)), 60.00, 0.005);
  EXPECT_NEAR(deg(seen_angle(rad(90), 0.9)), 25.84, 0.005);
  EXPECT_NEAR(deg(seen_angle(rad(154.16), 0.9)), 90.0, 0.01);
  EXPECT_NEAR(deg(seen_angle(rad(90), 0.99)), 8.11, 0.005);
  for (double b : {0.1, 0.5, 0.9, 0.99}) {
    EXPECT_NEAR(seen_angle(0.0, b), 0.0, 1e-7);
    EXPECT_NEAR(seen_angle(kPi, b), kPi, 1e-7);
  }
}

TEST(Aberration, AngleFormulaMatchesDefinition) {
  for (double b : {0.0, 0.3, 0.9, 0.999}) {
    for (double t = 0.05; t < kPi; t += 0.1) {
      const double expected = (std::cos(t) + b) / (1 + b * std::cos(t));
      EXPECT_NEAR(std::cos(seen_angle(t, b)), expected, 1e-13);
      EXPECT_NEAR(rest_angle(seen_angle(t, b), b), t, 1e-9);
    }
  }
}

TEST(Aberration, VectorFormAgreesWithAngleFormulaAndKeepsAzimuth) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 2000; ++k) {
    const glm::dvec3 b_hat = random_unit(rng);
    const double speed = std::uniform_real_distribution<double>(0.0, 0.995)(rng);
    const glm::dvec3 beta = speed * b_hat;
    const glm::dvec3 n = random_unit(rng);
    const glm::dvec3 seen = aberrate_to_observer(n, beta);
    EXPECT_NEAR(glm::length(seen), 1.0, 1e-14);
    const double theta = std::acos(glm::clamp(glm::dot(n, b_hat), -1.0, 1.0));
    const double cos_expected = (std::cos(theta) + speed) / (1 + speed * std::cos(theta));
    EXPECT_NEAR(glm::dot(seen, b_hat), cos_expected, 1e-12);
    // phi' = phi: n, n' and beta are coplanar, n' on the same side of beta as n.
    EXPECT_NEAR(glm::dot(glm::cross(n, b_hat), seen), 0.0, 1e-12);
    const glm::dvec3 perp_n = n - glm::dot(n, b_hat) * b_hat;
    const glm::dvec3 perp_s = seen - glm::dot(seen, b_hat) * b_hat;
    EXPECT_GE(glm::dot(perp_n, perp_s), 0.0);
  }
}

TEST(Aberration, RoundTripTo1e12) {
  std::mt19937_64 rng(2);
  for (double speed : {0.1, 0.5, 0.9, 0.99, 0.999}) {
    for (int k = 0; k < 1000; ++k) {
      const glm::dvec3 beta = speed * random_unit(rng);
      const glm::dvec3 n = random_unit(rng);
      EXPECT_LT(glm::length(aberrate_to_rest(aberrate_to_observer(n, beta), beta) - n), 1e-12);
      EXPECT_LT(glm::length(aberrate_to_observer(aberrate_to_rest(n, beta), beta) - n), 1e-12);
    }
  }
}

TEST(Aberration, IdentityAsBetaGoesToZero) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 200; ++k) {
    const glm::dvec3 n = random_unit(rng), b = random_unit(rng);
    EXPECT_EQ(aberrate_to_observer(n, glm::dvec3(0.0)), n);
    // First order: the shift is beta * sin(theta).
    const double eps = 1e-8;
    const double shift = angle_between(aberrate_to_observer(n, eps * b), n);
    const double sin_theta = glm::length(glm::cross(n, b));
    EXPECT_NEAR(shift, eps * sin_theta, 1e-12);
  }
}

TEST(Aberration, CrowdsTowardMotion) {
  const glm::dvec3 beta(0.0, 0.0, -0.9);
  const glm::dvec3 side(1.0, 0.0, 0.0);  // rest theta = 90 degrees
  EXPECT_NEAR(deg(angle_between(aberrate_to_observer(side, beta), glm::normalize(beta))), 25.84,
              0.005);
  EXPECT_EQ(aberrate_to_observer(glm::dvec3(0, 0, -1), beta), glm::dvec3(0, 0, -1));
}

// Aberration is conformal on the sky: a circle of directions (a plane section of the unit
// sphere) maps to a circle, so the images of its points stay coplanar.
TEST(Aberration, CirclesStayCircles) {
  std::mt19937_64 rng(4);
  for (double speed : {0.5, 0.9, 0.99}) {
    for (int k = 0; k < 50; ++k) {
      const glm::dvec3 beta = speed * random_unit(rng);
      const glm::dvec3 axis = random_unit(rng);
      const double alpha = std::uniform_real_distribution<double>(0.01, 1.2)(rng);
      const glm::dvec3 e1 = glm::normalize(glm::cross(axis, glm::dvec3(0.3, 0.5, 0.7)));
      const glm::dvec3 e2 = glm::cross(axis, e1);
      std::vector<glm::dvec3> pts;
      for (int i = 0; i < 24; ++i) {
        const double phi = 2 * kPi * i / 24;
        const glm::dvec3 d =
            std::cos(alpha) * axis + std::sin(alpha) * (std::cos(phi) * e1 + std::sin(phi) * e2);
        pts.push_back(aberrate_to_observer(d, beta));
      }
      const glm::dvec3 normal = glm::normalize(glm::cross(pts[8] - pts[0], pts[16] - pts[0]));
      for (const auto& p : pts) EXPECT_NEAR(glm::dot(p - pts[0], normal), 0.0, 1e-10);
    }
  }
}

TEST(Doppler, WorkedNumbersAndBothForms) {
  EXPECT_NEAR(doppler_from_rest(glm::dvec3(0, 0, 1), glm::dvec3(0, 0, 0.5)), 1.732, 5e-4);
  EXPECT_NEAR(doppler_from_rest(glm::dvec3(0, 0, 1), glm::dvec3(0, 0, 0.9)), 4.359, 5e-4);
  EXPECT_NEAR(doppler_from_rest(glm::dvec3(0, 0, -1), glm::dvec3(0, 0, 0.9)), 1 / 4.359, 5e-5);
  for (double b : {0.3, 0.9, 0.99}) {
    EXPECT_NEAR(doppler_from_rest(glm::dvec3(1, 0, 0), glm::dvec3(0, 0, b)) / 1, lorentz_gamma(b),
                1e-12);  // rest theta 90: D = gamma
    EXPECT_NEAR(doppler_from_seen(glm::dvec3(1, 0, 0), glm::dvec3(0, 0, b)), 1.0 / lorentz_gamma(b),
                1e-12);  // seen theta' 90: D = 1/gamma
    EXPECT_NEAR(std::pow(doppler_from_rest(glm::dvec3(0, 0, 1), glm::dvec3(0, 0, b)), 2),
                (1 + b) / (1 - b), 1e-9);
  }
  std::mt19937_64 rng(5);
  for (int k = 0; k < 500; ++k) {
    const glm::dvec3 beta = 0.95 * random_unit(rng);
    const glm::dvec3 n = random_unit(rng);
    EXPECT_NEAR(doppler_from_rest(n, beta), doppler_from_seen(aberrate_to_observer(n, beta), beta),
                1e-10);
  }
}

TEST(Velocity, Validation) {
  EXPECT_TRUE(validate_velocity(glm::dvec3(0.0)));
  EXPECT_TRUE(validate_velocity(glm::dvec3(0.0, 0.0, -0.99)));
  EXPECT_FALSE(validate_velocity(glm::dvec3(1.0, 0.0, 0.0)));
  EXPECT_FALSE(validate_velocity(glm::dvec3(0.6, 0.6, 0.6)));
  const auto nan = validate_velocity(glm::dvec3(std::nan(""), 0.0, 0.0), "observer.velocity");
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().field, "observer.velocity");
  EXPECT_EQ(nan.error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(validate_velocity(glm::dvec3(INFINITY, 0.0, 0.0)));
}

TEST(Cube, FacesAreRightHandedCamerasAndRoundTrip) {
  for (int f = 0; f < kFaceCount; ++f) {
    const FaceBasis& b = face_basis(f);
    EXPECT_EQ(glm::cross(b.right, b.up), -b.forward) << face_name(f);
    const glm::dmat4 view = face_view_matrix(f, glm::dvec3(1, 2, 3));
    const glm::dvec4 ahead = view * glm::dvec4(glm::dvec3(1, 2, 3) + b.forward, 1.0);
    EXPECT_NEAR(ahead.z, -1.0, 1e-12);
    EXPECT_NEAR(ahead.x, 0.0, 1e-12);
  }
  std::mt19937_64 rng(6);
  for (int k = 0; k < 1000; ++k) {
    const glm::dvec3 d = random_unit(rng);
    const FaceCoord c = direction_to_face(d);
    EXPECT_GE(c.u, 0.0);
    EXPECT_LE(c.u, 1.0);
    EXPECT_LT(glm::length(face_direction(c.face, c.u, c.v) - d), 1e-12);
  }
}

TEST(Cube, MatchesOpenGLCubeMapTable) {
  // GL 4.5 table 8.19: +X: s = -rz / |rx|, t = -ry / |rx| (s, t in [-1, 1] here).
  const glm::dvec3 d = glm::normalize(glm::dvec3(1.0, 0.2, -0.4));
  const FaceCoord c = direction_to_face(d);
  EXPECT_EQ(c.face, kPosX);
  EXPECT_NEAR(2 * c.u - 1, 0.4, 1e-12);
  EXPECT_NEAR(2 * c.v - 1, -0.2, 1e-12);
  const FaceCoord y = direction_to_face(glm::normalize(glm::dvec3(0.3, -1.0, 0.5)));
  EXPECT_EQ(y.face, kNegY);  // -Y: s = rx, t = -rz
  EXPECT_NEAR(2 * y.u - 1, 0.3, 1e-12);
  EXPECT_NEAR(2 * y.v - 1, -0.5, 1e-12);
}

TEST(Camera, ProjectionRoundTripAndConventions) {
  PerspectiveView view;
  view.width = 640;
  view.height = 480;
  view.fov_y = rad(60);
  view.orientation = glm::angleAxis(0.7, glm::normalize(glm::dvec3(0.2, 1, 0.1)));
  for (double x : {0.5, 100.0, 320.0, 639.5}) {
    for (double y : {0.5, 240.0, 479.5}) {
      const auto p = project_to_pixel(view, pixel_to_direction(view, {x, y}));
      ASSERT_TRUE(p);
      EXPECT_NEAR(p->x, x, 1e-9);
      EXPECT_NEAR(p->y, y, 1e-9);
    }
  }
  PerspectiveView plain;
  const auto centre = project_to_pixel(plain, glm::dvec3(0, 0, -1));
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x, 256.0, 1e-12);
  const auto top = project_to_pixel(plain, glm::normalize(glm::dvec3(0, 1, -1)));
  EXPECT_NEAR(top->y, 0.0, 1e-9);  // +Y up is the top row with a 90 degree fov
  EXPECT_FALSE(project_to_pixel(plain, glm::dvec3(0, 0, 1)));
}

TEST(Camera, LookAt) {
  const auto q = look_at_orientation({1, 2, 3}, {1, 2, -7}, {0, 1, 0});
  ASSERT_TRUE(q);
  EXPECT_LT(glm::length(*q * glm::dvec3(0, 0, -1) - glm::dvec3(0, 0, -1)), 1e-12);
  const auto side = look_at_orientation({0, 0, 0}, {5, 0, 0}, {0, 1, 0});
  ASSERT_TRUE(side);
  EXPECT_LT(glm::length(*side * glm::dvec3(0, 0, -1) - glm::dvec3(1, 0, 0)), 1e-12);
  EXPECT_LT(glm::length(*side * glm::dvec3(0, 1, 0) - glm::dvec3(0, 1, 0)), 1e-12);
  EXPECT_FALSE(look_at_orientation({0, 0, 0}, {0, 0, 0}, {0, 1, 0}));
  EXPECT_FALSE(look_at_orientation({0, 0, 0}, {0, 3, 0}, {0, 1, 0}));
  const glm::dvec4 xyzw(0.1, 0.2, 0.3, 0.9);
  const glm::dvec4 back = quat_to_xyzw(quat_from_xyzw(xyzw));
  EXPECT_NEAR(back.w, 0.9 / glm::length(xyzw), 1e-12);
}

TEST(SphereMesh, TextureCoordinatesAreTheInverseMap) {
  for (const glm::dvec3 beta : {glm::dvec3(0.0), glm::dvec3(0, 0, -0.9), glm::dvec3(0.5, 0.3, 0.2),
                                glm::dvec3(0.0, -0.99, 0.0)}) {
    const SphereMesh mesh = build_sphere_mesh(beta, 8);
    for (int f = 0; f < kFaceCount; ++f) {
      const IndexRange& r = mesh.faces[static_cast<std::size_t>(f)];
      EXPECT_EQ(r.count, 8u * 8u * 6u);
      for (std::uint32_t k = r.first; k < r.first + r.count; ++k) {
        const std::uint32_t v = mesh.indices[k];
        // T_mapping^-1 of the vertex, straight from the formula.
        const glm::dvec3 rest = aberrate_to_rest(glm::dvec3(mesh.positions[v]), beta);
        const glm::dvec3 from_tex = face_direction(f, static_cast<double>(mesh.texcoords[v].x),
                                                   static_cast<double>(mesh.texcoords[v].y));
        EXPECT_LT(angle_between(rest, from_tex), 2e-6) << face_name(f);
      }
    }
  }
}

TEST(SphereMesh, FaceMeshesShareEdgesExactly) {
  const int n = 10;
  const SphereMesh mesh = build_sphere_mesh(glm::dvec3(0.3, -0.6, 0.5), n);
  std::set<std::tuple<float, float, float>> unique;
  for (const auto& p : mesh.positions) unique.insert({p.x, p.y, p.z});
  // A cube grid with n cells per edge has 6 n^2 + 2 distinct vertices: any crack would add more.
  EXPECT_EQ(unique.size(), static_cast<std::size_t>(6 * n * n + 2));
  EXPECT_EQ(grid_coordinate(0, n), -1.0);
  EXPECT_EQ(grid_coordinate(n, n), 1.0);
  for (int i = 0; i <= n; ++i) EXPECT_EQ(grid_coordinate(n - i, n), -grid_coordinate(i, n));
}

// With a different cell count per face the mesh must stay closed: every edge (by bitwise
// vertex positions) is shared by exactly two triangles, so no crack can open between faces.
TEST(SphereMesh, MixedFaceResolutionsStayWatertight) {
  const SphereMesh mesh = build_sphere_mesh(glm::dvec3(0.2, -0.7, 0.4), {8, 16, 32, 8, 4, 64});
  using Key = std::tuple<float, float, float>;
  std::map<std::pair<Key, Key>, int> edges;
  auto key = [&](std::uint32_t v) {
    return Key{mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z};
  };
  for (std::size_t k = 0; k < mesh.indices.size(); k += 3) {
    for (int e = 0; e < 3; ++e) {
      Key a = key(mesh.indices[k + static_cast<std::size_t>(e)]);
      Key b = key(mesh.indices[k + static_cast<std::size_t>((e + 1) % 3)]);
      if (b < a) std::swap(a, b);
      ++edges[{a, b}];
    }
  }
  int bad = 0;
  for (const auto& [edge, count] : edges) bad += count != 2 ? 1 : 0;
  EXPECT_EQ(bad, 0) << "of " << edges.size() << " edges";
  EXPECT_EQ(mesh.face_cells[5], 64);
}

TEST(SphereMesh, PlanPutsCellsWhereTheErrorIs) {
  PerspectiveView view;  // looking along -Z
  const auto uniform = plan_face_cells(glm::dvec3(0.0), view, 0.25);
  const auto fast = plan_face_cells(glm::dvec3(0.99, 0, 0), view, 0.25);
  // Looking across fast motion needs finer cells than at rest, and the plan meets its target.
  EXPECT_GT(*std::max_element(fast.begin(), fast.end()),
            *std::max_element(uniform.begin(), uniform.end()));
  const auto e =
      measure_interpolation_error(build_sphere_mesh(glm::dvec3(0.99, 0, 0), fast), view, 4);
  EXPECT_LT(e.max_px, 0.5);
}

TEST(SphereMesh, InterpolationErrorShrinksQuadratically) {
  PerspectiveView view;  // 512^2, 90 degrees, looking along -Z
  const glm::dvec3 beta(0, 0, -0.9);
  const double e16 = measure_interpolation_error(build_sphere_mesh(beta, 16), view).max_px;
  const double e32 = measure_interpolation_error(build_sphere_mesh(beta, 32), view).max_px;
  EXPECT_GT(e16, 0.0);
  EXPECT_NEAR(e16 / e32, 4.0, 1.0);
}

}  // namespace
}  // namespace terrell::physics
