# The CIE 1931 2-degree colour-matching functions at 5 nm, from Debian's colord-data (found here,
# built into the library as text; scripts/setup.sh installs the package).
find_file(TERRELL_CIE1931_CMF CIE1931-2deg-XYZ.cmf PATHS /usr/share/colord/cmf NO_DEFAULT_PATH)
if(NOT TERRELL_CIE1931_CMF)
  message(FATAL_ERROR "CIE1931-2deg-XYZ.cmf not found in /usr/share/colord/cmf: apt-get install "
                      "colord-data (scripts/setup.sh installs it)")
endif()
# Special relativity and sphere geometry. Depends on GLM only: no GL, no I/O.
terrell_raw_string(TERRELL_CMF_LITERAL ${TERRELL_CIE1931_CMF} terrell_cmf)
set(TERRELL_CMF_CPP ${CMAKE_CURRENT_BINARY_DIR}/cie1931_text.cpp)
file(CONFIGURE OUTPUT ${TERRELL_CMF_CPP} @ONLY CONTENT
"// Generated from colord-data's CIE1931-2deg-XYZ.cmf by renderer/physics/CMakeLists.txt.
#include \"renderer/physics/cie1931.h\"

namespace terrell::physics::detail {
const char* const kCie1931CmfText = @TERRELL_CMF_LITERAL@;
}  // namespace terrell::physics::detail
")
add_library(terrell_physics STATIC relativity.cpp cie1931.cpp ${TERRELL_CMF_CPP} cube.cpp sphere_mesh.cpp face_atlas.cpp sky_tiles.cpp direction_cap.cpp frustum.cpp camera.cpp doppler_color.cpp motion.cpp
            projection.cpp star_field.cpp)
target_link_libraries(terrell_physics PUBLIC terrell_core glm::glm)
terrell_warnings(terrell_physics)
