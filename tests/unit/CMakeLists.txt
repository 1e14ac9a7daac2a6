# GL-free tests: physics, scene loading, images. Run everywhere, no context needed.
add_executable(terrell_unit_tests
  physics_test.cpp
  scene_test.cpp
  box_room_test.cpp
  scene_corpus_test.cpp
  image_test.cpp)
target_link_libraries(terrell_unit_tests PRIVATE terrell_physics terrell_scene terrell_image
                      terrell_testsupport GTest::gtest_main)
terrell_warnings(terrell_unit_tests)
gtest_discover_tests(terrell_unit_tests DISCOVERY_TIMEOUT 60)
