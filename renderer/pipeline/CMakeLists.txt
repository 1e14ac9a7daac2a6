# The methods: scene upload and shading, the six faces, the aberrated sphere, read-back.
add_library(terrell_pipeline STATIC atlas_pass.cpp driver_quirks.cpp fence_budget.cpp gpu_scene.cpp scene_pass.cpp sky_pass.cpp
            star_pass.cpp renderer.cpp uploaded_scene.cpp
            frame_plan.cpp sky_cache.cpp render_target.cpp background_pass.cpp sphere_pass.cpp face_pass.cpp)
# Public: what renderer.h, frame.h and uploaded_scene.h name (GL-free); GL itself is private.
target_link_libraries(terrell_pipeline PUBLIC terrell_context terrell_physics terrell_scene
                      terrell_image glm::glm PRIVATE terrell_gl)
terrell_warnings(terrell_pipeline)
