// Terrell physics: caps of viewing directions (every unit direction within an angle of an
// axis) and the output pixels a cap can reach. A box seen from outside lies within a cap of
// rest-frame directions; aberration maps caps onto caps (it is a conformal map of the sphere
// of directions: circles stay circles), so the box is seen within a cap of observer-frame
// directions, and a perspective camera shows that cap inside a pixel rectangle. The renderer
// looks the face atlas up only inside that rectangle: outside it no pixel can see the scene.
// Directions are unit vectors in world axes (relativity.h's viewing directions); angles in
// radians; pixels as camera.h (x right, y down, (0, 0) the top-left corner). GLM only.
#pragma once

#include <optional>

#include <glm/glm.hpp>

#include "renderer/physics/camera.h"

namespace terrell::physics {

struct DirectionCap {
  glm::dvec3 axis{0.0, 0.0, -1.0};  // unit
  double radius = 0.0;              // angular radius, radians, in [0, pi)
  bool operator==(const DirectionCap&) const = default;
};

// True when dir (unit) is within the cap's radius of its axis (up to rounding of 1e-12 rad).
bool cap_contains(const DirectionCap& cap, const glm::dvec3& dir);

// A cap holding the direction from `eye` to every point of the box [lo, hi] (world): about the
// box centre's direction, out to its farthest corner (a cap under 90 degrees is convex on the
// sphere, so holding the corners it holds the whole box). nullopt when the eye is inside or on
// the box, or its corners are not all within 90 degrees of the centre's direction.
std::optional<DirectionCap> box_direction_cap(const glm::dvec3& eye, const glm::dvec3& lo,
                                              const glm::dvec3& hi);

// The observer-frame image of a rest-frame cap for an observer moving with velocity beta
// (|beta| < 1): exactly the cap that aberrate_to_observer maps the rest cap onto. The image is
// symmetric about the plane of the rest axis and beta, so it is found from where that plane's
// great circle crosses the rest cap's rim, mapped by the one-dimensional aberration seen_angle.
DirectionCap aberrate_cap_to_observer(const DirectionCap& rest, const glm::dvec3& beta);

// The least angle between the unit direction `dir` and any direction through the rectangle
// [s0, s1] x [t0, t1] of face `face`'s plane (cube.h's s, t): 0 when dir passes through it. The
// rectangle's directions form a convex spherical quadrilateral whose edges are great circles,
// so this is the distance to its nearest edge arc when dir is outside.
double angle_to_face_rect(const glm::dvec3& dir, int face, double s0, double s1, double t0,
                          double t1);

// Pixels [x0, x1) x [y0, y1) (camera.h's pixel coordinates, whole pixels).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  long long area() const { return empty() ? 0 : static_cast<long long>(x1 - x0) * (y1 - y0); }
};

// The whole pixels whose centre's viewing direction can lie in the cap, grown by margin_px on
// every side and clipped to the image (empty when the cap lies wholly beyond one of the view's
// side planes or behind the camera). nullopt when
// the cap reaches to or behind the camera's plane, where its picture is unbounded: then every
// pixel may see it. Exact up to the margin: the cap is enclosed in a 32-sided spherical polygon
// whose edges are great circles, which a perspective camera shows as straight lines.
std::optional<PixelRect> cap_pixel_rect(const PerspectiveView& view, const DirectionCap& cap,
                                        double margin_px = 1.0);

}  // namespace terrell::physics
