# The `terrell` program: CLI now, HTTP service (civetweb) next.
add_library(terrell_service STATIC cli.cpp scene_files.cpp)
target_link_libraries(terrell_service PUBLIC terrell_api terrell_context terrell_scene terrell_image)
terrell_warnings(terrell_service)

add_executable(terrell main.cpp)
target_link_libraries(terrell PRIVATE terrell_service)
terrell_warnings(terrell)
install(TARGETS terrell RUNTIME DESTINATION bin)
