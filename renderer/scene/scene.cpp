// Terrell scene: derived data over a loaded scene (world-space bounds, statistics).

#include "renderer/scene/scene.h"

namespace terrell::scene {

namespace {

// Triangles one primitive draws: n / 3 for triangle lists, n - 2 for strips and fans, 0 for
// points and lines (n = index count, or vertex count for non-indexed draws).
std::size_t primitive_triangles(const Primitive& p) {
  const std::size_t n = p.indices.empty() ? p.positions.size() : p.indices.size();
  switch (p.mode) {
    case PrimitiveMode::triangles: return n / 3;
    case PrimitiveMode::triangle_strip:
    case PrimitiveMode::triangle_fan: return n >= 3 ? n - 2 : 0;
    default: return 0;
  }
}

bool valid_mesh(const Scene& scene, int mesh) {
  return mesh >= 0 && static_cast<std::size_t>(mesh) < scene.meshes.size();
}

}  // namespace

Bounds compute_bounds(const Scene& scene) {
  Bounds b;
  for (const Instance& inst : scene.instances) {
    if (!valid_mesh(scene, inst.mesh)) continue;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(inst.mesh)].primitives) {
      for (const glm::vec3& v : p.positions) b.extend(glm::vec3(inst.world * glm::vec4(v, 1.0f)));
    }
  }
  return b;
}

void compute_stats(Scene& scene) {
  SceneStats& s = scene.stats;
  s.meshes = scene.meshes.size();
  s.primitives = 0;
  s.vertices = 0;
  s.triangles = 0;
  for (const Mesh& m : scene.meshes) {
    s.primitives += m.primitives.size();
    for (const Primitive& p : m.primitives) s.vertices += p.positions.size();
  }
  for (const Instance& inst : scene.instances) {
    if (!valid_mesh(scene, inst.mesh)) continue;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(inst.mesh)].primitives) {
      s.triangles += primitive_triangles(p);
    }
  }
  s.materials = scene.materials.size();
  s.textures = scene.textures.size();
}

}  // namespace terrell::scene
