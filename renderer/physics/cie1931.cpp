// Terrell physics: the CIE 1931 colour-matching table (see cie1931.h).
#include "renderer/physics/cie1931.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace terrell::physics {

namespace {

struct Table {
  CmfRange range;
  std::vector<glm::dvec3> rows;
};

// The .cmf text: SPECTRAL_START_NM, SPECTRAL_END_NM, SPECTRAL_BANDS, then between BEGIN_DATA and
// END_DATA three lines of SPECTRAL_BANDS numbers (x-bar, y-bar, z-bar). The text is built in, so a
// table that does not read is a broken build: it aborts rather than colour every frame wrong.
Table parse(const char* text) {
  std::istringstream in(text);
  std::string word;
  Table t;
  int bands = 0;
  std::vector<double> values;
  bool data = false;
  while (in >> word) {
    if (word == "SPECTRAL_START_NM") in >> t.range.first;
    if (word == "SPECTRAL_END_NM") in >> t.range.last;
    if (word == "SPECTRAL_BANDS") in >> bands;
    if (word == "END_DATA") break;
    if (data) values.push_back(std::strtod(word.c_str(), nullptr));
    if (word == "BEGIN_DATA") data = true;
  }
  if (bands < 2 || values.size() != static_cast<std::size_t>(3 * bands) ||
      !(t.range.last > t.range.first)) {
    std::abort();
  }
  t.range.step = (t.range.last - t.range.first) / (bands - 1);
  const auto n = static_cast<std::size_t>(bands);
  for (std::size_t i = 0; i < n; ++i)
    t.rows.emplace_back(values[i], values[n + i], values[2 * n + i]);
  return t;
}

const Table& table() {
  static const Table t = parse(detail::kCie1931CmfText);
  return t;
}

}  // namespace

glm::dvec3 cie_xyz_bar(double l) {
  const Table& t = table();
  const double at = (l - t.range.first) / t.range.step;
  if (!(at >= 0.0) || at > static_cast<double>(t.rows.size() - 1)) return glm::dvec3(0.0);
  const auto i = static_cast<std::size_t>(at);
  if (i + 1 >= t.rows.size()) return t.rows.back();
  const double f = at - static_cast<double>(i);
  return t.rows[i] * (1.0 - f) + t.rows[i + 1] * f;
}

CmfRange cie_cmf_range() { return table().range; }

}  // namespace terrell::physics
