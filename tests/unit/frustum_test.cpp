// Terrell physics tests: frustum culling (physics/frustum.h). A 90-degree camera at the origin
// looking along -Z keeps boxes in front of it, drops boxes behind it, beyond its sides, past the
// far plane, and keeps a box that straddles the frustum's edge; a model matrix moves a box in
// and out.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "renderer/physics/frustum.h"

namespace terrell::physics {
namespace {

bool outside(const glm::dvec3& centre, double half, const glm::dmat4& model = glm::dmat4(1.0)) {
  const glm::dmat4 proj = glm::perspective(glm::radians(90.0), 1.0, 0.1, 100.0);
  const auto planes = frustum_planes(proj);  // view = identity: world = eye space
  return box_outside_frustum(planes, model, centre - glm::dvec3(half), centre + glm::dvec3(half));
}

TEST(Frustum, KeepsWhatIsSeenAndDropsWhatIsNot) {
  EXPECT_FALSE(outside({0, 0, -5}, 0.5)) << "straight ahead";
  EXPECT_TRUE(outside({0, 0, 5}, 0.5)) << "behind";
  EXPECT_TRUE(outside({8, 0, -5}, 0.5)) << "right of the 45-degree side plane";
  EXPECT_TRUE(outside({0, -8, -5}, 0.5)) << "below";
  EXPECT_TRUE(outside({0, 0, -200}, 0.5)) << "past the far plane";
  EXPECT_FALSE(outside({5.4, 0, -5}, 0.5)) << "straddles the side plane x = -z";
  EXPECT_FALSE(outside({0, 0, 0}, 0.5)) << "contains the eye";
  // A box behind the camera moved in front of it by its model matrix.
  const glm::dmat4 forward = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, -10));
  EXPECT_FALSE(outside({0, 0, 5}, 0.5, forward));
  // Rotated 180 degrees about +Y: the box ahead ends up behind.
  const glm::dmat4 turn = glm::rotate(glm::dmat4(1.0), glm::radians(180.0), glm::dvec3(0, 1, 0));
  EXPECT_TRUE(outside({0, 0, -5}, 0.5, turn));
}

TEST(Frustum, PlanesOfAViewMatrixAreInWorldSpace) {
  // The camera at (10, 0, 0) looking along +X: a box at (15, 0, 0) is seen, one at origin not.
  const glm::dmat4 view =
      glm::lookAt(glm::dvec3(10, 0, 0), glm::dvec3(20, 0, 0), glm::dvec3(0, 1, 0));
  const glm::dmat4 proj = glm::perspective(glm::radians(90.0), 1.0, 0.1, 100.0);
  const auto planes = frustum_planes(proj * view);
  const glm::dvec3 h(0.5);
  EXPECT_FALSE(box_outside_frustum(planes, glm::dmat4(1.0), glm::dvec3(15, 0, 0) - h,
                                   glm::dvec3(15, 0, 0) + h));
  EXPECT_TRUE(box_outside_frustum(planes, glm::dmat4(1.0), -h, h));
}

}  // namespace
}  // namespace terrell::physics
