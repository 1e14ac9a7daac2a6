// Terrell physics: view-frustum culling of boxes. The six planes of a clip-space frustum
// (OpenGL: -w <= x, y, z <= w) taken from a projection * view (* model) matrix, and the test
// whether a box, given by its object-space corners and an object -> world matrix, lies wholly
// outside one of them (conservative: a box straddling a corner may be kept). GLM only.
#pragma once

#include <array>

#include <glm/glm.hpp>

namespace terrell::physics {

// Planes (a, b, c, d) with a x + b y + c z + d >= 0 inside, in the space the matrix maps from.
std::array<glm::dvec4, 6> frustum_planes(const glm::dmat4& clip_from_space);

// True when the box [lo, hi] (object space), placed by world_from_object, is outside the
// frustum of `planes` (given in world space): all eight corners behind one plane.
bool box_outside_frustum(const std::array<glm::dvec4, 6>& planes,
                         const glm::dmat4& world_from_object, const glm::dvec3& lo,
                         const glm::dvec3& hi);

}  // namespace terrell::physics
