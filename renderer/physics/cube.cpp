// Terrell physics: cube faces (see cube.h).
#include "renderer/physics/cube.h"

#include <cmath>

namespace terrell::physics {

// OpenGL cube-map faces: for +X, s = -z, t = -y, and so on (GL 4.5 spec, table 8.19).
static const std::array<FaceBasis, kFaceCount> kFaces = {{
    {{1, 0, 0}, {0, 0, -1}, {0, -1, 0}},   // +x
    {{-1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   // -x
    {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}},     // +y
    {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}},   // -y
    {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}},    // +z
    {{0, 0, -1}, {-1, 0, 0}, {0, -1, 0}},  // -z
}};

const FaceBasis& face_basis(int face) { return kFaces[static_cast<std::size_t>(face)]; }

const char* face_name(int face) {
  static const char* const kNames[kFaceCount] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  return kNames[face];
}

glm::dvec3 face_direction(int face, double u, double v) {
  const FaceBasis& b = face_basis(face);
  return glm::normalize(b.forward + (2.0 * u - 1.0) * b.right + (2.0 * v - 1.0) * b.up);
}

glm::dvec3 face_direction_st(int face, double s, double t) {
  const FaceBasis& b = face_basis(face);
  return glm::normalize(b.forward + s * b.right + t * b.up);
}

FaceCoord direction_to_face(const glm::dvec3& dir) {
  const glm::dvec3 a = glm::abs(dir);
  int face;
  if (a.x >= a.y && a.x >= a.z) {
    face = dir.x >= 0 ? kPosX : kNegX;
  } else if (a.y >= a.z) {
    face = dir.y >= 0 ? kPosY : kNegY;
  } else {
    face = dir.z >= 0 ? kPosZ : kNegZ;
  }
  const FaceBasis& b = face_basis(face);
  const double ma = glm::dot(dir, b.forward);
  FaceCoord c;
  c.face = face;
  c.u = 0.5 * (glm::dot(dir, b.right) / ma + 1.0);
  c.v = 0.5 * (glm::dot(dir, b.up) / ma + 1.0);
  return c;
}

glm::dmat4 face_view_matrix(int face, const glm::dvec3& eye) {
  const FaceBasis& b = face_basis(face);
  // Rows of the rotation are the camera axes: x = right, y = up, z = -forward.
  glm::dmat4 m(1.0);
  const glm::dvec3 z = -b.forward;
  for (int i = 0; i < 3; ++i) {
    m[i][0] = b.right[i];
    m[i][1] = b.up[i];
    m[i][2] = z[i];
  }
  m[3][0] = -glm::dot(b.right, eye);
  m[3][1] = -glm::dot(b.up, eye);
  m[3][2] = -glm::dot(z, eye);
  return m;
}

glm::dquat face_orientation(int face) {
  const FaceBasis& b = face_basis(face);
  return glm::normalize(glm::quat_cast(glm::dmat3(b.right, b.up, -b.forward)));
}

}  // namespace terrell::physics
