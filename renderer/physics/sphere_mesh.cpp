// Terrell physics: the aberrated sphere (see sphere_mesh.h).
#include "renderer/physics/sphere_mesh.h"

#include <algorithm>
#include <cmath>

#include "renderer/physics/face_atlas.h"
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
  const int n = tessellation < 1 ? 1 : tessellation;
  return build_sphere_mesh(beta, std::array<int, kFaceCount>{n, n, n, n, n, n});
}

namespace {

// The face across each edge of face f: 0 = s = -1, 1 = s = +1, 2 = t = -1, 3 = t = +1.
int neighbour(int f, int edge) {
  const FaceBasis& b = face_basis(f);
  const glm::dvec3 towards = edge == 0 ? -b.right : edge == 1 ? b.right : edge == 2 ? -b.up : b.up;
  for (int g = 0; g < kFaceCount; ++g) {
    if (face_basis(g).forward == towards) return g;
  }
  return f;
}

}  // namespace

SphereMesh build_sphere_mesh(const glm::dvec3& beta, const std::array<int, kFaceCount>& cells) {
  SphereMesh mesh;
  mesh.beta = beta;
  for (int f = 0; f < kFaceCount; ++f) {
    mesh.face_cells[static_cast<std::size_t>(f)] = std::max(1, cells[static_cast<std::size_t>(f)]);
    mesh.tessellation = std::max(mesh.tessellation, mesh.face_cells[static_cast<std::size_t>(f)]);
  }
  for (int f = 0; f < kFaceCount; ++f) {
    const int n = mesh.face_cells[static_cast<std::size_t>(f)];
    const auto row = static_cast<std::uint32_t>(n + 1);
    const auto base = static_cast<std::uint32_t>(mesh.positions.size());
    auto add_vertex = [&](double s, double t) {
      const glm::dvec3 rest = face_direction_st(f, s, t);
      mesh.positions.emplace_back(aberrate_to_observer(rest, beta));
      mesh.texcoords.emplace_back(static_cast<float>(0.5 * (s + 1.0)),
                                  static_cast<float>(0.5 * (t + 1.0)));
      return static_cast<std::uint32_t>(mesh.positions.size() - 1);
    };
    std::vector<double> grid(static_cast<std::size_t>(n) + 1);
    for (int i = 0; i <= n; ++i) grid[static_cast<std::size_t>(i)] = grid_coordinate(i, n);
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i)
        add_vertex(grid[static_cast<std::size_t>(i)], grid[static_cast<std::size_t>(j)]);
    }
    // Extra vertices on each boundary edge where the neighbour is finer: for edge e and cell k
    // along it, the neighbour's grid points strictly between the cell's two corners.
    int finer[4];
    std::vector<std::vector<std::uint32_t>> extra[4];
    for (int e = 0; e < 4; ++e) {
      const int m = mesh.face_cells[static_cast<std::size_t>(neighbour(f, e))];
      finer[e] = (m > n && m % n == 0) ? m / n : 1;
      extra[e].resize(static_cast<std::size_t>(n));
      if (finer[e] == 1) continue;
      const double fixed = (e == 0 || e == 2) ? -1.0 : 1.0;
      for (int k = 0; k < n; ++k) {
        for (int q = 1; q < finer[e]; ++q) {
          const double along = grid_coordinate(k * finer[e] + q, m);
          extra[e][static_cast<std::size_t>(k)].push_back(e < 2 ? add_vertex(fixed, along)
                                                                : add_vertex(along, fixed));
        }
      }
    }
    IndexRange& range = mesh.faces[static_cast<std::size_t>(f)];
    range.first = static_cast<std::uint32_t>(mesh.indices.size());
    std::vector<std::uint32_t> poly;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const std::uint32_t a =
            base + static_cast<std::uint32_t>(j) * row + static_cast<std::uint32_t>(i);
        const std::uint32_t b = a + 1, c = a + row, d = a + row + 1;
        const bool bottom = j == 0 && finer[2] > 1, right = i == n - 1 && finer[1] > 1;
        const bool top = j == n - 1 && finer[3] > 1, left = i == 0 && finer[0] > 1;
        if (!bottom && !right && !top && !left) {
          mesh.indices.insert(mesh.indices.end(), {a, d, b, a, c, d});
          continue;
        }
        // Boundary polygon a -> b -> d -> c with the finer neighbours' points, fanned from a
        // (cells are convex, so a corner sees the whole polygon; collinear points only add
        // empty triangles).
        poly.clear();
        const auto& eb = extra[2][static_cast<std::size_t>(i)];
        const auto& er = extra[1][static_cast<std::size_t>(j)];
        const auto& et = extra[3][static_cast<std::size_t>(i)];
        const auto& el = extra[0][static_cast<std::size_t>(j)];
        poly.push_back(a);
        if (bottom) poly.insert(poly.end(), eb.begin(), eb.end());
        poly.push_back(b);
        if (right) poly.insert(poly.end(), er.begin(), er.end());
        poly.push_back(d);
        if (top) poly.insert(poly.end(), et.rbegin(), et.rend());
        poly.push_back(c);
        if (left) poly.insert(poly.end(), el.rbegin(), el.rend());
        for (std::size_t q = 1; q + 1 < poly.size(); ++q) {
          mesh.indices.insert(mesh.indices.end(), {poly[0], poly[q + 1], poly[q]});
        }
      }
    }
    range.count = static_cast<std::uint32_t>(mesh.indices.size()) - range.first;
  }
  return mesh;
}

std::array<std::vector<IndexRange>, kFaceCount> group_by_tiles(
    SphereMesh& mesh, const std::array<int, kFaceCount>& tiles) {
  std::array<std::vector<IndexRange>, kFaceCount> out;
  std::vector<std::uint32_t> sorted;
  for (int f = 0; f < kFaceCount; ++f) {
    const int t = std::max(1, tiles[static_cast<std::size_t>(f)]);
    const IndexRange face = mesh.faces[static_cast<std::size_t>(f)];
    std::vector<IndexRange>& ranges = out[static_cast<std::size_t>(f)];
    ranges.assign(static_cast<std::size_t>(t * t), IndexRange{});
    // Counting sort of the face's triangles by tile (stable: cells keep their order).
    std::vector<int> tile_of(face.count / 3);
    for (std::uint32_t k = 0; k < face.count / 3; ++k) {
      glm::dvec2 c(0.0);
      for (int q = 0; q < 3; ++q)
        c += glm::dvec2(mesh.texcoords[mesh.indices[face.first + 3 * k + q]]);
      c /= 3.0;
      const int i = atlas_tile_index(2.0 * c.x - 1.0, t), j = atlas_tile_index(2.0 * c.y - 1.0, t);
      tile_of[k] = j * t + i;
      ranges[static_cast<std::size_t>(tile_of[k])].count += 3;
    }
    std::uint32_t first = face.first;
    for (IndexRange& r : ranges) {
      r.first = first;
      first += r.count;
    }
    sorted.assign(face.count, 0);
    std::vector<std::uint32_t> fill(ranges.size(), 0);
    for (std::uint32_t k = 0; k < face.count / 3; ++k) {
      const auto tile = static_cast<std::size_t>(tile_of[k]);
      const std::uint32_t at = ranges[tile].first - face.first + fill[tile];
      for (int q = 0; q < 3; ++q) sorted[at + q] = mesh.indices[face.first + 3 * k + q];
      fill[tile] += 3;
    }
    std::copy(sorted.begin(), sorted.end(), mesh.indices.begin() + face.first);
  }
  return out;
}

std::array<int, kFaceCount> plan_face_cells(const glm::dvec3& beta, const PerspectiveView& view,
                                            double target_px, int min_cells, int max_cells) {
  constexpr int kProbe = 16;
  const SphereMesh probe = build_sphere_mesh(beta, kProbe);
  std::array<int, kFaceCount> cells{};
  for (int f = 0; f < kFaceCount; ++f) {
    const InterpolationError e = measure_face_interpolation_error(probe, f, view, 3);
    int n = min_cells;
    if (e.samples > 0 && e.max_px > target_px) {
      const double want = kProbe * std::sqrt(e.max_px / target_px);
      while (n < want && n < max_cells) n *= 2;
    }
    cells[static_cast<std::size_t>(f)] = n;
  }
  return cells;
}

std::array<int, kFaceCount> plan_face_sizes(const glm::dvec3& beta, const PerspectiveView& view,
                                            double texels_per_pixel, int min_size, int max_size) {
  // Probes on a grid that includes the face's edges: a face seen over any area has its edge
  // cross the image, so some edge probe lands inside. Only probes strictly inside the image
  // (0.5 px in) count, so a face touching the image only along its border is not "seen".
  constexpr int kProbe = 48;
  constexpr double kStep = 1e-4;  // face-coordinate step of the finite differences
  constexpr double kInset = 0.5;  // pixels
  std::array<int, kFaceCount> sizes{};
  for (int f = 0; f < kFaceCount; ++f) {
    double worst = 0.0;  // largest output pixels per unit of face coordinate s or t
    for (int j = 0; j <= kProbe; ++j) {
      for (int i = 0; i <= kProbe; ++i) {
        const double s = -1.0 + 2.0 * i / kProbe, t = -1.0 + 2.0 * j / kProbe;
        const auto p =
            project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s, t), beta));
        if (!p || p->x < kInset || p->y < kInset || p->x > view.width - kInset ||
            p->y > view.height - kInset) {
          continue;
        }
        const double ds = s < 0 ? kStep : -kStep, dt = t < 0 ? kStep : -kStep;
        const auto ps =
            project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s + ds, t), beta));
        const auto pt =
            project_to_pixel(view, aberrate_to_observer(face_direction_st(f, s, t + dt), beta));
        if (ps) worst = std::max(worst, glm::length(*ps - *p) / kStep);
        if (pt) worst = std::max(worst, glm::length(*pt - *p) / kStep);
      }
    }
    // A face of S texels spans 2 units of s: S / 2 texels per unit.
    const double want = 2.0 * worst * texels_per_pixel * (1.0 - 1e-6);  // 512.0000001 is 512
    int size = min_size;
    while (size < want && size < max_size) size *= 2;
    sizes[static_cast<std::size_t>(f)] = size;
  }
  return sizes;
}

std::array<int, kFaceCount> plan_sky_face_sizes(const glm::dvec3& beta, double pixels_per_radian,
                                                double texels_per_pixel, int min_size,
                                                int max_size) {
  constexpr int kProbe = 16;
  constexpr double kStep = 1e-4;
  std::array<int, kFaceCount> sizes{};
  for (int f = 0; f < kFaceCount; ++f) {
    double worst = 0.0;  // output pixels per unit of face coordinate
    for (int j = 0; j <= kProbe; ++j) {
      for (int i = 0; i <= kProbe; ++i) {
        const double s = -1.0 + 2.0 * i / kProbe, t = -1.0 + 2.0 * j / kProbe;
        const glm::dvec3 n = face_direction_st(f, s, t);
        const double ds = s < 0 ? kStep : -kStep, dt = t < 0 ? kStep : -kStep;
        const double rate = std::max(angle_between(n, face_direction_st(f, s + ds, t)),
                                     angle_between(n, face_direction_st(f, s, t + dt))) /
                            kStep;
        worst = std::max(worst, pixels_per_radian / doppler_from_rest(n, beta) * rate);
      }
    }
    const double want = 2.0 * worst * texels_per_pixel * (1.0 - 1e-6);
    int size = min_size;
    while (size < want && size < max_size) size *= 2;
    sizes[static_cast<std::size_t>(f)] = size;
  }
  return sizes;
}

std::array<FaceFootprint, kFaceCount> plan_face_footprints(const glm::dvec3& beta,
                                                           const PerspectiveView& view,
                                                           double margin_px) {
  std::array<FaceFootprint, kFaceCount> out{};
  auto extend = [&out](int f, double u, double v) {
    FaceFootprint& fp = out[static_cast<std::size_t>(f)];
    if (!fp.seen) {
      fp = FaceFootprint{true, u, v, u, v};
      return;
    }
    fp.u0 = std::min(fp.u0, u);
    fp.v0 = std::min(fp.v0, v);
    fp.u1 = std::max(fp.u1, u);
    fp.v1 = std::max(fp.v1, v);
  };
  const double x0 = -margin_px, y0 = -margin_px;
  const double x1 = view.width + margin_px, y1 = view.height + margin_px;
  // 1. Face probes that land inside the grown image (covers faces whose edges are seen).
  for (int f = 0; f < kFaceCount; ++f) {
    for (int j = 0; j <= kFootprintProbes; ++j) {
      for (int i = 0; i <= kFootprintProbes; ++i) {
        const double s = -1.0 + 2.0 * i / kFootprintProbes, t = -1.0 + 2.0 * j / kFootprintProbes;
        const glm::dvec3 seen = aberrate_to_observer(face_direction_st(f, s, t), beta);
        const auto p = project_to_pixel(view, seen);
        if (!p || p->x < x0 || p->y < y0 || p->x > x1 || p->y > y1) continue;
        extend(f, 0.5 * (s + 1.0), 0.5 * (t + 1.0));
      }
    }
  }
  // 2. The grown image's border, at most a pixel apart, mapped back to the rest frame.
  auto border = [&](double x, double y) {
    const glm::dvec3 rest = aberrate_to_rest(pixel_to_direction(view, glm::dvec2(x, y)), beta);
    const FaceCoord c = direction_to_face(rest);
    extend(c.face, c.u, c.v);
  };
  for_each_border_point(view, margin_px, border);
  return out;
}

InterpolationError measure_interpolation_error(const SphereMesh& mesh, const PerspectiveView& view,
                                               int per_edge) {
  InterpolationError all;
  double sum = 0.0;
  for (int f = 0; f < kFaceCount; ++f) {
    const InterpolationError e = measure_face_interpolation_error(mesh, f, view, per_edge);
    all.max_px = std::max(all.max_px, e.max_px);
    sum += e.mean_px * static_cast<double>(e.samples);
    all.samples += e.samples;
  }
  if (all.samples > 0) all.mean_px = sum / static_cast<double>(all.samples);
  return all;
}

InterpolationError measure_face_interpolation_error(const SphereMesh& mesh, int f,
                                                    const PerspectiveView& view, int per_edge) {
  InterpolationError err;
  double sum = 0.0;
  const int m = per_edge < 1 ? 1 : per_edge;
  {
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
