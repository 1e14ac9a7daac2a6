# The methods: scene upload and shading, the six faces, the aberrated sphere, read-back.
add_library(terrell_pipeline STATIC atlas_pass.cpp driver_quirks.cpp gpu_scene.cpp scene_pass.cpp sky_pass.cpp
            star_pass.cpp renderer.cpp)
target_link_libraries(terrell_pipeline PUBLIC terrell_context terrell_gl terrell_physics
                      terrell_scene terrell_image glm::glm)
terrell_warnings(terrell_pipeline)
