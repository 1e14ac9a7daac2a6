# The renderer: physics (GLM only), scene (glTF -> plain data), gl (RAII wrappers), context
# (EGL, OSMesa), image (OpenImageIO), pipeline (the methods). Each folder is one target.
add_subdirectory(core)
add_subdirectory(physics)
add_subdirectory(scene)
add_subdirectory(image)
add_subdirectory(gl)
add_subdirectory(context)
add_subdirectory(pipeline)
