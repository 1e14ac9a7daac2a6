// Terrell GL tests: generated scenes (see test_scenes.h).
#include "tests/gl/test_scenes.h"

#include <glm/gtc/matrix_transform.hpp>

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

scene::Scene make_spheres(const std::vector<glm::dvec3>& centres, double radius,
                          const glm::vec3& color, int segments) {
  scene::Scene s;
  s.name = "spheres";
  s.materials.push_back(unlit(color));
  scene::Primitive p;
  p.material = 0;
  const int rings = segments / 2;
  constexpr double kPi = 3.14159265358979323846;
  for (int i = 0; i <= rings; ++i) {
    const double theta = kPi * i / rings;
    for (int k = 0; k <= segments; ++k) {
      const double phi = 2.0 * kPi * k / segments;
      const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::cos(theta),
                         -std::sin(theta) * std::sin(phi));
      p.positions.emplace_back(radius * n);
      p.normals.emplace_back(n);
    }
  }
  const auto at = [segments](int i, int k) {
    return static_cast<std::uint32_t>(i * (segments + 1) + k);
  };
  for (int i = 0; i < rings; ++i) {
    for (int k = 0; k < segments; ++k) {
      p.indices.insert(p.indices.end(), {at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k),
                                         at(i + 1, k + 1), at(i, k + 1)});
    }
  }
  scene::Mesh mesh;
  mesh.primitives.push_back(std::move(p));
  s.meshes.push_back(std::move(mesh));
  for (std::size_t i = 0; i < centres.size(); ++i) {
    s.instances.push_back(scene::Instance{0, glm::translate(glm::mat4(1.0f), glm::vec3(centres[i])),
                                          static_cast<int>(i)});
    scene::Node node;
    node.name = "sphere" + std::to_string(i);
    node.in_scene = true;
    node.origin = glm::vec3(centres[i]);
    s.nodes.push_back(node);
  }
  finish(s);
  return s;
}

scene::Scene make_face_coloured_cube(const glm::dvec3& centre, double half,
                                     const std::array<glm::vec3, 6>& faces) {
  scene::Scene s;
  s.name = "face-coloured cube";
  scene::Mesh mesh;
  for (int f = 0; f < 6; ++f) {
    s.materials.push_back(unlit(faces[static_cast<std::size_t>(f)]));
    const int axis = f / 2;
    const float sign = f % 2 == 0 ? 1.0f : -1.0f;
    scene::Primitive p;
    p.material = f;
    for (int k = 0; k < 4; ++k) {
      glm::vec3 v(0.0f);
      v[axis] = sign * static_cast<float>(half);
      v[(axis + 1) % 3] = static_cast<float>(half) * ((k == 1 || k == 2) ? 1.0f : -1.0f);
      v[(axis + 2) % 3] = static_cast<float>(half) * (k >= 2 ? 1.0f : -1.0f);
      p.positions.push_back(v);
    }
    p.indices = {0, 1, 2, 0, 2, 3};
    mesh.primitives.push_back(std::move(p));
  }
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{0, glm::translate(glm::mat4(1.0f), glm::vec3(centre)), 0});
  scene::Node node;
  node.name = "cube";
  node.in_scene = true;
  node.origin = glm::vec3(centre);
  s.nodes.push_back(node);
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

scene::Scene make_material_grid(int n, int only) {
  scene::Scene s;
  s.name = "material-grid";
  // A 4x4 texture with varying colour and alpha (the mask tiles discard some texels).
  scene::Image im;
  im.width = im.height = 4;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) {
      const bool odd = ((x + y) & 1) != 0;
      im.rgba8.insert(
          im.rgba8.end(),
          {static_cast<std::uint8_t>(60 * x + 40), odd ? std::uint8_t{220} : std::uint8_t{90},
           static_cast<std::uint8_t>(60 * y + 40), odd ? std::uint8_t{255} : std::uint8_t{64}});
    }
  }
  s.images.push_back(im);
  s.samplers.push_back(scene::Sampler{0x2600, 0x2600, 0x2901, 0x2901});  // nearest, repeat
  s.textures.push_back(scene::Texture{0, 0});
  const float cell = 10.0f / static_cast<float>(n);  // the view spans x, y in [-5, 5] at z = -5
  for (int k = 0; k < n * n; ++k) {
    scene::Material m;
    // The features: bits of a scrambled k, so that neighbours differ in many of them.
    const std::uint32_t f = (static_cast<std::uint32_t>(k) * 2654435761u) >> 8;
    m.unlit = (f & 7u) == 7u;                        // one tile in eight
    const int alpha = static_cast<int>(f >> 3) & 3;  // 0 opaque, 1 mask, 2 blend, 3 opaque
    m.alpha_mode = alpha == 1   ? scene::AlphaMode::mask
                   : alpha == 2 ? scene::AlphaMode::blend
                                : scene::AlphaMode::opaque;
    m.base_color_factor = glm::vec4(0.3f + 0.1f * static_cast<float>(k % 7), 0.8f,
                                    0.2f + 0.1f * static_cast<float>(k % 5), 0.7f);
    m.metallic_factor = 0.1f * static_cast<float>(k % 10);
    m.roughness_factor = 0.2f + 0.08f * static_cast<float>(k % 10);
    m.emissive_factor = glm::vec3(0.05f * static_cast<float>(k % 3));
    scene::TextureRef* slots[] = {&m.base_color_texture, &m.metallic_roughness_texture,
                                  &m.normal_texture, &m.occlusion_texture, &m.emissive_texture};
    const std::uint32_t texture_bits = f >> 5;
    for (int t = 0; t < 5; ++t) {
      if (((texture_bits >> t) & 1) == 0) continue;
      slots[t]->texture = 0;
      slots[t]->texcoord = static_cast<int>(f >> (10 + t)) & 1;
      if (((f >> (15 - t)) & 1) != 0) slots[t]->transform = {{0.25f, 0.5f}, 0.3f, {2.0f, 1.5f}};
    }
    s.materials.push_back(m);

    const int i = k % n, j = k / n;  // column, row from the top
    const float x0 = -5.0f + cell * (static_cast<float>(i) + 0.1f);
    const float y1 = 5.0f - cell * (static_cast<float>(j) + 0.1f);
    const float x1 = x0 + 0.8f * cell, y0 = y1 - 0.8f * cell;
    scene::Primitive p;
    p.material = k;
    p.positions = {{x0, y0, -5.0f}, {x1, y0, -5.0f}, {x1, y1, -5.0f}, {x0, y1, -5.0f}};
    p.texcoords0 = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    p.texcoords1 = {{0, 0.5f}, {2, 0.5f}, {2, 0}, {0, 0}};
    if (((f >> 13) & 1) != 0) p.normals.assign(4, glm::vec3(0.2f, 0.1f, 1.0f) / 1.0247f);
    if (((f >> 14) & 1) != 0)
      p.colors0 = {{1, 0.5f, 0.5f, 1}, {0.5f, 1, 0.5f, 0.8f}, {0.5f, 0.5f, 1, 1}, {1, 1, 1, 0.9f}};
    if (((f >> 16) & 1) != 0 && !p.normals.empty()) p.tangents.assign(4, glm::vec4(1, 0, 0, 1));
    p.indices = {0, 1, 2, 0, 2, 3};
    if (only >= 0 && k != only) continue;
    scene::Mesh mesh;
    mesh.primitives.push_back(std::move(p));
    s.instances.push_back(scene::Instance{static_cast<int>(s.meshes.size()), glm::mat4(1.0f), -1});
    s.meshes.push_back(std::move(mesh));
  }
  scene::Light point;
  point.type = scene::Light::Type::point;
  point.position = {-2.0f, 1.0f, -2.0f};
  point.intensity = 20.0f;
  point.range = 12.0f;
  scene::Light spot;
  spot.type = scene::Light::Type::spot;
  spot.position = {2.0f, -1.0f, -1.0f};
  spot.direction = glm::normalize(glm::vec3(0.0f, 0.2f, -1.0f));
  spot.intensity = 30.0f;
  spot.inner_cone_angle = 0.3f;
  spot.outer_cone_angle = 0.9f;
  s.lights = {point, spot};
  s.ambient = glm::vec3(0.1f);
  finish(s);
  return s;
}

}  // namespace terrell::testing
