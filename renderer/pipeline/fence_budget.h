// Terrell pipeline: the fences DriverQuirks::fence_every_triangles asks for, and the stop
// checks of a frame that can be stopped (StopToken).
#pragma once

#include "renderer/core/stop_token.h"
#include "renderer/gl/api.h"
#include "renderer/pipeline/driver_quirks.h"

namespace terrell::pipeline {

// Triangles submitted since the last fence, against DriverQuirks::fence_every_triangles. One
// frame's: begin() at its start, end() once its GL work is finished (deletes the last fence).
// With a stop token that can fire, the frame is fenced at least every kStopCheckEveryTriangles
// and the token is checked at each fence: once it fires, stopped() stays true and draws
// submit nothing more, so a stopped frame ends after at most two chunks of queued GL work.
class FenceBudget {
 public:
  void begin(const gl::Api& gl, long every, const StopToken* stop = nullptr);
  // Counts `primitives` just submitted; at `every`, fences them and waits for the fence before.
  void submitted(const gl::Api& gl, long primitives);
  void end(const gl::Api& gl) { begin(gl, 0); }
  int fences() const { return fences_; }  // fences placed this frame
  long pending() const { return pending_; }
  // The most primitives one draw call should submit, 0: no limit. Only a frame that can be
  // stopped splits its draws (so the others keep their draw calls as they were).
  long chunk() const { return stop_ != nullptr ? every_ : 0; }
  // True once the stop token fired (checked at begin(), at each fence, and by check_stop()).
  bool stopped() const { return stopped_; }
  // Checks the token now (between passes, tiles, faces); true when the frame must stop.
  bool check_stop();

 private:
  long every_ = 0;    // 0: never
  long pending_ = 0;  // primitives submitted since the last fence
  int fences_ = 0;
  GLsync last_ = nullptr;  // the last fence placed, not yet waited for
  const StopToken* stop_ = nullptr;
  bool stopped_ = false;
};

// Primitives (triangles, lines or points) that a draw of `count` vertices in `mode` makes.
long primitive_count(unsigned mode, long count);

}  // namespace terrell::pipeline
