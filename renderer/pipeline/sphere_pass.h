// Terrell pipeline: the sphere pass, the paper's step 3. The tessellated sphere around the eye,
// carrying the inverse aberration map as texture coordinates, is drawn from its centre with
// the observer's camera, with OpenGL 1.1-style calls only (fixed-function texturing, client
// vertex arrays or buffer objects). Its source is a texture per rest-frame face, the rest cube
// map (method cubemap: the rest-frame direction itself is the texture coordinate), or the face
// atlas (one draw per tile, the texture matrix placing the tile).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/gl/objects.h"
#include "renderer/physics/cube.h"
#include "renderer/physics/face_atlas.h"
#include "renderer/physics/sphere_mesh.h"
#include "renderer/pipeline/frame.h"
#include "renderer/pipeline/sky_camera.h"

namespace terrell::pipeline {

struct SphereSource {
  enum class Kind { faces, cube, atlas };
  Kind kind = Kind::faces;
  // faces: a 2D texture per face, drawn where the face's rectangle is not empty.
  std::array<GLuint, physics::kFaceCount> faces{};
  std::array<glm::ivec4, physics::kFaceCount> rects{};
  GLuint cube = 0;  // cube: GL_TEXTURE_CUBE_MAP
  // atlas: the texture, its allocated size, the plan and the sphere's triangles per tile.
  GLuint atlas = 0;
  int atlas_width = 0, atlas_height = 0;
  const physics::FaceAtlas* plan = nullptr;
  const std::array<std::vector<physics::IndexRange>, physics::kFaceCount>* tile_ranges = nullptr;
};

class SpherePass {
 public:
  // Draws `sphere` into the bound framebuffer (no clear). `version` names the sphere's vertices
  // and index order (FramePlan::sphere_version): buffers are uploaded again when it changes.
  // Sets the fixed-function state it needs and leaves it reset.
  void draw(const gl::Api& gl, const physics::SphereMesh& sphere, std::uint64_t version,
            SphereArrays arrays, const SkyCamera& camera, const SphereSource& source);

 private:
  void upload(const gl::Api& gl, const physics::SphereMesh& sphere);

  // The sphere's vertices (positions, 2D texcoords, rest-frame directions) and indices.
  gl::Buffer vertices_, indices_;
  std::uint64_t uploaded_version_ = 0;  // 0: nothing uploaded
  std::vector<glm::vec3> rest_;         // rest-frame direction per vertex (method cubemap)
};

}  // namespace terrell::pipeline
