// Terrell api: camera paths for batches (see batch_path.h): position by lerp, orientation by
// shortest-path slerp, velocity linearly in rapidity.
#include "api/batch_path.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/gtc/quaternion.hpp>

namespace terrell::api {

namespace {

// The largest double below 1: speeds are kept strictly below c.
const double kBelowOne = std::nextafter(1.0, 0.0);

// Rapidity vector w = atanh(|beta|) beta_hat.
glm::dvec3 rapidity(const glm::dvec3& beta) {
  const double speed = glm::length(beta);
  if (!(speed > 0.0)) return glm::dvec3(0.0);
  return (std::atanh(std::min(speed, kBelowOne)) / speed) * beta;
}

glm::dvec3 lerp(const glm::dvec3& a, const glm::dvec3& b, double t) {
  if (a == b || t <= 0.0) return a;
  if (t >= 1.0) return b;
  return (1.0 - t) * a + t * b;
}

glm::dquat slerp_shortest(const glm::dquat& a, glm::dquat b, double t) {
  if (t <= 0.0) return a;
  if (t >= 1.0) return b;
  if (glm::dot(a, b) < 0.0) b = -b;
  if (a == b) return a;
  return glm::normalize(glm::slerp(a, b, t));
}

}  // namespace

glm::dvec3 interpolate_velocity(const glm::dvec3& a, const glm::dvec3& b, double t) {
  if (a == b || t <= 0.0) return a;
  if (t >= 1.0) return b;
  const glm::dvec3 w = (1.0 - t) * rapidity(a) + t * rapidity(b);
  const double magnitude = glm::length(w);
  if (!(magnitude > 0.0)) return glm::dvec3(0.0);
  glm::dvec3 beta = (std::tanh(magnitude) / magnitude) * w;
  // tanh rounds to 1 for large rapidities; keep |beta| < 1.
  if (!(glm::length(beta) < 1.0)) beta *= (1.0 - 1e-12) / glm::length(beta);
  return beta;
}

std::vector<Keyframe> sample_path(const std::vector<Keyframe>& keys, int frames) {
  std::vector<Keyframe> out;
  if (keys.empty() || frames < 1) return out;
  out.reserve(static_cast<std::size_t>(frames));
  const std::size_t segments = keys.size() - 1;
  for (int i = 0; i < frames; ++i) {
    if (segments == 0 || i == 0) {
      out.push_back(keys.front());
      continue;
    }
    if (i == frames - 1) {
      out.push_back(keys.back());
      continue;
    }
    const double t = static_cast<double>(i) / static_cast<double>(frames - 1);
    const double s = t * static_cast<double>(segments);
    const std::size_t seg = std::min(static_cast<std::size_t>(std::floor(s)), segments - 1);
    const double u = s - static_cast<double>(seg);
    const Keyframe& a = keys[seg];
    const Keyframe& b = keys[seg + 1];
    Keyframe k;
    k.position = lerp(a.position, b.position, u);
    k.orientation = slerp_shortest(a.orientation, b.orientation, u);
    k.velocity = interpolate_velocity(a.velocity, b.velocity, u);
    out.push_back(k);
  }
  return out;
}

}  // namespace terrell::api
