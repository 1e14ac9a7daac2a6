// Terrell physics: the aberrated sphere (see sphere_mesh.h).
#include "renderer/physics/sphere_mesh.h"

#include <cmath>

#include "renderer/physics/relativity.h"

namespace terrell::physics {

double grid_coordinate(int i, int n) {
  const int k = 2 * i - n;  // exact integer, odd-symmetric in i <-> n - i
  const int m = k < 0 ? -k : k;
  // tan(pi/4) rounds to 1 - 2^-53: pin the face edges to exactly +-1.
  const double s = m == n ? 1.0 : std::tan(0.7853981633974483 * static_cast<double>(m) / n);
  return k < 0 ? -s : s;
}

SphereMesh build_sphere_mesh(const glm::dvec3& beta, int tessellation) {
  SphereMesh mesh;
  const int n = tessellation < 1 ? 1 : tessellation;
  mesh.beta = beta;
  mesh.tessellation = n;
  const std::size_t verts_per_face = static_cast<std::size_t>(n + 1) * (n + 1);
  mesh.positions.reserve(kFaceCount * verts_per_face);
  mesh.texcoords.reserve(kFaceCount * verts_per_face);
  mesh.indices.reserve(static_cast<std::size_t>(kFaceCount) * n * n * 6);

  std::vector<double> grid(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) grid[static_cast<std::size_t>(i)] = grid_coordinate(i, n);

  for (int f = 0; f < kFaceCount; ++f) {
    const auto base = static_cast<std::uint32_t>(mesh.positions.size());
    for (int j = 0; j <= n; ++j) {
      const double t = grid[static_cast<std::size_t>(j)];
      for (int i = 0; i <= n; ++i) {
        const double s = grid[static_cast<std::size_t>(i)];
        const glm::dvec3 rest = face_direction_st(f, s, t);
        mesh.positions.emplace_back(aberrate_to_observer(rest, beta));
        mesh.texcoords.emplace_back(static_cast<float>(0.5 * (s + 1.0)),
                                    static_cast<float>(0.5 * (t + 1.0)));
      }
    }
    IndexRange& range = mesh.faces[static_cast<std::size_t>(f)];
    range.first = static_cast<std::uint32_t>(mesh.indices.size());
    const auto row = static_cast<std::uint32_t>(n + 1);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const std::uint32_t a = base + static_cast<std::uint32_t>(j) * row + static_cast<std::uint32_t>(i);
        const std::uint32_t b = a + 1, c = a + row, d = a + row + 1;
        // Face bases are right-handed cameras looking outward, so (a, b, d) is clockwise seen
        // from outside and counter-clockwise seen from the centre.
        mesh.indices.insert(mesh.indices.end(), {a, d, b, a, c, d});
      }
    }
    range.count = static_cast<std::uint32_t>(mesh.indices.size()) - range.first;
  }
  return mesh;
}

InterpolationError measure_interpolation_error(const SphereMesh& mesh, const PerspectiveView& view,
                                               int per_edge) {
  InterpolationError err;
  double sum = 0.0;
  const int m = per_edge < 1 ? 1 : per_edge;
  for (int f = 0; f < kFaceCount; ++f) {
    const IndexRange& range = mesh.faces[static_cast<std::size_t>(f)];
    for (std::uint32_t k = range.first; k + 2 < range.first + range.count + 0u; k += 3) {
      const std::uint32_t id[3] = {mesh.indices[k], mesh.indices[k + 1], mesh.indices[k + 2]};
      glm::dvec3 p[3];
      glm::dvec2 uv[3];
      for (int q = 0; q < 3; ++q) {
        p[q] = glm::dvec3(mesh.positions[id[q]]);
        uv[q] = glm::dvec2(mesh.texcoords[id[q]]);
      }
      for (int a = 0; a <= m; ++a) {
        for (int b = 0; a + b <= m; ++b) {
          const double wa = static_cast<double>(a) / m, wb = static_cast<double>(b) / m;
          const double wc = 1.0 - wa - wb;
          // Perspective-correct interpolation over a flat triangle seen from the centre is
          // linear interpolation over the triangle in 3-D.
          const glm::dvec3 point = wa * p[0] + wb * p[1] + wc * p[2];
          const glm::dvec2 tex = wa * uv[0] + wb * uv[1] + wc * uv[2];
          const auto shown = project_to_pixel(view, glm::normalize(point));
          if (!shown || shown->x < 0 || shown->y < 0 || shown->x > view.width ||
              shown->y > view.height) {
            continue;
          }
          const glm::dvec3 truth = aberrate_to_observer(face_direction(f, tex.x, tex.y), mesh.beta);
          const auto exact = project_to_pixel(view, truth);
          if (!exact) continue;
          const double e = glm::length(*shown - *exact);
          err.max_px = std::max(err.max_px, e);
          sum += e;
          ++err.samples;
        }
      }
    }
  }
  if (err.samples > 0) err.mean_px = sum / static_cast<double>(err.samples);
  return err;
}

}  // namespace terrell::physics
