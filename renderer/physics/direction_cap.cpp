// Terrell physics: caps of viewing directions and the pixels they reach (see direction_cap.h).
#include "renderer/physics/direction_cap.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <glm/gtc/constants.hpp>

#include "renderer/physics/cube.h"
#include "renderer/physics/relativity.h"

namespace terrell::physics {

namespace {

constexpr double kPi = glm::pi<double>();
// Caps this close to a hemisphere count as reaching the camera's plane.
constexpr double kHemisphereSlack = 1e-9;
// Sides of the spherical polygon that encloses a cap for cap_pixel_rect.
constexpr int kPolygonSides = 32;

// Any unit vector perpendicular to the unit vector a.
glm::dvec3 perpendicular(const glm::dvec3& a) {
  const glm::dvec3 helper =
      std::abs(a.x) < 0.9 ? glm::dvec3(1.0, 0.0, 0.0) : glm::dvec3(0.0, 1.0, 0.0);
  return glm::normalize(glm::cross(a, helper));
}

}  // namespace

bool cap_contains(const DirectionCap& cap, const glm::dvec3& dir) {
  return angle_between(cap.axis, dir) <= cap.radius + 1e-12;
}

std::optional<DirectionCap> box_direction_cap(const glm::dvec3& eye, const glm::dvec3& lo,
                                              const glm::dvec3& hi) {
  if (glm::all(glm::lessThanEqual(lo, eye)) && glm::all(glm::lessThanEqual(eye, hi))) {
    return std::nullopt;  // inside or on the box: it is seen all around
  }
  DirectionCap cap;
  cap.axis = glm::normalize(0.5 * (lo + hi) - eye);
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 corner((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
    cap.radius = std::max(cap.radius, angle_between(cap.axis, glm::normalize(corner - eye)));
  }
  if (!(cap.radius < 0.5 * kPi - kHemisphereSlack)) return std::nullopt;
  return cap;
}

DirectionCap aberrate_cap_to_observer(const DirectionCap& rest, const glm::dvec3& beta) {
  const double speed = glm::length(beta);
  if (speed == 0.0) return rest;
  // The plane of the rest axis and beta: directions there at signed angle psi from beta
  // (positive toward the axis's side), cos(psi) b_hat + sin(psi) e_perp.
  const glm::dvec3 b_hat = beta / speed;
  const double along = glm::clamp(glm::dot(rest.axis, b_hat), -1.0, 1.0);
  const glm::dvec3 off = rest.axis - along * b_hat;
  const glm::dvec3 e_perp = glm::length(off) > 1e-12 ? glm::normalize(off) : perpendicular(b_hat);
  const double psi_axis = std::atan2(glm::dot(rest.axis, e_perp), along);  // [0, pi]
  // Aberration moves a direction within its plane with beta, keeping its side: psi -> psi'
  // with |psi'| = seen_angle(|psi|), lifted to the real line so that it stays increasing.
  auto seen = [speed](double psi) {
    const double turns = std::floor((psi + kPi) / (2.0 * kPi));
    const double r = psi - 2.0 * kPi * turns;  // [-pi, pi)
    const double s = r >= 0.0 ? seen_angle(r, speed) : -seen_angle(-r, speed);
    return s + 2.0 * kPi * turns;
  };
  // The rest cap's diameter in that plane maps onto the observer cap's diameter.
  const double a = seen(psi_axis - rest.radius), b = seen(psi_axis + rest.radius);
  const double centre = 0.5 * (a + b);
  DirectionCap out;
  out.axis = glm::normalize(std::cos(centre) * b_hat + std::sin(centre) * e_perp);
  out.radius = std::min(0.5 * (b - a), kPi);
  return out;
}

double angle_to_face_rect(const glm::dvec3& dir, int face, double s0, double s1, double t0,
                          double t1) {
  const std::array<glm::dvec3, 4> corner = {
      face_direction_st(face, s0, t0), face_direction_st(face, s1, t0),
      face_direction_st(face, s1, t1), face_direction_st(face, s0, t1)};
  // Inside when on the same side of every edge's great circle as the rectangle's centre.
  const glm::dvec3 centre = face_direction_st(face, 0.5 * (s0 + s1), 0.5 * (t0 + t1));
  bool inside = true;
  for (int k = 0; k < 4; ++k) {
    const glm::dvec3 n = glm::cross(corner[static_cast<std::size_t>(k)],
                                    corner[static_cast<std::size_t>((k + 1) % 4)]);
    if (glm::dot(dir, n) * glm::dot(centre, n) < 0.0) inside = false;
  }
  if (inside) return 0.0;
  double best = kPi;
  for (int k = 0; k < 4; ++k) {
    const glm::dvec3& a = corner[static_cast<std::size_t>(k)];
    const glm::dvec3& b = corner[static_cast<std::size_t>((k + 1) % 4)];
    best = std::min({best, angle_between(dir, a), angle_between(dir, b)});
    // The nearest point of the edge's great circle, when it lies between the edge's ends.
    const glm::dvec3 n = glm::cross(a, b);
    if (glm::length(n) < 1e-15) continue;  // a degenerate edge: its ends are its points
    const glm::dvec3 nh = glm::normalize(n);
    const glm::dvec3 foot = dir - glm::dot(dir, nh) * nh;
    if (glm::length(foot) < 1e-15) continue;  // dir is a pole of the circle: ends are nearest
    const glm::dvec3 f = glm::normalize(foot);
    if (glm::dot(glm::cross(a, f), nh) >= 0.0 && glm::dot(glm::cross(f, b), nh) >= 0.0) {
      best = std::min(best, angle_between(dir, f));
    }
  }
  return best;
}

std::optional<PixelRect> cap_pixel_rect(const PerspectiveView& view, const DirectionCap& cap,
                                        double margin_px) {
  // Wholly outside one of the view's planes (its four sides and the camera's own plane, all
  // through the eye): no pixel sees into it. A cap is outside a plane through the eye when its
  // axis is farther than its radius beyond it: dot(axis, inward unit normal) < -sin(radius).
  const glm::dvec3 local_axis = glm::conjugate(view.orientation) * cap.axis;
  const double ty = std::tan(0.5 * view.fov_y);
  const double tx = ty * static_cast<double>(view.width) / view.height;
  const std::array<glm::dvec3, 5> inward = {
      glm::dvec3(0.0, 0.0, -1.0), glm::normalize(glm::dvec3(-1.0, 0.0, -tx)),
      glm::normalize(glm::dvec3(1.0, 0.0, -tx)), glm::normalize(glm::dvec3(0.0, -1.0, -ty)),
      glm::normalize(glm::dvec3(0.0, 1.0, -ty))};
  if (cap.radius < 0.5 * kPi) {
    for (const glm::dvec3& n : inward) {
      if (glm::dot(local_axis, n) < -std::sin(cap.radius)) return PixelRect{};
    }
  }
  if (!(cap.radius < 0.5 * kPi - kHemisphereSlack)) return std::nullopt;
  // The regular spherical polygon whose inscribed circle is the cap's rim:
  // tan(inradius) = tan(circumradius) cos(pi / n).
  const double circum = std::atan(std::tan(cap.radius) / std::cos(kPi / kPolygonSides));
  if (!(circum < 0.5 * kPi - kHemisphereSlack)) return std::nullopt;
  const glm::dvec3 e1 = perpendicular(cap.axis), e2 = glm::cross(cap.axis, e1);
  glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (int k = 0; k < kPolygonSides; ++k) {
    const double theta = 2.0 * kPi * k / kPolygonSides;
    const glm::dvec3 v = std::cos(circum) * cap.axis +
                         std::sin(circum) * (std::cos(theta) * e1 + std::sin(theta) * e2);
    // Every vertex strictly in front: the polygon (their spherical hull) is then in front too,
    // and its picture is the convex polygon of the vertices' pixels.
    const glm::dvec3 local = glm::conjugate(view.orientation) * v;
    if (!(local.z < -1e-9)) return std::nullopt;
    const auto p = project_to_pixel(view, v);
    if (!p) return std::nullopt;
    lo = glm::min(lo, *p);
    hi = glm::max(hi, *p);
  }
  auto clip = [](double x, int size) {
    return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(size)));
  };
  PixelRect r;
  r.x0 = clip(std::floor(lo.x - margin_px), view.width);
  r.x1 = clip(std::ceil(hi.x + margin_px), view.width);
  r.y0 = clip(std::floor(lo.y - margin_px), view.height);
  r.y1 = clip(std::ceil(hi.y + margin_px), view.height);
  if (r.empty()) r = PixelRect{};
  return r;
}

}  // namespace terrell::physics
