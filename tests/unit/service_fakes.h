// Terrell tests: a renderer and a readiness that stand in for the render pool, so the
// service's handlers are tested without GL.
#pragma once

#include <optional>
#include <string>

#include "service/app.h"

namespace terrell::service {

class FakeRenderer final : public FrameRenderer {
 public:
  Result<RenderResult> render(const RenderTask& task) override {
    ++calls;
    last = task;
    if (fail) return *fail;
    RenderResult r;
    r.output.format = task.request.image.format;
    r.output.bytes = {0x89, 'P', 'N', 'G'};
    r.output.view.width = task.request.image.width;
    r.output.view.height = task.request.image.height;
    r.output.timings.faces_render = 1.5;
    r.output.timings.total = 2.0;
    r.queue_ms = 0.25;
    return r;
  }
  int calls = 0;
  RenderTask last;
  std::optional<Error> fail;
};

class FakeReadiness final : public Readiness {
 public:
  bool ready() const override { return is_ready; }
  std::string why() const override { return "no GL context: test"; }
  std::string info_json() const override { return R"({"backend":"fake","workers":1})"; }
  double queue_depth() const override { return 0; }
  double busy_workers() const override { return 0; }
  bool is_ready = true;
};

}  // namespace terrell::service
