// Terrell pipeline: fences and stop checks (see fence_budget.h).
#include "renderer/pipeline/fence_budget.h"

namespace terrell::pipeline {

void FenceBudget::begin(const gl::Api& gl, long every, const StopToken* stop) {
  if (last_ != nullptr) gl.DeleteSync(last_);
  last_ = nullptr;
  stop_ = stop != nullptr && stop->can_stop() ? stop : nullptr;
  every_ = every;
  if (stop_ != nullptr && (every_ <= 0 || every_ > kStopCheckEveryTriangles)) {
    every_ = kStopCheckEveryTriangles;
  }
  pending_ = 0;
  fences_ = 0;
  stopped_ = false;
  check_stop();
}

bool FenceBudget::check_stop() {
  if (!stopped_ && stop_ != nullptr && stop_->stop_requested()) stopped_ = true;
  return stopped_;
}

void FenceBudget::submitted(const gl::Api& gl, long primitives) {
  if (every_ <= 0) return;
  pending_ += primitives;
  if (pending_ < every_) return;
  pending_ = 0;
  GLsync fence = gl.FenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
  if (last_ != nullptr) {
    // A minute: a wait that long means the driver is stuck; the frame's glFinish then waits.
    gl.ClientWaitSync(last_, GL_SYNC_FLUSH_COMMANDS_BIT, 60'000'000'000ull);
    gl.DeleteSync(last_);
  }
  last_ = fence;
  ++fences_;
  check_stop();
}

long primitive_count(unsigned mode, long count) {
  switch (mode) {
    case GL_TRIANGLES: return count / 3;
    case GL_TRIANGLE_STRIP:
    case GL_TRIANGLE_FAN: return count > 2 ? count - 2 : 0;
    case GL_LINES: return count / 2;
    case GL_LINE_STRIP: return count > 1 ? count - 1 : 0;
    case GL_LINE_LOOP: return count > 1 ? count : 0;
    default: return count;  // points
  }
}

}  // namespace terrell::pipeline
