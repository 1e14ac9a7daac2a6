// Terrell service: what renders frames for the HTTP handlers and the batch runner. The real
// one is the worker pool (render_pool.h: N threads, each owning one GL context); tests put a
// fake behind the same interface.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "renderer/scene/scene.h"
#include "service/render_job.h"

namespace terrell::service {

using Clock = std::chrono::steady_clock;

struct RenderTask {
  std::shared_ptr<const scene::Scene> scene;  // loaded scene (never null)
  std::string
      scene_key;  // stable identity of the scene ("sha256:...", "builtin:box-room"), for GPU caches
  api::RenderRequest request;
  Clock::time_point deadline = Clock::time_point::max();
};

struct RenderResult {
  RenderOutput output;
  double queue_ms = 0.0;  // time spent waiting for a worker
};

class FrameRenderer {
 public:
  virtual ~FrameRenderer() = default;
  // Renders one frame, blocking until it is done or the deadline passes. Fails with
  // ErrorCode::overloaded when the queue is full (nothing was queued), deadline_exceeded,
  // unavailable (no context / shutting down), or the renderer's own errors.
  virtual Result<RenderResult> render(const RenderTask& task) = 0;
};

}  // namespace terrell::service
