// Terrell GL tests: measures of what a frame shows on the sky: a spot's centroid, the sub-pixel
// outline of a shape, and the circle on the sky that fits an outline.
#pragma once

#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/image/image.h"
#include "renderer/physics/camera.h"
#include "renderer/physics/projection.h"

namespace terrell::testing {

// Linear-intensity-weighted centroid (green channel) of the frame in a square window of
// `radius` pixels around `around`, in pixels; *mass the summed intensity.
glm::dvec2 measured_centroid(const image::Image8& img, const glm::dvec2& around, int radius,
                             double* mass);

// Sub-pixel edge points of a linear frame (green channel): where it crosses 1/2 between
// neighbouring pixel centres, along rows and columns, as directions of `sky`.
std::vector<glm::dvec3> sky_edge_points(const image::ImageF& img, const physics::SkyView& sky);

// The circle on the sky through `points`: its unit centre c and angular radius rho (least
// squares plane n . c = cos rho: c is the covariance's eigenvector of smallest eigenvalue), and
// the points' angular distances from it, rms and largest (radians).
struct SkyCircle {
  glm::dvec3 centre{0.0};
  double rho = 0.0, rms = 0.0, worst = 0.0;
};
SkyCircle fit_sky_circle(const std::vector<glm::dvec3>& points);

// The centroid, in pixels, of the sub-pixel samples (8 x 8 a pixel) in a window of `radius`
// pixels around `around` whose seen direction `covered` accepts; (-1, -1) when none is.
glm::dvec2 coverage_centroid(const physics::PerspectiveView& view, const glm::dvec2& around,
                             int radius, const std::function<bool(const glm::dvec3&)>& covered);

// The circle a rest-frame circle (unit centre, angular radius rho) becomes for an observer moving
// with beta: aberration maps circles to circles, so it is the circle through the images of the
// diameter in the plane of the motion (centre and rho of the result; rms and worst 0).
SkyCircle aberrated_circle(const glm::dvec3& centre, double rho, const glm::dvec3& beta);

// CIE 1960 (u, v) of a linear sRGB pixel, and of a blackbody at t kelvin (the renderer's own
// colour matching functions: where its Doppler colour model puts the Planckian locus).
glm::dvec2 uv_of_rgb(const float* rgb);
glm::dvec2 uv_of_blackbody(double t);

}  // namespace terrell::testing
