# OpenGL entry points (loaded per context, nothing links libGL) and RAII object wrappers.
add_library(terrell_gl STATIC api.cpp objects.cpp)
target_link_libraries(terrell_gl PUBLIC terrell_core)
terrell_warnings(terrell_gl)
