// Terrell physics: special-relativistic aberration and Doppler factor for an observer moving
// with constant velocity beta (units of c, world axes) through a scene at rest.
// Conventions (docs/physics.md): a *viewing direction* n is a unit vector from the eye
// toward where the light comes from. Angles are radians. GLM only: no GL, no I/O.
#pragma once

#include <glm/glm.hpp>

#include "renderer/core/result.h"

namespace terrell::physics {

// |beta| must be below this (and finite); closer to 1 the maps lose double precision.
inline constexpr double kMaxSpeed = 0.999999;

// Lorentz factor 1 / sqrt(1 - beta^2), for 0 <= beta < 1.
double lorentz_gamma(double beta);

// Checks that every component is finite and |beta| < kMaxSpeed. `field` names the input.
Status validate_velocity(const glm::dvec3& beta, const char* field = "velocity");

// Angle between viewing direction and motion, rest frame -> observer frame:
// cos theta' = (cos theta + beta) / (1 + beta cos theta).
double seen_angle(double theta_rest, double beta);
// Observer frame -> rest frame: cos theta = (cos theta' - beta) / (1 - beta cos theta').
double rest_angle(double theta_seen, double beta);

// Rest-frame viewing direction -> the direction the moving observer sees it in (world axes).
// Unit in, unit out. beta = 0 is the identity.
glm::dvec3 aberrate_to_observer(const glm::dvec3& n_rest, const glm::dvec3& beta);
// Observer viewing direction -> rest-frame viewing direction: the inverse of the above, the
// map a pixel uses to look up the static scene (the paper's T_mapping^-1).
glm::dvec3 aberrate_to_rest(const glm::dvec3& n_seen, const glm::dvec3& beta);

// Doppler factor D = nu_seen / nu_emitted for light seen along a direction:
// from the rest-frame direction, D = gamma (1 + beta . n); from the seen direction,
// D = 1 / (gamma (1 - beta . n')).
double doppler_from_rest(const glm::dvec3& n_rest, const glm::dvec3& beta);
double doppler_from_seen(const glm::dvec3& n_seen, const glm::dvec3& beta);

// Angle between two unit vectors, accurate for small angles (atan2 of |a x b| and a . b).
double angle_between(const glm::dvec3& a, const glm::dvec3& b);

}  // namespace terrell::physics
