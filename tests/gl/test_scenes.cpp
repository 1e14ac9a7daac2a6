// Terrell GL tests: generated scenes (see test_scenes.h).
#include "tests/gl/test_scenes.h"

#include <cmath>

namespace terrell::testing {

namespace {

scene::Material unlit(const glm::vec3& color) {
  scene::Material m;
  m.base_color_factor = glm::vec4(color, 1.0f);
  m.unlit = true;
  m.double_sided = true;
  return m;
}

void finish(scene::Scene& s) {
  s.bounds = scene::compute_bounds(s);
  scene::compute_stats(s);
}

}  // namespace

scene::Scene make_marker_scene(const std::vector<glm::dvec3>& dirs,
                               const std::vector<double>& half_angles, double distance) {
  scene::Scene s;
  s.name = "markers";
  s.materials.push_back(unlit(glm::vec3(1.0f)));
  scene::Mesh mesh;
  constexpr int kSegments = 96;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const glm::dvec3 n = glm::normalize(dirs[i]);
    const glm::dvec3 helper = std::abs(n.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
    const glm::dvec3 e1 = glm::normalize(glm::cross(n, helper));
    const glm::dvec3 e2 = glm::cross(n, e1);
    const double r = distance * std::tan(half_angles[i]);
    scene::Primitive p;
    p.mode = scene::PrimitiveMode::triangles;
    p.material = 0;
    p.positions.emplace_back(distance * n);
    for (int k = 0; k < kSegments; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / kSegments;
      p.positions.emplace_back(distance * n + r * (std::cos(a) * e1 + std::sin(a) * e2));
    }
    for (int k = 0; k < kSegments; ++k) {
      p.indices.insert(p.indices.end(), {0u, static_cast<std::uint32_t>(1 + k),
                                         static_cast<std::uint32_t>(1 + (k + 1) % kSegments)});
    }
    mesh.primitives.push_back(std::move(p));
  }
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{0, glm::mat4(1.0f), -1});
  finish(s);
  return s;
}

scene::Scene make_sky_box(const glm::vec3& linear_color, float half) {
  scene::Scene s;
  s.name = "sky-box";
  s.materials.push_back(unlit(linear_color));
  scene::Primitive p;
  p.material = 0;
  for (int i = 0; i < 8; ++i) {
    p.positions.emplace_back((i & 1) ? half : -half, (i & 2) ? half : -half,
                             (i & 4) ? half : -half);
  }
  const std::uint32_t quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                     {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads)
    p.indices.insert(p.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  scene::Mesh mesh;
  mesh.primitives.push_back(std::move(p));
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{0, glm::mat4(1.0f), -1});
  finish(s);
  return s;
}

scene::Scene make_lit_plane(const glm::vec3& light_color, float distance, float half) {
  scene::Scene s;
  s.name = "lit-plane";
  scene::Material white;
  white.base_color_factor = glm::vec4(1.0f);
  white.metallic_factor = 0.0f;
  white.roughness_factor = 1.0f;
  white.double_sided = true;
  s.materials.push_back(white);
  scene::Primitive p;
  p.material = 0;
  p.positions = {{-half, -half, -distance},
                 {half, -half, -distance},
                 {half, half, -distance},
                 {-half, half, -distance}};
  p.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
  p.indices = {0, 1, 2, 0, 2, 3};
  scene::Mesh mesh;
  mesh.primitives.push_back(std::move(p));
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{0, glm::mat4(1.0f), -1});
  scene::Light light;
  light.type = scene::Light::Type::directional;
  light.color = light_color;
  light.intensity = 1.0f;
  light.direction = glm::vec3(0.0f, 0.0f, -1.0f);
  s.lights.push_back(light);
  finish(s);
  return s;
}

}  // namespace terrell::testing
