// Terrell unit tests: the built-in box room (renderer/scene/box_room.h). GL-free; checks the
// geometry (bounds, winding, normals, subdivision), materials, textures, lights and camera.
#include "renderer/scene/box_room.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <glm/glm.hpp>

namespace terrell::scene {
namespace {

const glm::vec3 kRoomMin(kBoxRoomMinX, kBoxRoomMinY, kBoxRoomMinZ);
const glm::vec3 kRoomMax(kBoxRoomMaxX, kBoxRoomMaxY, kBoxRoomMaxZ);

bool is_wall(const Mesh& m) { return m.name.rfind("wall-", 0) == 0; }
bool is_box(const Mesh& m) { return m.name.rfind("box-", 0) == 0; }

// Shared across the tests: make_box_room() is deterministic, building it once is enough.
const Scene& room() {
  static const Scene scene = make_box_room();
  return scene;
}

Bounds bounds_of(const Primitive& p) {
  Bounds b;
  for (const glm::vec3& v : p.positions) b.extend(v);
  return b;
}

glm::vec3 quat_rotate(const glm::vec4& q, const glm::vec3& v) {
  const glm::vec3 u(q.x, q.y, q.z);
  return v + 2.0f * glm::cross(u, glm::cross(u, v) + q.w * v);
}

TEST(BoxRoom, NameAndCounts) {
  const Scene& s = room();
  EXPECT_EQ(s.name, "box-room");
  int walls = 0, boxes = 0;
  for (const Mesh& m : s.meshes) {
    walls += is_wall(m) ? 1 : 0;
    boxes += is_box(m) ? 1 : 0;
    EXPECT_TRUE(is_wall(m) || is_box(m)) << m.name;
  }
  EXPECT_EQ(walls, 6);
  EXPECT_GE(boxes, 4);
  EXPECT_LE(boxes, 6);
  ASSERT_EQ(s.instances.size(), s.meshes.size());
  for (const Instance& inst : s.instances) {
    ASSERT_GE(inst.mesh, 0);
    ASSERT_LT(static_cast<std::size_t>(inst.mesh), s.meshes.size());
    EXPECT_EQ(inst.world, glm::mat4(1.0f));
  }
}

TEST(BoxRoom, BoundsEqualTheRoom) {
  const Scene& s = room();
  ASSERT_FALSE(s.bounds.empty);
  EXPECT_EQ(s.bounds.min, kRoomMin);
  EXPECT_EQ(s.bounds.max, kRoomMax);
  // And they match the data.
  Bounds b;
  for (const Instance& inst : s.instances) {
    for (const Primitive& p : s.meshes[static_cast<std::size_t>(inst.mesh)].primitives) {
      for (const glm::vec3& v : p.positions) b.extend(glm::vec3(inst.world * glm::vec4(v, 1.0f)));
    }
  }
  EXPECT_EQ(b.min, s.bounds.min);
  EXPECT_EQ(b.max, s.bounds.max);
}

TEST(BoxRoom, StatsMatchTheData) {
  const Scene& s = room();
  std::size_t primitives = 0, vertices = 0, triangles = 0;
  for (const Mesh& m : s.meshes) {
    primitives += m.primitives.size();
    for (const Primitive& p : m.primitives) {
      vertices += p.positions.size();
      triangles += p.indices.size() / 3;
    }
  }
  EXPECT_EQ(s.stats.meshes, s.meshes.size());
  EXPECT_EQ(s.stats.primitives, primitives);
  EXPECT_EQ(s.stats.vertices, vertices);
  EXPECT_EQ(s.stats.triangles, triangles);  // one instance per mesh
  EXPECT_EQ(s.stats.materials, s.materials.size());
  EXPECT_EQ(s.stats.textures, s.textures.size());
}

TEST(BoxRoom, ObserverCamera) {
  const Scene& s = room();
  ASSERT_FALSE(s.cameras.empty());
  const Camera& c = s.cameras[0];
  EXPECT_TRUE(c.perspective);
  EXPECT_NEAR(c.yfov, 1.5708f, 1e-4f);
  EXPECT_EQ(c.position, glm::vec3(0.0f, 1.6f, 2.5f));
  EXPECT_EQ(c.orientation, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  const glm::vec3 forward = quat_rotate(c.orientation, glm::vec3(0.0f, 0.0f, -1.0f));
  EXPECT_NEAR(forward.z, -1.0f, 1e-6f);
  EXPECT_GT(c.znear, 0.0f);
  EXPECT_TRUE(c.zfar == 0.0f || c.zfar > glm::length(kRoomMax - kRoomMin));
  // Inside the room.
  EXPECT_TRUE(glm::all(glm::greaterThan(c.position, kRoomMin)));
  EXPECT_TRUE(glm::all(glm::lessThan(c.position, kRoomMax)));
}

TEST(BoxRoom, PrimitivesAreConsistent) {
  const Scene& s = room();
  for (const Mesh& m : s.meshes) {
    ASSERT_FALSE(m.primitives.empty()) << m.name;
    for (const Primitive& p : m.primitives) {
      SCOPED_TRACE(m.name);
      EXPECT_EQ(p.mode, PrimitiveMode::triangles);
      ASSERT_FALSE(p.positions.empty());
      EXPECT_EQ(p.normals.size(), p.positions.size());
      EXPECT_EQ(p.texcoords0.size(), p.positions.size());
      EXPECT_TRUE(p.tangents.empty() || p.tangents.size() == p.positions.size());
      EXPECT_TRUE(p.texcoords1.empty() || p.texcoords1.size() == p.positions.size());
      EXPECT_TRUE(p.colors0.empty() || p.colors0.size() == p.positions.size());
      ASSERT_FALSE(p.indices.empty());
      EXPECT_EQ(p.indices.size() % 3, 0u);
      for (std::uint32_t i : p.indices) ASSERT_LT(i, p.positions.size());
      for (const glm::vec3& n : p.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
      ASSERT_GE(p.material, 0);
      ASSERT_LT(static_cast<std::size_t>(p.material), s.materials.size());
      for (const glm::vec3& v : p.positions) {
        EXPECT_TRUE(glm::all(glm::greaterThanEqual(v, kRoomMin)));
        EXPECT_TRUE(glm::all(glm::lessThanEqual(v, kRoomMax)));
      }
    }
  }
}

TEST(BoxRoom, WindingAgreesWithNormals) {
  const Scene& s = room();
  for (const Mesh& m : s.meshes) {
    for (const Primitive& p : m.primitives) {
      for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        const std::uint32_t a = p.indices[t], b = p.indices[t + 1], c = p.indices[t + 2];
        const glm::vec3 g =
            glm::cross(p.positions[b] - p.positions[a], p.positions[c] - p.positions[a]);
        ASSERT_GT(glm::length(g), 1e-6f) << m.name << " degenerate triangle " << t / 3;
        for (std::uint32_t i : {a, b, c}) {
          ASSERT_GT(glm::dot(glm::normalize(g), p.normals[i]), 0.999f)
              << m.name << " triangle " << t / 3;
        }
      }
    }
  }
}

TEST(BoxRoom, WallNormalsPointIntoTheRoom) {
  const Scene& s = room();
  const glm::vec3 center = 0.5f * (kRoomMin + kRoomMax);
  std::set<std::string> seen;
  for (const Mesh& m : s.meshes) {
    if (!is_wall(m)) continue;
    seen.insert(m.name);
    for (const Primitive& p : m.primitives) {
      for (std::size_t i = 0; i < p.positions.size(); ++i) {
        ASSERT_GT(glm::dot(p.normals[i], center - p.positions[i]), 0.0f) << m.name;
      }
      // The wall lies on one face of the room box.
      const Bounds b = bounds_of(p);
      const glm::vec3 extent = b.max - b.min;
      int flat = 0;
      for (int k = 0; k < 3; ++k) {
        if (extent[k] == 0.0f) {
          ++flat;
          EXPECT_TRUE(b.min[k] == kRoomMin[k] || b.min[k] == kRoomMax[k]) << m.name;
        }
      }
      EXPECT_EQ(flat, 1) << m.name;
    }
  }
  EXPECT_EQ(seen, (std::set<std::string>{"wall-floor", "wall-ceiling", "wall-left", "wall-right",
                                         "wall-near", "wall-far"}));
}

TEST(BoxRoom, WallsAreSubdividedAndCoverTheRoom) {
  const Scene& s = room();
  double area = 0.0;  // square metres
  for (const Mesh& m : s.meshes) {
    if (!is_wall(m)) continue;
    for (const Primitive& p : m.primitives) {
      EXPECT_GT(p.indices.size() / 3, 2u) << m.name;
      for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        const glm::vec3 a = p.positions[p.indices[t]];
        const glm::vec3 b = p.positions[p.indices[t + 1]];
        const glm::vec3 c = p.positions[p.indices[t + 2]];
        // 1 m cells: no triangle edge longer than a cell diagonal.
        EXPECT_LE(glm::length(b - a), 1.5f);
        EXPECT_LE(glm::length(c - b), 1.5f);
        EXPECT_LE(glm::length(a - c), 1.5f);
        area += 0.5 * static_cast<double>(glm::length(glm::cross(b - a, c - a)));
      }
    }
  }
  const glm::vec3 e = kRoomMax - kRoomMin;
  const double expected = 2.0 * static_cast<double>(e.x * e.y + e.x * e.z + e.y * e.z);
  EXPECT_NEAR(area, expected, 1e-3);
}

TEST(BoxRoom, TextureCoordinatesAreInMetres) {
  // Except on the far wall (normalised over its own texture), UV distances equal distances.
  const Scene& s = room();
  for (const Mesh& m : s.meshes) {
    if (m.name == "wall-far") continue;
    for (const Primitive& p : m.primitives) {
      for (std::size_t t = 0; t + 1 < p.indices.size(); ++t) {
        if (t % 3 == 2) continue;
        const std::uint32_t a = p.indices[t], b = p.indices[t + 1];
        EXPECT_NEAR(glm::length(p.texcoords0[b] - p.texcoords0[a]),
                    glm::length(p.positions[b] - p.positions[a]), 1e-5f)
            << m.name;
      }
    }
  }
}

TEST(BoxRoom, BoxesStandOnTheFloorWithOutwardNormals) {
  const Scene& s = room();
  bool behind_observer = false;
  for (const Mesh& m : s.meshes) {
    if (!is_box(m)) continue;
    for (const Primitive& p : m.primitives) {
      const Bounds b = bounds_of(p);
      const glm::vec3 center = b.center();
      EXPECT_EQ(b.min.y, 0.0f) << m.name;
      EXPECT_TRUE(glm::all(glm::greaterThan(b.max - b.min, glm::vec3(0.0f)))) << m.name;
      for (std::size_t i = 0; i < p.positions.size(); ++i) {
        ASSERT_GT(glm::dot(p.normals[i], p.positions[i] - center), 0.0f) << m.name;
      }
      if (b.min.z > kBoxRoomEyeZ) behind_observer = true;
      const Material& mat = s.materials[static_cast<std::size_t>(p.material)];
      EXPECT_EQ(mat.metallic_factor, 0.0f);
      EXPECT_GE(mat.roughness_factor, 0.6f);
      EXPECT_LE(mat.roughness_factor, 0.8f);
    }
  }
  EXPECT_TRUE(behind_observer);
}

TEST(BoxRoom, MaterialsTexturesAndImages) {
  const Scene& s = room();
  for (const Image& img : s.images) {
    ASSERT_GT(img.width, 0);
    ASSERT_GT(img.height, 0);
    EXPECT_EQ(img.rgba8.size(),
              static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 4u);
  }
  for (const Texture& t : s.textures) {
    ASSERT_GE(t.image, 0);
    ASSERT_LT(static_cast<std::size_t>(t.image), s.images.size());
    ASSERT_GE(t.sampler, 0);
    ASSERT_LT(static_cast<std::size_t>(t.sampler), s.samplers.size());
    EXPECT_EQ(s.samplers[static_cast<std::size_t>(t.sampler)].min_filter, 0x2703);
    EXPECT_EQ(s.samplers[static_cast<std::size_t>(t.sampler)].mag_filter, 0x2601);
  }
  std::set<std::vector<float>> wall_tints;
  for (const Material& mat : s.materials) {
    EXPECT_FALSE(mat.double_sided) << mat.name;
    EXPECT_EQ(mat.alpha_mode, AlphaMode::opaque) << mat.name;
    ASSERT_TRUE(mat.base_color_texture.valid()) << mat.name;
    ASSERT_LT(static_cast<std::size_t>(mat.base_color_texture.texture), s.textures.size());
    EXPECT_EQ(mat.base_color_factor.a, 1.0f);
    if (mat.name.rfind("wall-", 0) == 0) {
      wall_tints.insert(
          {mat.base_color_factor.r, mat.base_color_factor.g, mat.base_color_factor.b});
    }
  }
  EXPECT_EQ(wall_tints.size(), 6u);  // every wall its own tint
}

TEST(BoxRoom, TiledWallsRepeatAndFarWallIsMarked) {
  const Scene& s = room();
  for (const Mesh& m : s.meshes) {
    if (!is_wall(m)) continue;
    const Material& mat = s.materials[static_cast<std::size_t>(m.primitives[0].material)];
    const Texture& tex = s.textures[static_cast<std::size_t>(mat.base_color_texture.texture)];
    const Sampler& smp = s.samplers[static_cast<std::size_t>(tex.sampler)];
    if (m.name == "wall-far") {
      const Image& img = s.images[static_cast<std::size_t>(tex.image)];
      auto luma = [&img](int x, int y) {
        const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                               static_cast<std::size_t>(x)) *
                              4u;
        return (img.rgba8[i] + img.rgba8[i + 1] + img.rgba8[i + 2]) / 3;
      };
      const int cx = img.width / 2, cy = img.height / 2;
      // Sample 3 texels off the centre lines, clear of the metre grid lines there.
      EXPECT_LT(luma(cx - 3, cy - 3), 64);    // cross centre
      EXPECT_LT(luma(cx + 300, cy - 3), 64);  // horizontal bar
      EXPECT_LT(luma(cx - 3, 100), 64);       // vertical bar
      // The ring, 1.5 m = 3/8 of the 4 m height, on the diagonal.
      const double r = 0.375 * img.height / std::sqrt(2.0);
      EXPECT_LT(luma(cx + static_cast<int>(r), cy + static_cast<int>(r)), 100);
      // Away from the markings and grid lines: light.
      EXPECT_GT(luma(cx + img.width / 8 + img.width / 32, cy + img.height / 8 + 5), 150);
      EXPECT_EQ(m.primitives[0].texcoords0.front(), glm::vec2(0.0f, 0.0f));
    } else {
      EXPECT_EQ(smp.wrap_s, 0x2901) << m.name;
      EXPECT_EQ(smp.wrap_t, 0x2901) << m.name;
    }
  }
}

TEST(BoxRoom, LightsInsideTheRoom) {
  const Scene& s = room();
  ASSERT_GE(s.lights.size(), 2u);
  ASSERT_LE(s.lights.size(), 3u);
  for (const Light& l : s.lights) {
    EXPECT_EQ(l.type, Light::Type::point);
    EXPECT_TRUE(glm::all(glm::greaterThan(l.position, kRoomMin)));
    EXPECT_TRUE(glm::all(glm::lessThan(l.position, kRoomMax)));
    EXPECT_GE(l.intensity, 20.0f);
    EXPECT_LE(l.intensity, 40.0f);
    EXPECT_EQ(l.color, glm::vec3(1.0f));
  }
  EXPECT_EQ(s.ambient, glm::vec3(0.15f));
  EXPECT_EQ(s.background, glm::vec3(0.0f));
}

TEST(BoxRoom, Deterministic) {
  const Scene a = make_box_room();
  const Scene& b = room();
  ASSERT_EQ(a.images.size(), b.images.size());
  for (std::size_t i = 0; i < a.images.size(); ++i) EXPECT_EQ(a.images[i].rgba8, b.images[i].rgba8);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    ASSERT_EQ(a.meshes[i].primitives.size(), b.meshes[i].primitives.size());
    for (std::size_t j = 0; j < a.meshes[i].primitives.size(); ++j) {
      const Primitive& pa = a.meshes[i].primitives[j];
      const Primitive& pb = b.meshes[i].primitives[j];
      EXPECT_EQ(pa.positions, pb.positions);
      EXPECT_EQ(pa.normals, pb.normals);
      EXPECT_EQ(pa.texcoords0, pb.texcoords0);
      EXPECT_EQ(pa.indices, pb.indices);
      EXPECT_EQ(pa.material, pb.material);
    }
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].base_color_factor, b.materials[i].base_color_factor);
  }
}

}  // namespace
}  // namespace terrell::scene
