// Terrell physics: frustum culling (see frustum.h).
#include "renderer/physics/frustum.h"

namespace terrell::physics {

std::array<glm::dvec4, 6> frustum_planes(const glm::dmat4& m) {
  // Rows of the matrix (GLM is column-major: m[column][row]).
  auto row = [&m](int r) { return glm::dvec4(m[0][r], m[1][r], m[2][r], m[3][r]); };
  const glm::dvec4 x = row(0), y = row(1), z = row(2), w = row(3);
  return {w + x, w - x, w + y, w - y, w + z, w - z};
}

bool box_outside_frustum(const std::array<glm::dvec4, 6>& planes,
                         const glm::dmat4& world_from_object, const glm::dvec3& lo,
                         const glm::dvec3& hi) {
  std::array<glm::dvec4, 8> corners;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 c((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
    corners[static_cast<std::size_t>(i)] = world_from_object * glm::dvec4(c, 1.0);
  }
  for (const glm::dvec4& p : planes) {
    bool all_behind = true;
    for (const glm::dvec4& c : corners) {
      if (glm::dot(p, c) >= 0.0) {
        all_behind = false;
        break;
      }
    }
    if (all_behind) return true;
  }
  return false;
}

}  // namespace terrell::physics
