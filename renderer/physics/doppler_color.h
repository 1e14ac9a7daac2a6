// Terrell physics: the Doppler colour model (docs/physics.md, "Doppler colour"). GLM only.
//
// The scene's lights are taken to be blackbodies at the illuminant temperature T, so a pixel's
// linear sRGB colour c is read as the spectrum
//     L(lambda) = sum_k a_k w_k(lambda) B(lambda, T),   a = M^-1 c,
// where w_r, w_g, w_b are smooth weights that sum to 1 at every wavelength (red beyond the
// visible band's long end, blue beyond its short end: what the scene "does" outside the
// visible band) and M is the 3x3 matrix that makes the reading exact at D = 1. A Doppler
// factor D shifts the spectrum as L'(lambda') = D * L(lambda' * D) — the spectral shift with
// the integrated radiance kept; the searchlight effect multiplies by D^4 on top, giving the
// spectral power law D^5 L(lambda' D). Projected back to linear sRGB through the CIE 1931
// observer, the model is one 3x3 matrix per D, and it meets the three requirements:
//   - D = 1 returns the input colour exactly (A(1) = M M^-1 = I);
//   - a white surface under the illuminant (c = rgb of B(T)) has L = B(T), and since
//     D^5 B(lambda D, T) = B(lambda, D T) it is seen with exactly the colour of B(D T);
//   - it is linear in the input RGB for a fixed D (tabulated over log D for shaders).
// Colour matching functions: the CIE 1931 2-degree tables (cie1931.h, 5 nm, linear between);
// integration 360-830 nm in 1 nm steps.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "renderer/physics/cie1931.h"

namespace terrell::physics {

// Planck's law: spectral radiance per wavelength, W sr^-1 m^-3 (lambda in nanometres, T in K).
double planck(double lambda_nm, double temperature_k);

// XYZ <-> linear sRGB (D65).
glm::dvec3 linear_srgb_from_xyz(const glm::dvec3& xyz);
glm::dvec3 xyz_from_linear_srgb(const glm::dvec3& rgb);

// CIE 1960 UCS chromaticity (u, v) of an XYZ colour.
glm::dvec2 cie1960_uv(const glm::dvec3& xyz);

// XYZ of a spectrum given as a function of wavelength (nm).
template <class Spectrum>
glm::dvec3 xyz_of(const Spectrum& spectrum) {
  glm::dvec3 xyz(0.0);
  for (int l = 360; l <= 830; ++l) xyz += spectrum(static_cast<double>(l)) * cie_xyz_bar(l);
  return xyz;
}

class DopplerColorModel {
 public:
  explicit DopplerColorModel(double illuminant_k = 6500.0);

  double illuminant_k() const { return t_; }
  // Linear sRGB -> linear sRGB for Doppler factor d (> 0), without the searchlight factor D^4.
  // Column-major glm matrix: seen = matrix(d) * rest.
  glm::dmat3 matrix(double d) const;
  // The basis weights w_r, w_g, w_b at lambda (nm); they sum to 1.
  static glm::dvec3 weights(double lambda_nm);
  // Linear sRGB of the illuminant B(T) itself, scaled so that its luminance Y is 1.
  glm::dvec3 illuminant_rgb() const { return white_; }

 private:
  glm::dvec3 project(double d, int k) const;  // linear sRGB of D * w_k(lambda D) B(lambda D, T)
  double t_;
  double scale_;      // 1 / Y of B(T): keeps numbers near 1
  glm::dmat3 m_inv_;  // inverse of the D = 1 projection
  glm::dvec3 white_;
};

// The model tabulated over log D (for a 1-D texture in a shader): n matrices from
// d_min to d_max, evenly spaced in log D.
struct DopplerTable {
  double log_d_min = 0.0, log_d_max = 0.0;
  std::vector<glm::mat3> matrices;
};
DopplerTable make_doppler_table(const DopplerColorModel& model, double d_min, double d_max, int n);

}  // namespace terrell::physics
