// Terrell physics: bodies moving with constant velocity through the world frame, seen by an
// observer event (docs/physics.md, "Moving bodies"). Units c = 1: times in metres of light
// travel. GLM only: no GL, no I/O. A body's velocity is checked as an observer's is
// (validate_velocity, relativity.h).
//
// A moving body's geometry is its shape in its own rest frame; its pose places its origin at
// world time 0. In the world frame the body is Lorentz-contracted along u about that origin
// and every point then moves as x(t) = x0 + u t. The observer at event (t_obs, x_obs) receives
// light a point sent at the retarded time t_e < t_obs with |x(t_e) - x_obs| = t_obs - t_e.
#pragma once

#include <glm/glm.hpp>

namespace terrell::physics {

// The offset of a point from the body's origin, as the world frame measures it at one instant:
// its component along u shrinks by 1 / gamma_u. u = 0 is the identity.
glm::dvec3 contract(const glm::dvec3& offset, const glm::dvec3& u);

// The light-travel time tau = t_obs - t_e >= 0 from a point that is at `present` (relative to
// the eye) at t_obs and moves with u (|u| < 1): the non-negative root of
// tau^2 (1 - u^2) + 2 tau (present . u) - |present|^2 = 0, in a form that keeps its digits for
// either sign of present . u.
double light_travel_time(const glm::dvec3& present, const glm::dvec3& u);

// Where the eye sees a point of a moving body: its world position at the retarded time.
struct RetardedPoint {
  glm::dvec3 position{0.0};  // world, at t_e
  double emitted_at = 0.0;   // t_e
  double distance = 0.0;     // t_obs - t_e = |position - x_obs|
};
// `x0` is the point's world position at t = 0 (contraction applied), u its velocity.
RetardedPoint retarded_point(const glm::dvec3& x0, const glm::dvec3& u, double t_obs,
                             const glm::dvec3& x_obs);

// The frequency ratio nu_obs / nu_emit for light from a source moving with u, seen by an
// observer moving with beta, n the unit viewing direction (eye toward the source, world frame):
// gamma_beta (1 + beta . n) / (gamma_u (1 + u . n)). u = 0 gives doppler_from_rest.
double doppler_moving(const glm::dvec3& n, const glm::dvec3& beta, const glm::dvec3& u);
// The source's part of it, 1 / (gamma_u (1 + u . n)): what a moving body's texels carry.
double source_factor(const glm::dvec3& n, const glm::dvec3& u);

// An axis-aligned box (world, at t = 0, contraction applied) of a body moving with u: a box that
// holds every point's retarded position as seen from x_obs at t_obs. tau is convex in the
// present position, so its largest value on the box is at a corner; each retarded point lies
// on the segment from its present position back along u by at most that.
struct Box {
  glm::dvec3 min{0.0}, max{0.0};
};
Box retarded_bounds(const Box& at_zero, const glm::dvec3& u, double t_obs, const glm::dvec3& x_obs);

}  // namespace terrell::physics
