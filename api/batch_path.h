// Terrell api: camera paths for batches. Keyframes of position, orientation, velocity and
// (optionally) world time; the frames between them interpolate position linearly, orientation by
// slerp, velocity by rapidity (the vector w = atanh(|beta|) beta_hat is interpolated linearly, so
// |beta| stays below 1 and speeds change evenly in rapidity) and time linearly. With times, each
// frame also gets the observer's proper time tau = integral of dt / gamma from the first
// keyframe, and frames can be spaced evenly in tau. GLM only.
#pragma once

#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace terrell::api {

struct Keyframe {
  glm::dvec3 position{0.0};
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera -> world (glm order w, x, y, z)
  glm::dvec3 velocity{0.0};                    // beta
  double time = 0.0;         // world time t (m of light travel); keys: strictly increasing
  double proper_time = 0.0;  // samples of a timed path: tau since the first keyframe
};

enum class PathSpacing { time, proper_time };

// Velocity by rapidity between a and b at t in [0, 1].
glm::dvec3 interpolate_velocity(const glm::dvec3& a, const glm::dvec3& b, double t);

// `frames` (>= 1) samples evenly spaced over the whole path: frame 0 at keys.front(), the last
// frame at keys.back() (a single frame: keys.front()). Untimed (`timed` false): keyframes are
// equally spaced, every time 0. Timed: evenly spaced in world time, or with
// PathSpacing::proper_time in the observer's proper time; each sample's proper_time is set.
// keys must not be empty.
std::vector<Keyframe> sample_path(const std::vector<Keyframe>& keys, int frames, bool timed = false,
                                  PathSpacing spacing = PathSpacing::time);

}  // namespace terrell::api
