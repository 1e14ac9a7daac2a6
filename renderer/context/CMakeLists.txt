# Headless contexts: EGL (device platform, surfaceless fallback) and, optionally, OSMesa.
add_library(terrell_context STATIC context.cpp egl_context.cpp osmesa_context.cpp)
target_link_libraries(terrell_context PUBLIC terrell_core PRIVATE terrell_gl OpenGL::EGL ${CMAKE_DL_LIBS})
if(TERRELL_WITH_OSMESA)
  target_compile_definitions(terrell_context PRIVATE TERRELL_WITH_OSMESA=1)
  target_include_directories(terrell_context PRIVATE ${OSMESA_INCLUDE_DIR})
endif()
terrell_warnings(terrell_context)
