// Terrell service: Prometheus metrics (prometheus-cpp core, served as text by our own handler):
// requests by route and status, render seconds by stage (histograms), queue depth, busy
// workers, scene cache bytes, batches pending, build info. Thread-safe.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "renderer/pipeline/frame.h"

namespace terrell::service {

class Metrics {
 public:
  Metrics();
  ~Metrics();
  // `route` is the route pattern ("/v1/batches/{id}"), never the raw path.
  void count_request(const std::string& method, const std::string& route, int status);
  // Stage times in milliseconds; queue_ms and scene_load_ms too.
  void observe_render(const pipeline::StageTimings& t, double queue_ms, double scene_load_ms);
  void set_queue_depth(double v);
  void set_busy_workers(double v);
  void set_scene_cache_bytes(double v);
  void set_batches_pending(double v);
  void set_gl_objects(double v);  // live GL objects over every worker (leak checks)
  // The process's RSS, and the contexts idle workers remade to bring it down.
  void set_memory_held(double process_rss, double contexts_recycled);
  void set_gpu_scene_cache_bytes(double v);  // uploaded scenes cached, all workers
  void set_batch_disk_bytes(double v);       // bytes the batch folders hold (the quota's count)
  // The service's memory budget: what is reserved now, the most ever, the limit, refusals.
  void set_memory_budget(double used, double peak, double limit, double refusals);
  // terrell_build_info{...} 1: what this process is and runs on (version, Mesa, GL renderer,
  // backend). A change of labels replaces the series.
  void set_build_info(const std::map<std::string, std::string>& labels);
  std::string text() const;  // Prometheus text exposition format 0.0.4

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrell::service
