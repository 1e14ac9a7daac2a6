// GL-free tests of midpoint subdivision (renderer/scene/subdivide.h).
#include <gtest/gtest.h>

#include "renderer/scene/subdivide.h"

namespace terrell::scene {
namespace {

Mesh two_triangles() {
  Primitive p;
  p.positions = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  p.normals.assign(4, glm::vec3(0, 0, 1));
  p.texcoords0 = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  p.indices = {0, 1, 2, 0, 2, 3};
  p.material = 3;
  Primitive lines;
  lines.mode = PrimitiveMode::lines;
  lines.positions = {{0, 0, 0}, {1, 1, 1}};
  Mesh m;
  m.primitives = {p, lines};
  return m;
}

float area(const Primitive& p) {
  float a = 0.0f;
  for (std::size_t i = 0; i + 2 < p.positions.size(); i += 3) {
    a += 0.5f * glm::length(glm::cross(p.positions[i + 1] - p.positions[i],
                                       p.positions[i + 2] - p.positions[i]));
  }
  return a;
}

TEST(Subdivide, SplitsEveryTriangleIntoFourPerLevel) {
  for (int levels : {0, 1, 3}) {
    auto out = subdivide_meshes({two_triangles()}, levels);
    ASSERT_TRUE(out) << out.error().message;
    const Primitive& p = (*out)[0].primitives[0];
    const std::size_t triangles = p.indices.empty() ? p.positions.size() / 3 : p.indices.size() / 3;
    EXPECT_EQ(triangles, 2u << (2 * levels));
    EXPECT_EQ(p.material, 3);
    EXPECT_EQ(p.normals.size(), p.positions.size());
    EXPECT_EQ(p.texcoords0.size(), p.positions.size());
    EXPECT_TRUE(p.tangents.empty());
    if (levels > 0) {
      EXPECT_NEAR(area(p), 4.0f, 1e-5f);  // the same surface
      // Attributes follow the position linearly: uv = position / 2 on this square.
      for (std::size_t i = 0; i < p.positions.size(); ++i) {
        EXPECT_NEAR(p.texcoords0[i].x, p.positions[i].x / 2.0f, 1e-6f);
        EXPECT_NEAR(p.texcoords0[i].y, p.positions[i].y / 2.0f, 1e-6f);
        EXPECT_NEAR(glm::length(p.normals[i]), 1.0f, 1e-6f);
      }
    }
    // Non-triangle primitives are copied.
    EXPECT_EQ((*out)[0].primitives[1].positions.size(), 2u);
    EXPECT_EQ((*out)[0].primitives[1].mode, PrimitiveMode::lines);
  }
}

TEST(Subdivide, RefusesTooManyTriangles) {
  auto out = subdivide_meshes({two_triangles()}, 4, 100);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, ErrorCode::limit_exceeded);
  EXPECT_FALSE(subdivide_meshes({two_triangles()}, -1));
}

}  // namespace
}  // namespace terrell::scene
