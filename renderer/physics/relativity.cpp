// Terrell physics: aberration and Doppler (see relativity.h for the conventions).
#include "renderer/physics/relativity.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace terrell::physics {

double lorentz_gamma(double beta) { return 1.0 / std::sqrt((1.0 - beta) * (1.0 + beta)); }

Status validate_velocity(const glm::dvec3& beta, const char* field) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(beta[i])) {
      return make_error(ErrorCode::invalid_argument,
                        std::string(field) + " must be finite (got a NaN or infinity)", field);
    }
  }
  // The bound is exclusive (gamma is already ~707 there); %.9g tells a refused speed apart
  // from the bound (std::to_string prints 0.9999994 as "0.999999", the bound itself).
  const double speed = glm::length(beta);
  if (!(speed < kMaxSpeed)) {
    char text[128];
    std::snprintf(text, sizeof text, " must have |beta| < %.9g (got |beta| = %.9g)", kMaxSpeed,
                  speed);
    return make_error(ErrorCode::invalid_argument, std::string(field) + text, field);
  }
  return {};
}

double seen_angle(double theta_rest, double beta) {
  const double c = std::cos(theta_rest);
  return std::acos(glm::clamp((c + beta) / (1.0 + beta * c), -1.0, 1.0));
}

double rest_angle(double theta_seen, double beta) {
  const double c = std::cos(theta_seen);
  return std::acos(glm::clamp((c - beta) / (1.0 - beta * c), -1.0, 1.0));
}

// Both directions of the map are one formula with the sign of beta flipped:
// n_out = [gamma (n_par + s beta) b_hat + n_perp] / (gamma (1 + s beta n_par)).
// The result is unit by construction; it is renormalised against rounding.
static glm::dvec3 aberrate(const glm::dvec3& n, const glm::dvec3& beta, double sign) {
  const double speed = glm::length(beta);
  if (speed == 0.0) return n;
  const glm::dvec3 b_hat = beta / speed;
  const double n_par = glm::dot(n, b_hat);
  const glm::dvec3 n_perp = n - n_par * b_hat;
  const double g = lorentz_gamma(speed);
  const glm::dvec3 out = (g * (n_par + sign * speed)) * b_hat + n_perp;
  return glm::normalize(out);
}

glm::dvec3 aberrate_to_observer(const glm::dvec3& n_rest, const glm::dvec3& beta) {
  return aberrate(n_rest, beta, +1.0);
}

glm::dvec3 aberrate_to_rest(const glm::dvec3& n_seen, const glm::dvec3& beta) {
  return aberrate(n_seen, beta, -1.0);
}

double doppler_from_rest(const glm::dvec3& n_rest, const glm::dvec3& beta) {
  return lorentz_gamma(glm::length(beta)) * (1.0 + glm::dot(beta, n_rest));
}

double doppler_from_seen(const glm::dvec3& n_seen, const glm::dvec3& beta) {
  return 1.0 / (lorentz_gamma(glm::length(beta)) * (1.0 - glm::dot(beta, n_seen)));
}

double angle_between(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

}  // namespace terrell::physics
