// Terrell service: the batch runner, the one thread that renders: the queued batches' missing
// frames in creation order (run_order), through the FrameRenderer, with the store's expiry
// passes between them (so expiry needs no thread of its own).
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "service/batch_manager.h"
#include "service/batch_store.h"
#include "service/frame_renderer.h"

namespace terrell::service {

// The order a batch's frames render in: frame order, but frames that reuse the sky
// (render.sky_reuse) grouped by place (sky_place), each group where its first frame is, so that
// the worker holding a place's sky renders its frames back to back. Frame numbers do not change.
std::vector<std::size_t> run_order(const std::string& scene_key,
                                   const std::vector<api::RenderRequest>& requests);

class BatchRunner {
 public:
  BatchRunner(BatchStore& store, FrameRenderer& renderer, SceneSource& scenes);

  // The thread's loop: returns when store.stopping is set (under store.mu, then store.cv
  // notified), after the frame in progress.
  void run();

 private:
  // Renders the batch's missing frames, until it is done, fails, is cancelled or the runner
  // stops.
  void process(const std::shared_ptr<Batch>& b);

  // The runner is done with `b` for now: forgets a finished batch's requests and removes the
  // folder of a batch deleted while it ran (only now: never under the runner's feet).
  void let_go(const std::shared_ptr<Batch>& b);

  // Waits `d` or until stop/cancel; true when the runner should give up on this batch.
  bool pause(const std::shared_ptr<Batch>& b, std::chrono::milliseconds d);

  BatchStore& store_;
  FrameRenderer& renderer_;
  SceneSource& scenes_;
};

}  // namespace terrell::service
