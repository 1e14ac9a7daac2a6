// Terrell scene loader, internal: how every unit of the loader includes tinygltf. Debian's
// libtinygltf (linked as TinyGLTF::TinyGLTF) holds the implementation, so no unit defines
// TINYGLTF_IMPLEMENTATION or any TINYGLTF_* option: the header must match the library as built.
// The header's own warnings are silenced here, once.
#pragma once

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <tiny_gltf.h>
#pragma GCC diagnostic pop
