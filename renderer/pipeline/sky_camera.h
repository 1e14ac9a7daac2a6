// Terrell pipeline: a perspective camera at the eye for drawing the observer's sky (the
// sphere, the background, the polygon scene): orientation, field of view and viewport size.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace terrell::pipeline {

struct SkyCamera {
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world
  double fov_y = 1.5707963267948966;
  int width = 0, height = 0;
};

}  // namespace terrell::pipeline
