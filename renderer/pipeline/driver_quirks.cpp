// Terrell pipeline: driver quirks (see driver_quirks.h).
#include "renderer/pipeline/driver_quirks.h"

namespace terrell::pipeline {

DriverQuirks quirks_for(std::string_view gl_renderer) {
  DriverQuirks q;
  if (gl_renderer.find("llvmpipe") != std::string_view::npos)
    q.fence_every_triangles = kLlvmpipeFenceEveryTriangles;
  return q;
}

}  // namespace terrell::pipeline
