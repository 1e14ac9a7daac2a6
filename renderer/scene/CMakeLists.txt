# glTF 2.0 -> scene::Scene (plain data), from memory only; plus the built-in box room.
add_library(terrell_scene STATIC scene.cpp loader.cpp box_room.cpp subdivide.cpp)
target_link_libraries(terrell_scene PUBLIC terrell_core glm::glm PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json stb)
target_include_directories(terrell_scene PRIVATE /usr/include/stb)
terrell_warnings(terrell_scene)
