// Terrell physics: moving bodies (see motion.h).
#include "renderer/physics/motion.h"

#include <algorithm>
#include <cmath>

#include "renderer/physics/relativity.h"

namespace terrell::physics {

glm::dvec3 contract(const glm::dvec3& offset, const glm::dvec3& u) {
  const double speed = glm::length(u);
  if (speed == 0.0) return offset;
  const glm::dvec3 u_hat = u / speed;
  const double along = glm::dot(offset, u_hat);
  return offset - (1.0 - 1.0 / lorentz_gamma(speed)) * along * u_hat;
}

double light_travel_time(const glm::dvec3& present, const glm::dvec3& u) {
  // tau = (-(r.u) + s) / (1 - u^2) with s = sqrt((r.u)^2 + (1 - u^2) r^2); for r.u > 0 the
  // same root as r^2 / ((r.u) + s), which does not subtract nearly equal numbers.
  const double ru = glm::dot(present, u);
  const double r2 = glm::dot(present, present);
  const double one_minus_u2 = (1.0 - glm::length(u)) * (1.0 + glm::length(u));
  const double s = std::sqrt(ru * ru + one_minus_u2 * r2);
  if (r2 == 0.0) return 0.0;
  return ru > 0.0 ? r2 / (ru + s) : (s - ru) / one_minus_u2;
}

RetardedPoint retarded_point(const glm::dvec3& x0, const glm::dvec3& u, double t_obs,
                             const glm::dvec3& x_obs) {
  const glm::dvec3 present = x0 + u * t_obs - x_obs;
  const double tau = light_travel_time(present, u);
  RetardedPoint p;
  p.position = x_obs + present - u * tau;
  p.emitted_at = t_obs - tau;
  p.distance = tau;
  return p;
}

double source_factor(const glm::dvec3& n, const glm::dvec3& u) {
  return 1.0 / (lorentz_gamma(glm::length(u)) * (1.0 + glm::dot(u, n)));
}

double doppler_moving(const glm::dvec3& n, const glm::dvec3& beta, const glm::dvec3& u) {
  return doppler_from_rest(n, beta) * source_factor(n, u);
}

Box retarded_bounds(const Box& at_zero, const glm::dvec3& u, double t_obs,
                    const glm::dvec3& x_obs) {
  Box present{at_zero.min + u * t_obs, at_zero.max + u * t_obs};
  double tau_max = 0.0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 corner((k & 1) ? present.max.x : present.min.x,
                            (k & 2) ? present.max.y : present.min.y,
                            (k & 4) ? present.max.z : present.min.z);
    tau_max = std::max(tau_max, light_travel_time(corner - x_obs, u));
  }
  const glm::dvec3 back = -u * tau_max;
  return Box{glm::min(present.min, present.min + back), glm::max(present.max, present.max + back)};
}

}  // namespace terrell::physics
