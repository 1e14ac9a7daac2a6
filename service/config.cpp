// Terrell service: `terrell serve` settings (see config.h).
#include "service/config.h"

#include <algorithm>
#include <cctype>
#include <thread>

#include "service/memory_budget.h"
#include "service/options.h"

namespace terrell::service {

namespace {

constexpr long long kYear = 365LL * 24 * 3600;

const char* const kServeNotes =
    R"(Each option is also an environment variable: --NAME as TERRELL_NAME (TERRELL_PORT,
TERRELL_DATA_DIR, ...); flags win. SIGTERM/SIGINT drain (at most --drain-timeout-ms) and exit 0;
SIGHUP rereads the tokens files (a file that cannot be read or lists no token keeps the tokens in
use). Details: docs/service.md.
)";

// The options of `terrell serve`, bound to c's fields, each with its environment variable.
void declare_serve_options(CLI::App& app, ServiceConfig& c) {
  using options::integer;
  app.name("terrell serve");
  app.description("The HTTP service (GET /v1/info reports every limit).");
  app.footer(kServeNotes);
  options::text(app, "host", c.host, "H", "address to listen on")->default_str(c.host);
  integer(app, "port", c.port, 0, 65535, "TCP port (0: any free port, printed at start-up)");
  options::text(app, "data-dir", c.data_dir, "DIR", "folder of the batches (kept across restarts)")
      ->default_str(c.data_dir);
  options::text(app, "auth-tokens-file", c.auth_tokens_file, "FILE",
                "bearer tokens (or sha256:HEX), one per line: every route but /healthz and "
                "/readyz then needs one (401), and each token sees only its own scenes and "
                "batches");
  options::text(app, "metrics-tokens-file", c.metrics_tokens_file, "FILE",
                "bearer tokens for /metrics (else /metrics is open)");
  integer(app, "workers", c.workers, 0, 256, "render workers, one GL context each (0: the cores)");
  integer(app, "queue", c.queue_capacity, 0, 100000,
          "renders waiting for a worker (0: 4 x workers)");
  options::gl_context(app, c.context);
  integer(app, "timeout-ms", c.request_timeout_ms, 100, 3600000,
          "a request's deadline (body, scene load, render), socket timeouts");
  integer(app, "max-body-bytes", c.max_body_bytes, 1024, 1LL << 34, "largest request body (413)");
  integer(app, "scene-cache-bytes", c.scene_cache_bytes, 1 << 20, 1LL << 40,
          "decoded scenes kept in memory");
  integer(app, "gpu-cache-bytes", c.gpu_cache_bytes, 1 << 20, 1LL << 40,
          "uploaded scenes kept per render worker");
  integer(app, "max-concurrent-loads", c.max_concurrent_loads, 1, 256,
          "scene loads (decoding) at once, service-wide");
  integer(app, "memory-budget-bytes", c.memory_budget_bytes, 0, 1LL << 46,
          "bodies, decodes and scenes (0: half of RAM or the cgroup limit)");
  integer(app, "http-threads", c.http_threads, 1, 1024, "connection threads");
  integer(app, "header-timeout-ms", c.header_timeout_ms, 100, 600000,
          "time for a whole request head, then the connection closes");
  integer(app, "max-requests-per-client", c.max_requests_per_client, 0, 100000,
          "requests in progress per client (0: no cap, behind a proxy)");
  integer(app, "keep-alive-timeout-ms", c.keep_alive_timeout_ms, 0, 600000,
          "an idle kept-alive connection's wait for its next request head (0: no keep-alive)");
  integer(app, "max-requests-per-connection", c.max_requests_per_connection, 1, 1000000,
          "requests on one connection, then it closes");
  options::choice(app, "log-format", c.log_format, parse_log_format, "text|json|off",
                  "one access-log line per request on stderr");
  options::flag(app, "keep-idle-memory", c.keep_idle_memory,
                "idle workers keep the heaps' free pages (no malloc_trim)");
  integer(app, "sky-cache-bytes", c.sky_cache_bytes, 0, 1LL << 40,
          "rest-frame sky kept per render worker for later frames at the same place (0: off)");
  options::flag(app, "no-sky-reuse", c.no_sky_reuse,
                "render every frame fresh (as --sky-cache-bytes 0)");
  integer(app, "recycle-rss-bytes", c.recycle_rss_bytes, 0, 1LL << 46,
          "an idle worker remakes its GL context while the RSS has grown since start by more "
          "than the memory budget's use plus this (0: never)");
  integer(app, "drain-timeout-ms", c.drain_timeout_ms, 0, 3600000,
          "SIGTERM: time for requests in flight before renders stop");
  integer(app, "max-image-pixels", c.limits.max_image_pixels, 1, 1LL << 28,
          "largest image, width x height");
  integer(app, "max-frames", c.json.max_frames, 1, 10000000, "frames per batch");
  integer(app, "max-batches", c.batch.max_batches_queued, 1, 100000, "batches not yet done");
  integer(app, "batch-ttl-s", c.batch.ttl_s, 0, 10 * kYear, "how long a finished batch is kept");
  integer(app, "max-disk-bytes", c.batch.max_disk_bytes, 0, 1LL << 60,
          "disk quota of the batches (507 past it)");
  integer(app, "min-free-bytes", c.batch.min_free_bytes, 0, 1LL << 50,
          "free space the batches leave on --data-dir's file system");
  for (CLI::Option* opt : app.get_options()) {
    if (opt == app.get_help_ptr()) continue;
    std::string env = "TERRELL_" + opt->get_lnames().front();
    for (char& ch : env) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(ch));
    opt->envname(env);
  }
}

}  // namespace

Result<ServiceConfig> parse_serve_args(int argc, char** argv, int first) {
  ServiceConfig c;
  CLI::App app;
  declare_serve_options(app, c);
  auto parsed = options::parse(app, argc, argv, first);
  if (!parsed) return parsed.error();
  if (*parsed == options::Parsed::help) {
    return make_error(ErrorCode::invalid_argument, "--help: see terrell serve --help", "help");
  }
  if (c.workers == 0)
    c.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (c.queue_capacity == 0) c.queue_capacity = static_cast<std::size_t>(4 * c.workers);
  if (c.memory_budget_bytes == 0) c.memory_budget_bytes = default_memory_budget();
  if (c.no_sky_reuse) c.sky_cache_bytes = 0;
  c.scene_limits.max_total_bytes = std::min(c.scene_limits.max_total_bytes, c.max_body_bytes);
  return c;
}

bool serve_help_asked(int argc, char** argv, int first) {
  ServiceConfig c;
  CLI::App app;
  declare_serve_options(app, c);
  auto parsed = options::parse(app, argc, argv, first);
  return parsed && *parsed == options::Parsed::help;
}

std::string serve_help() {
  ServiceConfig c;
  CLI::App app;
  declare_serve_options(app, c);
  return options::help(app);
}

}  // namespace terrell::service
