// Terrell service: Prometheus metrics (see metrics.h).
#include "service/metrics.h"

#include <mutex>
#include <sstream>

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

namespace terrell::service {

struct Metrics::Impl {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  prometheus::Family<prometheus::Counter>& requests = prometheus::BuildCounter()
                                                          .Name("terrell_http_requests_total")
                                                          .Help("HTTP requests by route and status")
                                                          .Register(*registry);
  prometheus::Family<prometheus::Histogram>& stages = prometheus::BuildHistogram()
                                                          .Name("terrell_render_stage_seconds")
                                                          .Help("Render time by stage, seconds")
                                                          .Register(*registry);
  prometheus::Gauge& queue_depth = prometheus::BuildGauge()
                                       .Name("terrell_render_queue_depth")
                                       .Help("Render tasks waiting for a worker")
                                       .Register(*registry)
                                       .Add({});
  prometheus::Gauge& busy = prometheus::BuildGauge()
                                .Name("terrell_render_workers_busy")
                                .Help("Render workers rendering now")
                                .Register(*registry)
                                .Add({});
  prometheus::Gauge& scene_bytes = prometheus::BuildGauge()
                                       .Name("terrell_scene_cache_bytes")
                                       .Help("Bytes held by the scene cache")
                                       .Register(*registry)
                                       .Add({});
  prometheus::Gauge& batches = prometheus::BuildGauge()
                                   .Name("terrell_batches_pending")
                                   .Help("Batches not yet done")
                                   .Register(*registry)
                                   .Add({});
  prometheus::Gauge& gl_objects =
      prometheus::BuildGauge()
          .Name("terrell_gl_objects")
          .Help("Live GL objects (textures, buffers, ...) over every worker")
          .Register(*registry)
          .Add({});
  prometheus::Gauge& contexts_recycled =
      prometheus::BuildGauge()
          .Name("terrell_gl_contexts_recycled")
          .Help("GL contexts remade by idle workers over --recycle-rss-bytes, since start")
          .Register(*registry)
          .Add({});
  prometheus::Gauge& process_rss =
      prometheus::BuildGauge()
          .Name("terrell_process_resident_bytes")
          .Help("The process's resident set (what --recycle-rss-bytes compares)")
          .Register(*registry)
          .Add({});
  prometheus::Gauge& gpu_scene_bytes =
      prometheus::BuildGauge()
          .Name("terrell_gpu_scene_cache_bytes")
          .Help("Bytes of uploaded scenes the render workers keep (RAM on llvmpipe)")
          .Register(*registry)
          .Add({});
  prometheus::Gauge& batch_disk_bytes =
      prometheus::BuildGauge()
          .Name("terrell_batch_disk_bytes")
          .Help("Bytes the batch folders hold, as counted against --max-disk-bytes")
          .Register(*registry)
          .Add({});
  prometheus::Family<prometheus::Gauge>& memory =
      prometheus::BuildGauge()
          .Name("terrell_memory_budget_bytes")
          .Help(
              "The service's memory budget: bytes reserved now (used), the most (peak), the limit")
          .Register(*registry);
  prometheus::Gauge& memory_refusals =
      prometheus::BuildGauge()
          .Name("terrell_memory_budget_refusals")
          .Help("Reservations the memory budget refused since start (503 or 413)")
          .Register(*registry)
          .Add({});
  prometheus::Family<prometheus::Gauge>& build_info =
      prometheus::BuildGauge()
          .Name("terrell_build_info")
          .Help(
              "1, labelled with Terrell's version, the Mesa and GL renderer it loaded, the backend")
          .Register(*registry);
  std::mutex build_info_mutex;
  std::map<std::string, std::string> build_labels;
  prometheus::Gauge* build_gauge = nullptr;
};

namespace {
const prometheus::Histogram::BucketBoundaries kBuckets = {
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};
}

Metrics::Metrics() : impl_(std::make_unique<Impl>()) {}
Metrics::~Metrics() = default;

void Metrics::count_request(const std::string& method, const std::string& route, int status) {
  impl_->requests.Add({{"method", method}, {"route", route}, {"status", std::to_string(status)}})
      .Increment();
}

void Metrics::observe_render(const pipeline::StageTimings& t, double queue_ms,
                             double scene_load_ms) {
  const std::pair<const char*, double> stages[] = {{"faces_render", t.faces_render},
                                                   {"faces_transfer", t.faces_transfer},
                                                   {"sphere", t.sphere},
                                                   {"readback", t.readback},
                                                   {"encode", t.encode},
                                                   {"total", t.total},
                                                   {"queue", queue_ms},
                                                   {"scene_load", scene_load_ms}};
  for (const auto& [name, ms] : stages)
    impl_->stages.Add({{"stage", name}}, kBuckets).Observe(ms / 1000.0);
}

void Metrics::set_queue_depth(double v) { impl_->queue_depth.Set(v); }
void Metrics::set_busy_workers(double v) { impl_->busy.Set(v); }
void Metrics::set_scene_cache_bytes(double v) { impl_->scene_bytes.Set(v); }
void Metrics::set_batches_pending(double v) { impl_->batches.Set(v); }
void Metrics::set_gl_objects(double v) { impl_->gl_objects.Set(v); }
void Metrics::set_memory_held(double process_rss, double contexts_recycled) {
  impl_->process_rss.Set(process_rss);
  impl_->contexts_recycled.Set(contexts_recycled);
}
void Metrics::set_gpu_scene_cache_bytes(double v) { impl_->gpu_scene_bytes.Set(v); }
void Metrics::set_batch_disk_bytes(double v) { impl_->batch_disk_bytes.Set(v); }
void Metrics::set_memory_budget(double used, double peak, double limit, double refusals) {
  impl_->memory.Add({{"kind", "used"}}).Set(used);
  impl_->memory.Add({{"kind", "peak"}}).Set(peak);
  impl_->memory.Add({{"kind", "limit"}}).Set(limit);
  impl_->memory_refusals.Set(refusals);
}

void Metrics::set_build_info(const std::map<std::string, std::string>& labels) {
  std::lock_guard<std::mutex> lock(impl_->build_info_mutex);
  if (impl_->build_gauge != nullptr && impl_->build_labels == labels) return;
  if (impl_->build_gauge != nullptr) impl_->build_info.Remove(impl_->build_gauge);
  impl_->build_labels = labels;
  impl_->build_gauge = &impl_->build_info.Add(labels);
  impl_->build_gauge->Set(1.0);
}

std::string Metrics::text() const {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, impl_->registry->Collect());
  return out.str();
}

}  // namespace terrell::service
