# Special relativity and sphere geometry. Depends on GLM only: no GL, no I/O.
add_library(terrell_physics STATIC relativity.cpp cube.cpp sphere_mesh.cpp face_atlas.cpp sky_tiles.cpp direction_cap.cpp frustum.cpp camera.cpp doppler_color.cpp motion.cpp
            projection.cpp star_field.cpp)
target_link_libraries(terrell_physics PUBLIC terrell_core glm::glm)
terrell_warnings(terrell_physics)
