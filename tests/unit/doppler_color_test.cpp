// Terrell physics: the Doppler colour model against the three requirements of docs/physics.md
// ("Doppler colour") and against colorimetry computed here from the formulas (Planck, CIE 1960
// uv).
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/physics/doppler_color.h"
#include "renderer/physics/relativity.h"

namespace terrell::physics {
namespace {

glm::dvec2 uv_of_blackbody(double t) {
  return cie1960_uv(xyz_of([&](double l) { return planck(l, t); }));
}

TEST(DopplerColor, PlanckMatchesKnownValues) {
  // Wien's displacement law: the peak of B_lambda at 5800 K is near 2.897771955e6 / 5800 nm.
  double best = 0.0, best_l = 0.0;
  for (double l = 300.0; l < 800.0; l += 0.5) {
    if (planck(l, 5800.0) > best) best = planck(l, 5800.0), best_l = l;
  }
  EXPECT_NEAR(best_l, 2.897771955e6 / 5800.0, 1.0);
  // The Doppler identity the model rests on: D^5 B(lambda D, T) = B(lambda, D T).
  for (double d : {0.3, 1.7, 4.359}) {
    for (double l : {400.0, 550.0, 700.0}) {
      EXPECT_NEAR(std::pow(d, 5) * planck(l * d, 6500.0) / planck(l, d * 6500.0), 1.0, 1e-12);
    }
  }
}

TEST(DopplerColor, ColourMatchingTableIsTheCies) {
  // y-bar is 1 at 555 nm (the table's value there); the equal-energy spectrum is at (1/3, 1/3).
  EXPECT_NEAR(cie_xyz_bar(555.0).y, 1.0, 1e-12);
  EXPECT_EQ(cie_xyz_bar(300.0), glm::dvec3(0.0));
  const glm::dvec3 e = xyz_of([](double) { return 1.0; });
  EXPECT_NEAR(e.x / (e.x + e.y + e.z), 1.0 / 3.0, 1e-3);
  EXPECT_NEAR(e.y / (e.x + e.y + e.z), 1.0 / 3.0, 1e-3);
  // D65 (linear sRGB white) lies 0.0032 above the Planckian locus at its correlated colour
  // temperature, 6504 K (CIE 15: its Duv).
  const glm::dvec2 d65 = cie1960_uv(xyz_from_linear_srgb({1.0, 1.0, 1.0}));
  const glm::dvec2 locus = cie1960_uv(xyz_of([](double l) { return planck(l, 6504.0); }));
  EXPECT_NEAR(glm::length(d65 - locus), 0.0032, 3e-4);
  const glm::dvec3 back = xyz_from_linear_srgb(linear_srgb_from_xyz({0.3, 0.5, 0.2}));
  EXPECT_NEAR(back.y, 0.5, 1e-6);
}

TEST(DopplerColor, IdentityAtDEqualsOne) {
  for (double t : {3000.0, 6500.0, 10000.0}) {
    const DopplerColorModel m(t);
    const glm::dmat3 a = m.matrix(1.0);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(a[i][j], i == j ? 1.0 : 0.0, 1e-12);
    }
  }
}

TEST(DopplerColor, WeightsArePartitionOfUnity) {
  for (double l = 10.0; l < 20000.0; l *= 1.1) {
    const glm::dvec3 w = DopplerColorModel::weights(l);
    EXPECT_NEAR(w.r + w.g + w.b, 1.0, 1e-12);
    EXPECT_GE(w.g, -1e-12);
  }
}

// A white diffuse surface under a blackbody illuminant at T has the illuminant's colour; seen at
// Doppler factor D it must have the chromaticity of a blackbody at D T.
TEST(DopplerColor, WhiteUnderBlackbodyIsSeenAsBlackbodyAtDT) {
  for (double t : {4000.0, 6500.0}) {
    const DopplerColorModel m(t);
    const glm::dvec3 white = 0.8 * m.illuminant_rgb();  // a grey-white surface: any albedo
    for (double d : {0.25, 0.5, 0.8, 1.25, 2.0, 4.359}) {
      const glm::dvec3 seen = m.matrix(d) * white;
      const glm::dvec2 uv = cie1960_uv(xyz_from_linear_srgb(seen));
      const glm::dvec2 expect = uv_of_blackbody(d * t);
      EXPECT_LT(glm::length(uv - expect), 0.002) << "T " << t << " D " << d;
      EXPECT_LT(glm::length(uv - expect), 1e-6) << "the model is exact up to rounding";
    }
  }
}

TEST(DopplerColor, LinearInRgbAndBlueshiftAhead) {
  const DopplerColorModel m(6500.0);
  const glm::dvec3 a(0.2, 0.5, 0.1), b(0.7, 0.1, 0.3);
  const glm::dmat3 s = m.matrix(1.8);
  const glm::dvec3 lhs = s * (2.0 * a + 3.0 * b), rhs = 2.0 * (s * a) + 3.0 * (s * b);
  EXPECT_LT(glm::length(lhs - rhs), 1e-12);
  // Approaching (D > 1) moves white toward blue, receding toward red.
  const glm::dvec3 w = m.illuminant_rgb();
  const glm::dvec3 ahead = m.matrix(1.5) * w, behind = m.matrix(1 / 1.5) * w;
  EXPECT_GT(ahead.b / ahead.r, w.b / w.r);
  EXPECT_LT(behind.b / behind.r, w.b / w.r);
}

TEST(DopplerColor, TableSpansLogD) {
  const DopplerColorModel m(6500.0);
  const DopplerTable t = make_doppler_table(m, 0.1, 10.0, 33);
  ASSERT_EQ(t.matrices.size(), 33u);
  EXPECT_NEAR(t.log_d_min, std::log(0.1), 1e-15);
  const glm::mat3 mid = t.matrices[16];  // D = 1
  EXPECT_NEAR(mid[0][0], 1.0f, 1e-5f);
  EXPECT_NEAR(mid[1][0], 0.0f, 1e-5f);
}

// The CIE 1931 2-degree colour-matching functions as Debian's colord-data ships them (5 nm,
// 360-830 nm), read here by the test's own parser: the test's colorimetry does not share the
// renderer's table code.
struct CmfTable {
  double start = 0.0, step = 0.0;
  std::vector<glm::dvec3> rows;
};

CmfTable read_cmf(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  CmfTable t;
  double end = 0.0;
  int bands = 0;
  std::vector<double> values;
  bool data = false;
  while (in >> word) {
    if (word == "SPECTRAL_START_NM") in >> t.start;
    if (word == "SPECTRAL_END_NM") in >> end;
    if (word == "SPECTRAL_BANDS") in >> bands;
    if (word == "END_DATA") break;
    if (data) values.push_back(std::stod(word));
    if (word == "BEGIN_DATA") data = true;
  }
  if (bands < 2 || values.size() != static_cast<std::size_t>(3 * bands)) return t;
  t.step = (end - t.start) / (bands - 1);
  for (int i = 0; i < bands; ++i) {
    t.rows.emplace_back(values[static_cast<std::size_t>(i)],
                        values[static_cast<std::size_t>(bands + i)],
                        values[static_cast<std::size_t>(2 * bands + i)]);
  }
  return t;
}

// The chromaticity of a blackbody from the table alone: the 5 nm samples summed.
glm::dvec2 table_uv_of_blackbody(const CmfTable& t, double temperature) {
  glm::dvec3 xyz(0.0);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    xyz += planck(t.start + t.step * static_cast<double>(i), temperature) * t.rows[i];
  }
  return cie1960_uv(xyz);
}

// A white surface under a blackbody at T, seen at Doppler factor D, lands on the Planckian locus
// at D T as the CIE's own tables draw it, from 1,500 K to 40,000 K.
TEST(DopplerColor, WhiteLandsOnTheTablesLocus) {
  const CmfTable t = read_cmf(TERRELL_CIE1931_CMF);
  ASSERT_EQ(t.rows.size(), 95u) << "read " << TERRELL_CIE1931_CMF;
  ASSERT_EQ(t.step, 5.0);
  double worst = 0.0;
  for (double temperature : {1500.0, 2500.0, 4000.0, 6500.0, 10000.0, 20000.0, 40000.0}) {
    const DopplerColorModel m(temperature);
    for (double d : {0.25, 0.53, 0.8, 1.0, 1.25, 2.0, 4.0}) {
      const double seen_t = d * temperature;
      if (seen_t < 1500.0 || seen_t > 40000.0) continue;
      const glm::dvec2 uv = cie1960_uv(xyz_from_linear_srgb(m.matrix(d) * m.illuminant_rgb()));
      const double duv = glm::length(uv - table_uv_of_blackbody(t, seen_t));
      worst = std::max(worst, duv);
      EXPECT_LT(duv, 5e-4) << "T " << temperature << " K seen at D " << d;
    }
  }
  std::printf("[ Planckian locus ] worst uv distance %.6f\n", worst);
}

}  // namespace
}  // namespace terrell::physics
