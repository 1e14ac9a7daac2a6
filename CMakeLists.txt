# Terrell: headless special-relativistic rendering (Weiskopf 1999), as a CLI and an HTTP service.
cmake_minimum_required(VERSION 3.25)
project(terrell VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(TERRELL_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(TERRELL_WITH_OSMESA "Build the OSMesa context backend (Mesa removed OSMesa in 25.1)" ON)
option(TERRELL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TERRELL_E2E_TESTS "Build the end-to-end tests (tests/e2e) with the other tests" ON)
option(TERRELL_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; everything gets ASan+UBSan)" OFF)

# A file's text as a C++ raw string literal R"<delim>(...)<delim>" into <out_var>, for files
# built into the program (the OpenAPI document, the viewer). A change to the file re-runs the
# configure step; a file holding the literal's closing sequence is an error.
function(terrell_raw_string out_var file delim)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  file(READ ${file} text)
  string(FIND "${text}" ")${delim}\"" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "${file} contains the raw string delimiter )${delim}\"")
  endif()
  set(${out_var} "R\"${delim}(${text})${delim}\"" PARENT_SCOPE)
endfunction()

# Warnings for our own targets only; call terrell_warnings(<target>) in each folder.
function(terrell_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
                                           -Wnull-dereference -Wdouble-promotion -Wformat=2)
  # GCC 12 at -O3 reports a false -Wrestrict inside std::string's operator+ (GCC bug 105329).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(TERRELL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
# Debian's OpenImageIOConfig.cmake names /usr/include/opencv4, which only exists with OpenCV's
# dev package: use the pkg-config file instead.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(nlohmann_json REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS EGL)
find_package(Threads REQUIRED)

if(TERRELL_WITH_OSMESA)
  find_path(OSMESA_INCLUDE_DIR GL/osmesa.h)
  if(NOT OSMESA_INCLUDE_DIR)
    message(STATUS "GL/osmesa.h not found: building without the OSMesa backend")
    set(TERRELL_WITH_OSMESA OFF)
  endif()
endif()

if(TERRELL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TERRELL_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  # Coverage for libFuzzer and the sanitizers on every target; main() comes from the fuzz targets.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(renderer)
add_subdirectory(api)
add_subdirectory(service)

if(TERRELL_BUILD_TESTS)
  find_package(ZLIB REQUIRED)  # the PNG tests read row filters out of IDAT
  enable_testing()
  add_subdirectory(tests)
endif()
if(TERRELL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
