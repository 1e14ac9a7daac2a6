// Terrell physics: the CIE 1931 2-degree standard observer's colour-matching functions, from the
// CIE's tables (5 nm, 360-830 nm) as Debian's colord-data ships them, built into the library
// (renderer/physics/CMakeLists.txt). GLM only: no GL, no I/O.
#pragma once

#include <glm/glm.hpp>

namespace terrell::physics {

// x-bar, y-bar, z-bar at lambda (nm): the table's values at its 5 nm steps, linear between them,
// 0 outside 360-830 nm.
glm::dvec3 cie_xyz_bar(double lambda_nm);

// The table's first and last wavelength (nm) and its step.
struct CmfRange {
  double first = 0.0, last = 0.0, step = 0.0;
};
CmfRange cie_cmf_range();

namespace detail {
extern const char* const kCie1931CmfText;  // the .cmf file (CGATS text), generated
}  // namespace detail

}  // namespace terrell::physics
