# Tests with a real headless GL context (skip with a reason when none can be made, fail when
# TERRELL_REQUIRE_GL=1), and the pipeline's GL-side logic that needs GL headers (driver quirks).
add_executable(terrell_gl_tests gl_fixture.cpp test_scenes.cpp reference_frames.cpp sky_measures.cpp
                                 pipeline_test.cpp moving_bodies_test.cpp
                                 golden_test.cpp sky_reuse_test.cpp
                                 corpus_render_test.cpp backend_test.cpp methods_test.cpp
                                 driver_quirks_test.cpp)
target_link_libraries(terrell_gl_tests PRIVATE terrell_service terrell_pipeline terrell_gl terrell_testsupport
                      GTest::gtest_main)
terrell_warnings(terrell_gl_tests)
terrell_gtest_suites(terrell_gl_tests)
