// Terrell physics: Doppler colour model (see doppler_color.h).
#include "renderer/physics/doppler_color.h"

#include <cmath>

namespace terrell::physics {

double planck(double lambda_nm, double temperature_k) {
  constexpr double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
  const double l = lambda_nm * 1e-9;
  const double x = h * c / (l * k * temperature_k);
  if (x > 700.0) return 0.0;  // exp overflows; the radiance is 0 to double precision
  return 2.0 * h * c * c / (l * l * l * l * l) / std::expm1(x);
}

namespace {

double logistic(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

glm::dvec3 linear_srgb_from_xyz(const glm::dvec3& v) {
  return {3.2404542 * v.x - 1.5371385 * v.y - 0.4985314 * v.z,
          -0.9692660 * v.x + 1.8760108 * v.y + 0.0415560 * v.z,
          0.0556434 * v.x - 0.2040259 * v.y + 1.0572252 * v.z};
}

glm::dvec3 xyz_from_linear_srgb(const glm::dvec3& c) {
  return {0.4124564 * c.r + 0.3575761 * c.g + 0.1804375 * c.b,
          0.2126729 * c.r + 0.7151522 * c.g + 0.0721750 * c.b,
          0.0193339 * c.r + 0.1191920 * c.g + 0.9503041 * c.b};
}

glm::dvec2 cie1960_uv(const glm::dvec3& xyz) {
  const double d = xyz.x + 15.0 * xyz.y + 3.0 * xyz.z;
  return {4.0 * xyz.x / d, 6.0 * xyz.y / d};
}

glm::dvec3 DopplerColorModel::weights(double l) {
  // Smooth steps at 490 nm (blue | green) and 590 nm (green | red), 15 nm wide.
  const double b = 1.0 - logistic((l - 490.0) / 15.0);
  const double r = logistic((l - 590.0) / 15.0);
  return {r, 1.0 - r - b, b};
}

glm::dvec3 DopplerColorModel::project(double d, int k) const {
  const glm::dvec3 xyz = xyz_of([&](double l) {
    const double e = l * d;  // the wavelength that was emitted
    return d * weights(e)[k] * planck(e, t_) * scale_;
  });
  return linear_srgb_from_xyz(xyz);
}

DopplerColorModel::DopplerColorModel(double illuminant_k) : t_(illuminant_k), scale_(1.0) {
  scale_ = 1.0 / xyz_of([&](double l) { return planck(l, t_); }).y;
  glm::dmat3 m;
  for (int k = 0; k < 3; ++k) m[k] = project(1.0, k);  // column k: the colour of basis spectrum k
  m_inv_ = glm::inverse(m);
  white_ = m[0] + m[1] + m[2];  // the weights sum to 1: the basis adds up to B(T)
}

glm::dmat3 DopplerColorModel::matrix(double d) const {
  glm::dmat3 shifted;
  for (int k = 0; k < 3; ++k) shifted[k] = project(d, k);
  return shifted * m_inv_;
}

DopplerTable make_doppler_table(const DopplerColorModel& model, double d_min, double d_max, int n) {
  DopplerTable t;
  t.log_d_min = std::log(d_min);
  t.log_d_max = std::log(d_max);
  for (int i = 0; i < n; ++i) {
    const double s = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    t.matrices.emplace_back(model.matrix(std::exp(t.log_d_min + s * (t.log_d_max - t.log_d_min))));
  }
  return t;
}

}  // namespace terrell::physics
