// Terrell pipeline: driver quirks. Each is a named behaviour of one driver that the pipeline
// works around, with the reason beside it; quirks_for() picks them from GL_RENDERER.
#pragma once

#include <string_view>

#include "renderer/gl/api.h"

namespace terrell::pipeline {

struct DriverQuirks {
  // llvmpipe (Mesa 22.3) keeps a finished scene's bins until it reuses that scene, and makes
  // another scene (up to 64 a context) whenever binning runs ahead of its rasteriser threads:
  // after million-triangle draws, 100-400 MB stayed held per context, how much depending on
  // timing (README, "Memory"). After about this many submitted triangles the draw waits for
  // the GL work up to the previous such point (a fence), so that binning stays at most about
  // two chunks ahead of rasterising, and few scenes are ever made. 0: never.
  long fence_every_triangles = 0;
};

inline constexpr long kLlvmpipeFenceEveryTriangles = 20000;

DriverQuirks quirks_for(std::string_view gl_renderer);

// Triangles submitted since the last fence, against DriverQuirks::fence_every_triangles. One
// frame's: begin() at its start, end() once its GL work is finished (deletes the last fence).
class FenceBudget {
 public:
  void begin(const gl::Api& gl, long every);
  // Counts `primitives` just submitted; at `every`, fences them and waits for the fence before.
  void submitted(const gl::Api& gl, long primitives);
  void end(const gl::Api& gl) { begin(gl, 0); }
  int fences() const { return fences_; }  // fences placed this frame
  long pending() const { return pending_; }

 private:
  long every_ = 0;    // 0: never
  long pending_ = 0;  // primitives submitted since the last fence
  int fences_ = 0;
  GLsync last_ = nullptr;  // the last fence placed, not yet waited for
};

// Primitives (triangles, lines or points) that a draw of `count` vertices in `mode` makes.
long primitive_count(unsigned mode, long count);

}  // namespace terrell::pipeline
