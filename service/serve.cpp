// Terrell service: the serve command (see serve.h).
#include "service/serve.h"

#include <pthread.h>
#include <csignal>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "service/app.h"
#include "service/batch_manager.h"
#include "service/config.h"
#include "service/http_server.h"
#include "service/metrics.h"
#include "service/render_pool.h"
#include "service/scene_store.h"

namespace terrell::service {

namespace {

class PoolReadiness final : public Readiness {
 public:
  explicit PoolReadiness(const RenderPool& pool) : pool_(pool) {}
  bool ready() const override { return pool_.ready() && !pool_.queue_full(); }
  std::string why() const override {
    if (pool_.ready() && pool_.queue_full()) return "the render queue is full";
    return pool_.why();
  }
  std::string info_json() const override {
    const context::ContextInfo i = pool_.context_info();
    nlohmann::ordered_json j;
    j["backend"] = i.backend;
    j["device"] = i.device;
    j["gl_vendor"] = i.vendor;
    j["gl_renderer"] = i.renderer;
    j["gl_version"] = i.version;
    j["glsl_version"] = i.glsl;
    j["workers"] = pool_.workers();
    j["workers_ready"] = pool_.stats().workers_ready;
    j["queue_capacity"] = pool_.queue_capacity();
    return j.dump();
  }
  double queue_depth() const override { return static_cast<double>(pool_.stats().queued); }
  double busy_workers() const override { return pool_.stats().busy; }

 private:
  const RenderPool& pool_;
};

}  // namespace

int run_serve(int argc, char** argv, int first) {
  auto config = parse_serve_args(argc, argv, first);
  if (!config) {
    std::cerr << "terrell serve: error: " << config.error().message << "\n";
    return 2;
  }
  // Block the stop signals in every thread; this one waits for them with sigwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  PoolOptions po;
  po.workers = config->workers;
  po.queue_capacity = config->queue_capacity;
  po.context = config->context;
  po.limits = config->limits;
  RenderPool pool(po);
  pool.start();
  if (!pool.ready()) std::cerr << "terrell serve: warning: not ready: " << pool.why() << "\n";

  SceneStore scenes(config->scene_cache_bytes, config->scene_limits);
  Metrics metrics;
  auto batches = std::make_unique<BatchManager>(config->data_dir, pool, scenes, config->batch);
  std::string batches_error;
  if (auto st = batches->start(); !st) {
    batches_error = st.error().message;
    std::cerr << "terrell serve: warning: batches disabled: " << batches_error << "\n";
    batches.reset();
  }
  PoolReadiness readiness(pool);
  App app(*config, pool, readiness, scenes, batches.get(), metrics, batches_error);
  HttpOptions ho;
  ho.host = config->host;
  ho.port = config->port;
  ho.threads = config->http_threads;
  ho.request_timeout_ms = config->request_timeout_ms;
  ho.max_body_bytes = config->max_body_bytes;
  HttpServer server(app, ho);
  if (auto st = server.start(); !st) {
    std::cerr << "terrell serve: error: " << st.error().message << "\n";
    return 3;
  }
  std::printf("terrell serve: listening on %s:%d with %d render workers (%s)\n",
              config->host.c_str(), server.port(), config->workers,
              pool.context_info().renderer.c_str());
  std::fflush(stdout);

  int sig = 0;
  sigwait(&stop_signals, &sig);
  std::printf("terrell serve: %s received, draining %ld request(s) in flight\n",
              sig == SIGTERM ? "SIGTERM" : "SIGINT", server.in_flight());
  std::fflush(stdout);
  if (batches) batches->stop();  // after the frame in progress; the rest resumes on restart
  server.drain(config->request_timeout_ms + 5000);  // the renders in flight finish and are sent
  pool.stop();
  std::printf("terrell serve: stopped\n");
  return 0;
}

}  // namespace terrell::service
