// Terrell scene: midpoint subdivision (see subdivide.h).
#include "renderer/scene/subdivide.h"

#include <array>
#include <string>

namespace terrell::scene {

namespace {

// One corner's attributes, by index into the source primitive.
struct Corner {
  glm::vec3 position{0.0f}, normal{0.0f};
  glm::vec4 tangent{0.0f}, color{1.0f};
  glm::vec2 uv0{0.0f}, uv1{0.0f};
};

Corner corner(const Primitive& p, std::uint32_t i) {
  Corner c;
  c.position = p.positions[i];
  if (!p.normals.empty()) c.normal = p.normals[i];
  if (!p.tangents.empty()) c.tangent = p.tangents[i];
  if (!p.texcoords0.empty()) c.uv0 = p.texcoords0[i];
  if (!p.texcoords1.empty()) c.uv1 = p.texcoords1[i];
  if (!p.colors0.empty()) c.color = p.colors0[i];
  return c;
}

Corner mid(const Corner& a, const Corner& b) {
  Corner m;
  m.position = 0.5f * (a.position + b.position);
  m.normal = a.normal + b.normal;
  if (glm::dot(m.normal, m.normal) > 0.0f) m.normal = glm::normalize(m.normal);
  const glm::vec3 t = glm::vec3(a.tangent) + glm::vec3(b.tangent);
  m.tangent = glm::vec4(glm::dot(t, t) > 0.0f ? glm::normalize(t) : t, a.tangent.w);
  m.uv0 = 0.5f * (a.uv0 + b.uv0);
  m.uv1 = 0.5f * (a.uv1 + b.uv1);
  m.color = 0.5f * (a.color + b.color);
  return m;
}

void emit(const Primitive& src, Primitive& out, const Corner& c) {
  out.positions.push_back(c.position);
  if (!src.normals.empty()) out.normals.push_back(c.normal);
  if (!src.tangents.empty()) out.tangents.push_back(c.tangent);
  if (!src.texcoords0.empty()) out.texcoords0.push_back(c.uv0);
  if (!src.texcoords1.empty()) out.texcoords1.push_back(c.uv1);
  if (!src.colors0.empty()) out.colors0.push_back(c.color);
}

void split(const Primitive& src, Primitive& out, const std::array<Corner, 3>& t, int levels) {
  if (levels == 0) {
    for (const Corner& c : t) emit(src, out, c);
    return;
  }
  const Corner ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
  split(src, out, {t[0], ab, ca}, levels - 1);
  split(src, out, {ab, t[1], bc}, levels - 1);
  split(src, out, {ca, bc, t[2]}, levels - 1);
  split(src, out, {ab, bc, ca}, levels - 1);
}

}  // namespace

Result<std::vector<Mesh>> subdivide_meshes(const std::vector<Mesh>& meshes, int levels,
                                           std::size_t max_triangles) {
  if (levels < 0 || levels > 8) {
    return make_error(ErrorCode::invalid_argument, "subdivision levels must be in [0, 8]");
  }
  std::size_t total = 0;
  for (const Mesh& m : meshes) {
    for (const Primitive& p : m.primitives) {
      if (p.mode != PrimitiveMode::triangles) continue;
      const std::size_t n = p.indices.empty() ? p.positions.size() : p.indices.size();
      total += (n / 3) << (2 * levels);
    }
  }
  if (total > max_triangles) {
    return make_error(ErrorCode::limit_exceeded,
                      "subdivision would make " + std::to_string(total) + " triangles; at most " +
                          std::to_string(max_triangles) + " are allowed",
                      "render.polygon_subdivision");
  }
  std::vector<Mesh> out;
  out.reserve(meshes.size());
  for (const Mesh& m : meshes) {
    Mesh mesh;
    mesh.name = m.name;
    for (const Primitive& p : m.primitives) {
      if (p.mode != PrimitiveMode::triangles || levels == 0) {
        mesh.primitives.push_back(p);
        continue;
      }
      Primitive q;
      q.mode = PrimitiveMode::triangles;
      q.material = p.material;
      const std::size_t n = p.indices.empty() ? p.positions.size() : p.indices.size();
      auto index = [&](std::size_t k) {
        return p.indices.empty() ? static_cast<std::uint32_t>(k) : p.indices[k];
      };
      for (std::size_t k = 0; k + 2 < n; k += 3) {
        split(p, q, {corner(p, index(k)), corner(p, index(k + 1)), corner(p, index(k + 2))},
              levels);
      }
      mesh.primitives.push_back(std::move(q));
    }
    out.push_back(std::move(mesh));
  }
  return out;
}

}  // namespace terrell::scene
