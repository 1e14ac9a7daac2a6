# libFuzzer targets (TERRELL_FUZZ=ON, clang only): scene loading, request parsing, image decoding.
# The whole tree is built with -fsanitize=fuzzer-no-link,address,undefined (top-level
# CMakeLists.txt); these executables add libFuzzer's main. scripts/fuzz.sh runs them.
foreach(target fuzz_gltf fuzz_request fuzz_image)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  terrell_warnings(${target})
endforeach()
target_link_libraries(fuzz_gltf PRIVATE terrell_scene)
target_link_libraries(fuzz_request PRIVATE terrell_api terrell_scene)
target_link_libraries(fuzz_image PRIVATE terrell_image)
