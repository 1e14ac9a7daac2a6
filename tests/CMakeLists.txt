# Tests: GL-free unit tests (tests/unit) and tests with a real headless context (tests/gl).
find_package(GTest REQUIRED)
# One ctest test per GoogleTest suite (why: tests/cmake/gtest_suites.cmake).
include(cmake/gtest_suites.cmake)

# Where the third-party conformance scenes live: the TERRELL_SCENES_DIR environment variable
# wins at run time; this is the default (a user's clone may lack it; those tests then skip).
set(TERRELL_SCENES_DIR "${PROJECT_SOURCE_DIR}/../shared/scenes" CACHE PATH "Conformance glTF corpus")

add_library(terrell_testsupport STATIC support/test_support.cpp support/http_client.cpp
                                       support/zero_png.cpp)
target_link_libraries(terrell_testsupport PUBLIC terrell_core GTest::gtest PRIVATE ZLIB::ZLIB)
target_compile_definitions(terrell_testsupport PUBLIC
  TERRELL_DEFAULT_SCENES_DIR="${TERRELL_SCENES_DIR}"
  TERRELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TERRELL_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output")
terrell_warnings(terrell_testsupport)

# The test executables' own code builds at -O1 (about a third faster to compile than -O2; the
# libraries they test keep the tree's flags). A subdirectory takes the flags as they are here;
# the measurement tools below keep -O2.
set(terrell_tree_flags "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
string(REPLACE "-O2" "-O1" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
add_subdirectory(unit)
add_subdirectory(gl)
# The e2e tests drive the program from outside: the sanitized tree leaves them out and runs the
# plain tree's against its sanitized program (scripts/sanitize.sh, tests/e2e/terrell_binary.h).
if(TERRELL_E2E_TESTS)
  add_subdirectory(e2e)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "${terrell_tree_flags}")

# The viewer page in headless Chromium (tests/browser/viewer_test.py): Debian's python3, which
# has python3-selenium (a pyenv or venv python on PATH would not). 77 = skipped (no browser).
add_test(NAME Viewer.BrowserLoadsRendersUploadsBatchesAndShowsProblems
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_test.py
                 --terrell $<TARGET_FILE:terrell> --out ${CMAKE_BINARY_DIR}/test-output/viewer)
set_tests_properties(Viewer.BrowserLoadsRendersUploadsBatchesAndShowsProblems PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)

# Measurement tools (not tests): the sphere interpolation-error table.
add_executable(terrell_sphere_error tools/sphere_error.cpp)
target_link_libraries(terrell_sphere_error PRIVATE terrell_physics)
terrell_warnings(terrell_sphere_error)

# The llvmpipe race's reproducer (not a test; see tests/tools/llvmpipe_race.cpp).
add_executable(terrell_llvmpipe_race tools/llvmpipe_race.cpp)
target_link_libraries(terrell_llvmpipe_race PRIVATE terrell_context terrell_gl Threads::Threads)
terrell_warnings(terrell_llvmpipe_race)

# The benchmark (not a test; see tests/bench/terrell_bench.cpp for the command).
add_executable(terrell_bench bench/terrell_bench.cpp bench/markdown_report.cpp
  bench/side_by_side.cpp bench/http_bench.cpp bench/sequence_bench.cpp)
target_link_libraries(terrell_bench PRIVATE terrell_pipeline terrell_context terrell_scene terrell_image
                      terrell_testsupport)
# The http section runs the service beside it in the build tree.
target_compile_definitions(terrell_bench PRIVATE TERRELL_BINARY="$<TARGET_FILE:terrell>")
add_dependencies(terrell_bench terrell)
terrell_warnings(terrell_bench)
