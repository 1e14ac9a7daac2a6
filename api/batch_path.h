// Terrell api: camera paths for batches. Keyframes of position, orientation and velocity; the
// frames between them interpolate position linearly, orientation by slerp and velocity by
// rapidity (the vector w = atanh(|beta|) beta_hat is interpolated linearly, so |beta| stays
// below 1 and speeds change evenly in rapidity). GLM only.
#pragma once

#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace terrell::api {

struct Keyframe {
  glm::dvec3 position{0.0};
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera -> world (glm order w, x, y, z)
  glm::dvec3 velocity{0.0};                    // beta
};

// Velocity by rapidity between a and b at t in [0, 1].
glm::dvec3 interpolate_velocity(const glm::dvec3& a, const glm::dvec3& b, double t);

// `frames` (>= 1) samples evenly spaced over the whole path: frame 0 at keys.front(), the last
// frame at keys.back() (a single frame: keys.front()). Keyframes are equally spaced in time.
// keys must not be empty.
std::vector<Keyframe> sample_path(const std::vector<Keyframe>& keys, int frames);

}  // namespace terrell::api
