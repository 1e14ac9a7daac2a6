// Terrell service: the serve command (see serve.h).
#include "service/serve.h"

#include <pthread.h>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "service/app.h"
#include "service/batch_manager.h"
#include "service/bearer_tokens.h"
#include "service/config.h"
#include "service/http_server.h"
#include "service/memory_budget.h"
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
    j["mesa_version"] = i.mesa;
    j["workers"] = pool_.workers();
    j["workers_ready"] = pool_.stats().workers_ready;
    j["queue_capacity"] = pool_.queue_capacity();
    return j.dump();
  }
  double queue_depth() const override { return static_cast<double>(pool_.stats().queued); }
  double busy_workers() const override { return pool_.stats().busy; }
  context::ContextInfo context_info() const override { return pool_.context_info(); }
  double contexts_recycled() const override {
    return static_cast<double>(pool_.stats().contexts_recycled);
  }
  double gpu_scene_bytes() const override {
    return static_cast<double>(pool_.stats().gpu_scene_bytes);
  }

 private:
  const RenderPool& pool_;
};

}  // namespace

namespace {

// Rereads a tokens file; a failure keeps the tokens in use, and says so.
void reload_tokens(BearerTokens* tokens, const char* what) {
  if (tokens == nullptr) return;
  if (auto st = tokens->reload(); !st) {
    std::printf("terrell serve: SIGHUP: %s kept as they were: %s\n", what,
                st.error().message.c_str());
  } else {
    std::printf("terrell serve: SIGHUP: %s reloaded (%zu)\n", what, tokens->size());
  }
}

// Waits for SIGTERM or SIGINT (returned). SIGHUP rereads the tokens files; the other settings
// are read once, and a terminal hang-up must not end the service.
int wait_for_stop(const sigset_t& signals, BearerTokens* api, BearerTokens* metrics) {
  for (;;) {
    int sig = 0;
    sigwait(&signals, &sig);
    if (sig != SIGHUP) return sig;
    if (api == nullptr && metrics == nullptr)
      std::printf("terrell serve: SIGHUP received: no tokens file to reload, ignored\n");
    reload_tokens(api, "API tokens");
    reload_tokens(metrics, "metrics tokens");
    std::fflush(stdout);
  }
}

// The tokens of a --*-tokens-file setting (null when it is empty).
Result<std::unique_ptr<BearerTokens>> tokens_from(const std::string& file) {
  if (file.empty()) return std::unique_ptr<BearerTokens>();
  return BearerTokens::load(file);
}

// SIGTERM: no new requests (503), batches stop after their frame in progress, requests in
// flight get `drain_ms` to finish; then every render still running is abandoned (its client
// gets 503, an abandoned batch frame is rendered again after a restart) and the answers are
// written, so the whole drain stays within about drain_ms plus one draw chunk.
void drain(HttpServer& server, RenderPool& pool, BatchManager* batches, int drain_ms) {
  server.start_draining();
  std::thread batch_stop([batches] {
    if (batches != nullptr) batches->stop();
  });
  const bool idle = server.wait_idle(drain_ms);
  pool.cancel_all();
  if (!idle) {
    std::printf("terrell serve: drain time of %d ms is over: abandoning %ld request(s)\n", drain_ms,
                server.in_flight());
    std::fflush(stdout);
    server.wait_idle(5000);  // the abandoned renders' 503s are written
  }
  batch_stop.join();
  server.stop();
  pool.stop();
}

}  // namespace

int run_serve(int argc, char** argv, int first) {
  auto config = parse_serve_args(argc, argv, first);
  if (!config) {
    std::cerr << "terrell serve: error: " << config.error().message << "\n";
    return 2;
  }
  // Block the stop signals (and SIGHUP) in every thread; this one waits for them with sigwait.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  auto api_tokens = tokens_from(config->auth_tokens_file);
  auto metrics_tokens = tokens_from(config->metrics_tokens_file);
  for (const auto* t : {&api_tokens, &metrics_tokens}) {
    if (!*t) {
      std::cerr << "terrell serve: error: " << t->error().message << "\n";
      return 2;
    }
  }

  MemoryBudget memory(config->memory_budget_bytes);
  PoolOptions po;
  po.workers = config->workers;
  po.queue_capacity = config->queue_capacity;
  po.context = config->context;
  po.limits = config->limits;
  po.gpu_cache_bytes = config->gpu_cache_bytes;
  po.release_idle_memory = !config->keep_idle_memory;
  po.recycle_rss_bytes = config->recycle_rss_bytes;
  po.sky_cache_bytes = config->sky_cache_bytes;
  po.memory = &memory;
  RenderPool pool(po);
  pool.start();
  if (!pool.ready()) std::cerr << "terrell serve: warning: not ready: " << pool.why() << "\n";

  SceneStore scenes(config->scene_cache_bytes, config->scene_limits, &memory,
                    config->max_concurrent_loads);
  Metrics metrics;
  auto batches = std::make_unique<BatchManager>(config->data_dir, pool, scenes, config->batch);
  std::string batches_error;
  if (auto st = batches->start(); !st) {
    batches_error = st.error().message;
    std::cerr << "terrell serve: warning: batches disabled: " << batches_error << "\n";
    batches.reset();
  }
  PoolReadiness readiness(pool);
  AccessPolicy access{api_tokens->get(), metrics_tokens->get()};
  App app(*config, pool, readiness, scenes, batches.get(), metrics, batches_error, &memory, access);
  HttpOptions ho;
  ho.host = config->host;
  ho.port = config->port;
  ho.threads = config->http_threads;
  ho.header_timeout_ms = config->header_timeout_ms;
  ho.request_timeout_ms = config->request_timeout_ms;
  ho.max_body_bytes = config->max_body_bytes;
  ho.max_requests_per_client = config->max_requests_per_client;
  ho.keep_alive_timeout_ms = config->keep_alive_timeout_ms;
  ho.max_requests_per_connection = config->max_requests_per_connection;
  ho.log_format = config->log_format;
  ho.memory = &memory;
  HttpServer server(app, ho);
  if (auto st = server.start(); !st) {
    std::cerr << "terrell serve: error: " << st.error().message << "\n";
    return 3;
  }
  std::printf(
      "terrell serve: listening on %s:%d with %d render workers (%s), memory budget %zu MiB\n",
      config->host.c_str(), server.port(), config->workers, pool.context_info().renderer.c_str(),
      config->memory_budget_bytes >> 20);
  std::fflush(stdout);

  if (access.api != nullptr) {
    std::printf(
        "terrell serve: %zu API token(s) from %s: every route but /healthz and /readyz "
        "needs one\n",
        access.api->size(), config->auth_tokens_file.c_str());
  }
  std::fflush(stdout);
  const int sig = wait_for_stop(signals, api_tokens->get(), metrics_tokens->get());
  std::printf("terrell serve: %s received, draining %ld request(s) in flight (at most %d ms)\n",
              sig == SIGTERM ? "SIGTERM" : "SIGINT", server.in_flight(), config->drain_timeout_ms);
  std::fflush(stdout);
  drain(server, pool, batches.get(), config->drain_timeout_ms);
  std::printf("terrell serve: stopped\n");
  return 0;
}

}  // namespace terrell::service
