# GL-free tests: physics, scene loading, images. Run everywhere, no context needed.
add_executable(terrell_unit_tests
  physics_test.cpp
  face_atlas_test.cpp
  sky_cache_test.cpp
  direction_cap_test.cpp
  frustum_test.cpp
  doppler_color_test.cpp
  motion_test.cpp
  projection_test.cpp
  subdivide_test.cpp
  scene_test.cpp
  box_room_test.cpp
  scene_corpus_test.cpp
  image_test.cpp
  api_test.cpp
  multipart_test.cpp
  batch_path_test.cpp
  frame_plan_test.cpp)
# The frame plan is the pipeline's GL-free part: its tests link the pipeline but make no context.
target_link_libraries(terrell_unit_tests PRIVATE terrell_api terrell_pipeline terrell_physics terrell_scene
                      terrell_image terrell_testsupport nlohmann_json::nlohmann_json
                      ZLIB::ZLIB GTest::gtest_main)
target_compile_definitions(terrell_unit_tests PRIVATE
                           TERRELL_CIE1931_CMF="${TERRELL_CIE1931_CMF}")
terrell_warnings(terrell_unit_tests)
terrell_gtest_suites(terrell_unit_tests)

# The batch manager and the batch CLI's shard logic, against a fake renderer (no GL).
add_executable(terrell_batch_tests batch_test.cpp)
target_link_libraries(terrell_batch_tests PRIVATE terrell_service terrell_testsupport
                      nlohmann_json::nlohmann_json GTest::gtest_main)
terrell_warnings(terrell_batch_tests)
terrell_gtest_suites(terrell_batch_tests)

# HTTP handlers without a server (fake renderer behind FrameRenderer).
add_executable(terrell_service_tests app_test.cpp memory_budget_test.cpp scene_store_test.cpp options_test.cpp
                                     cli_files_test.cpp access_log_test.cpp access_test.cpp)
target_link_libraries(terrell_service_tests PRIVATE terrell_service terrell_testsupport GTest::gtest_main
                      nlohmann_json::nlohmann_json)
terrell_warnings(terrell_service_tests)
terrell_gtest_suites(terrell_service_tests)
