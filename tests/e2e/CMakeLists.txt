# End-to-end tests against the real `terrell serve` (a child process on 127.0.0.1).
add_executable(terrell_e2e_tests server_test.cpp shard_test.cpp cli_test.cpp http_semantics_test.cpp
                                 reliability_test.cpp attack_test.cpp
                                 attack_disk_test.cpp auth_test.cpp viewer_routes_test.cpp)
target_link_libraries(terrell_e2e_tests PRIVATE terrell_testsupport terrell_api terrell_image GTest::gtest_main
                      nlohmann_json::nlohmann_json)
target_compile_definitions(terrell_e2e_tests PRIVATE TERRELL_BUILT_BINARY="$<TARGET_FILE:terrell>")
add_dependencies(terrell_e2e_tests terrell)
terrell_warnings(terrell_e2e_tests)
terrell_gtest_suites(terrell_e2e_tests RUN_SERIAL)
