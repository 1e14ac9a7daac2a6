// Terrell pipeline: driver quirks. Each is a named behaviour of one driver that the pipeline
// works around, with the reason beside it; quirks_for() picks them from GL_RENDERER. GL-free:
// the fences themselves are fence_budget.h's.
#pragma once

#include <string_view>

namespace terrell::pipeline {

struct DriverQuirks {
  // llvmpipe (Mesa 22.3) keeps a finished scene's bins until it reuses that scene, and makes
  // another scene (up to 64 a context) whenever binning runs ahead of its rasteriser threads:
  // after million-triangle draws, 100-400 MB stayed held per context, how much depending on
  // timing (docs/design/memory.md). After about this many submitted triangles the draw waits for
  // the GL work up to the previous such point (a fence), so that binning stays at most about
  // two chunks ahead of rasterising, and few scenes are ever made. 0: never.
  long fence_every_triangles = 0;
};

inline constexpr long kLlvmpipeFenceEveryTriangles = 20000;
// A frame that can be stopped (StopToken) checks it at fences, so on a driver without the fence
// quirk it is fenced this often to bound how much queued work a stop still waits for.
inline constexpr long kStopCheckEveryTriangles = 100000;

DriverQuirks quirks_for(std::string_view gl_renderer);

}  // namespace terrell::pipeline
