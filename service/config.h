// Terrell service: `terrell serve` settings, from flags and TERRELL_* environment variables
// (--NAME is also TERRELL_NAME, upper case with '_' for '-'; flags win). Every limit here is
// reported by GET /v1/info; `terrell serve --help` lists them with their defaults.
#pragma once

#include <cstddef>
#include <string>

#include "api/render_request.h"
#include "api/request_bodies.h"
#include "renderer/context/context.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/scene/loader.h"
#include "service/access_log.h"
#include "service/batch_manager.h"

namespace terrell::service {

struct ServiceConfig {
  std::string host = "0.0.0.0";
  int port = 8080;  // 0 = any free port (printed at start-up)
  int workers = 0;  // render workers; 0 = the machine's cores
  // civetweb connection threads: 256 so that the slow-client attack (64 clients sending their
  // heads a byte a second, 32 holding a refused body) leaves over half of them free; a waiting
  // thread costs an untouched stack and a 64 KiB buffer (measured: docs/service.md, "Connection
  // threads").
  int http_threads = 256;
  int header_timeout_ms = 5000;            // the whole request head, then the connection closes
  int max_requests_per_client = 64;        // per client address; 0 = no cap (behind a proxy)
  int keep_alive_timeout_ms = 5000;        // an idle kept-alive connection, then it closes
  int max_requests_per_connection = 100;   // then the answer says Connection: close
  LogFormat log_format = LogFormat::text;  // the access log on stderr
  bool keep_idle_memory = false;           // true: workers do not trim the heaps when idle
  // An idle worker remakes its GL context while the process's RSS has grown since start by
  // more than the memory budget accounts for plus this (0: never): the bound on what the
  // driver keeps (PoolOptions::recycle_rss_bytes). 512 MiB: about twice what a fresh 2-worker
  // service holds in all.
  std::size_t recycle_rss_bytes = 512u << 20;
  int drain_timeout_ms = 20000;            // SIGTERM: then renders still running are abandoned
  std::size_t memory_budget_bytes = 0;     // 0 = default_memory_budget() (memory_budget.h)
  std::size_t gpu_cache_bytes = 1u << 30;  // uploaded scenes kept per render worker
  // The rest-frame sky kept per render worker (pipeline::Renderer::set_sky_cache_bytes);
  // --no-sky-reuse sets 0 (every frame fresh, whatever render.sky_reuse says).
  std::size_t sky_cache_bytes = pipeline::kDefaultSkyCacheBytes;
  bool no_sky_reuse = false;
  int max_concurrent_loads = 2;  // scene loads (decoding) at once, service-wide
  std::string data_dir = "terrell-data";
  // Bearer tokens (bearer_tokens.h): empty = the API is open. Reread on SIGHUP.
  std::string auth_tokens_file;
  std::string metrics_tokens_file;  // empty = /metrics is open
  context::ContextOptions context;
  std::size_t queue_capacity = 0;  // 0 = 4 x workers
  int request_timeout_ms = 30000;  // deadline of one render request, and socket timeouts
  std::size_t max_body_bytes = 64u << 20;
  std::size_t scene_cache_bytes = 512u << 20;
  int retry_after_s = 1;
  api::Limits limits;              // image pixels, face size, tessellation
  api::JsonLimits json;            // nesting depth, frames per batch, decoded scene bytes
  scene::LoadLimits scene_limits;  // nodes, vertices, textures, ...
  BatchLimits batch;               // batches queued, TTL, disk quota and free-space reserve
};

// Parses `terrell serve` options (argv[first..]) over the environment's TERRELL_* values.
Result<ServiceConfig> parse_serve_args(int argc, char** argv, int first);

// Whether argv[first..] asks for `terrell serve`'s help (-h, --help), and that help.
bool serve_help_asked(int argc, char** argv, int first);
std::string serve_help();

}  // namespace terrell::service
