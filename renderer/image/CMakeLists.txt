# Pixel buffers, PNG/EXR encode/decode through OpenImageIO, image comparison.
add_library(terrell_image STATIC image.cpp)
target_link_libraries(terrell_image PUBLIC terrell_core PRIVATE PkgConfig::OIIO)
terrell_warnings(terrell_image)
