# glTF 2.0 -> scene::Scene (plain data), from memory only; plus the built-in box room.
add_library(terrell_scene STATIC scene.cpp loader.cpp main_file.cpp gltf_prescan.cpp
            uri_policy.cpp gltf_values.cpp fileset_callbacks.cpp images.cpp accessors.cpp
            textures.cpp materials.cpp meshes.cpp lights.cpp cameras.cpp nodes.cpp box_room.cpp
            subdivide.cpp)
target_link_libraries(terrell_scene PUBLIC terrell_core glm::glm PRIVATE terrell_physics TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json stb)
target_include_directories(terrell_scene PRIVATE /usr/include/stb)
terrell_warnings(terrell_scene)
