// Terrell physics: the six faces of the cube around the eye, in OpenGL's cube-map
// convention, so the same face images serve six 2D textures (method sphere) and one cube map.
// Face f looks along forward(f); a face-local point (u, v) in [0, 1]^2 (texture coordinates;
// v = 0 is the bottom row of the framebuffer the face was rendered into) is the direction
// forward + (2u - 1) right + (2v - 1) up. Every face is a right-handed 90-degree camera.
#pragma once

#include <array>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace terrell::physics {

enum Face : int { kPosX = 0, kNegX, kPosY, kNegY, kPosZ, kNegZ, kFaceCount };

struct FaceBasis {
  glm::dvec3 forward;  // the face's viewing axis (world)
  glm::dvec3 right;    // +u (world)
  glm::dvec3 up;       // +v (world)
};

const FaceBasis& face_basis(int face);
// The camera-local -> world rotation of face f's 90-degree camera (looking along -Z, +Y up).
glm::dquat face_orientation(int face);
const char* face_name(int face);  // "+x", "-x", ...

// Face-local texture coordinates -> unit direction (world axes).
glm::dvec3 face_direction(int face, double u, double v);
// The same from the face plane's coordinates s = 2u - 1, t = 2v - 1 in [-1, 1]. Computed
// component by component, so directions on an edge shared by two faces come out bit-identical
// from either face (no cracks between face meshes).
glm::dvec3 face_direction_st(int face, double s, double t);

struct FaceCoord {
  int face = 0;
  double u = 0.5, v = 0.5;
};
// Unit (or any non-zero) direction -> the face it falls on and its coordinates there.
FaceCoord direction_to_face(const glm::dvec3& dir);

// World -> eye matrix of the 90-degree camera at `eye` that renders `face`.
glm::dmat4 face_view_matrix(int face, const glm::dvec3& eye);

}  // namespace terrell::physics
