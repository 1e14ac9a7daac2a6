// Terrell service: `terrell serve` settings (see config.h).
#include "service/config.h"

#include <cerrno>
#include <cstdlib>
#include <map>
#include <thread>

#include "service/memory_budget.h"

namespace terrell::service {

namespace {

struct Setting {
  const char* flag;  // without "--"
  const char* env;
};

const Setting kSettings[] = {
    {"port", "TERRELL_PORT"},
    {"host", "TERRELL_HOST"},
    {"workers", "TERRELL_WORKERS"},
    {"data-dir", "TERRELL_DATA_DIR"},
    {"backend", "TERRELL_BACKEND"},
    {"egl-device", "TERRELL_EGL_DEVICE"},
    {"queue", "TERRELL_QUEUE"},
    {"timeout-ms", "TERRELL_TIMEOUT_MS"},
    {"max-body-bytes", "TERRELL_MAX_BODY_BYTES"},
    {"scene-cache-bytes", "TERRELL_SCENE_CACHE_BYTES"},
    {"http-threads", "TERRELL_HTTP_THREADS"},
    {"max-image-pixels", "TERRELL_MAX_IMAGE_PIXELS"},
    {"max-frames", "TERRELL_MAX_FRAMES"},
    {"max-batches", "TERRELL_MAX_BATCHES"},
    {"batch-ttl-s", "TERRELL_BATCH_TTL_S"},
    {"max-disk-bytes", "TERRELL_MAX_DISK_BYTES"},
    {"min-free-bytes", "TERRELL_MIN_FREE_BYTES"},
    {"header-timeout-ms", "TERRELL_HEADER_TIMEOUT_MS"},
    {"max-requests-per-client", "TERRELL_MAX_REQUESTS_PER_CLIENT"},
    {"drain-timeout-ms", "TERRELL_DRAIN_TIMEOUT_MS"},
    {"memory-budget-bytes", "TERRELL_MEMORY_BUDGET_BYTES"},
    {"gpu-cache-bytes", "TERRELL_GPU_CACHE_BYTES"},
    {"max-concurrent-loads", "TERRELL_MAX_CONCURRENT_LOADS"},
};

Result<long long> number(const std::string& name, const std::string& v, long long lo,
                         long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi) {
    return make_error(ErrorCode::invalid_argument,
                      "--" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "] (got '" + v + "')",
                      name);
  }
  return n;
}

}  // namespace

Result<ServiceConfig> parse_serve_args(int argc, char** argv, int first) {
  std::map<std::string, std::string> values;
  for (const Setting& s : kSettings) {
    if (const char* e = std::getenv(s.env); e != nullptr && *e != '\0') values[s.flag] = e;
  }
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0)
      return make_error(ErrorCode::invalid_argument, "unexpected argument '" + a + "'");
    std::string name = a.substr(2), value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else {
      if (i + 1 >= argc)
        return make_error(ErrorCode::invalid_argument, "--" + name + " needs a value", name);
      value = argv[++i];
    }
    bool known = false;
    for (const Setting& s : kSettings) known = known || name == s.flag;
    if (!known) return make_error(ErrorCode::invalid_argument, "unknown option --" + name, name);
    values[name] = value;
  }
  ServiceConfig c;
  auto get = [&](const char* k) -> const std::string* {
    auto it = values.find(k);
    return it == values.end() ? nullptr : &it->second;
  };
  auto num = [&](const char* k, long long lo, long long hi, auto& dst) -> Status {
    if (const std::string* v = get(k)) {
      auto n = number(k, *v, lo, hi);
      if (!n) return n.error();
      dst = static_cast<std::remove_reference_t<decltype(dst)>>(*n);
    }
    return {};
  };
  for (auto st : {num("port", 0, 65535, c.port), num("workers", 0, 256, c.workers),
                  num("queue", 0, 100000, c.queue_capacity),
                  num("timeout-ms", 100, 3600000, c.request_timeout_ms),
                  num("max-body-bytes", 1024, 1LL << 34, c.max_body_bytes),
                  num("scene-cache-bytes", 1 << 20, 1LL << 40, c.scene_cache_bytes),
                  num("http-threads", 1, 1024, c.http_threads),
                  num("max-image-pixels", 1, 1LL << 28, c.limits.max_image_pixels),
                  num("max-frames", 1, 10000000, c.json.max_frames),
                  num("max-batches", 1, 100000, c.batch.max_batches_queued),
                  num("batch-ttl-s", 0, 10LL * 365 * 24 * 3600, c.batch.ttl_s),
                  num("max-disk-bytes", 0, 1LL << 60, c.batch.max_disk_bytes),
                  num("min-free-bytes", 0, 1LL << 50, c.batch.min_free_bytes),
                  num("header-timeout-ms", 100, 600000, c.header_timeout_ms),
                  num("max-requests-per-client", 0, 100000, c.max_requests_per_client),
                  num("drain-timeout-ms", 0, 3600000, c.drain_timeout_ms),
                  num("memory-budget-bytes", 0, 1LL << 46, c.memory_budget_bytes),
                  num("gpu-cache-bytes", 1 << 20, 1LL << 40, c.gpu_cache_bytes),
                  num("max-concurrent-loads", 1, 256, c.max_concurrent_loads)}) {
    if (!st) return st.error();
  }
  if (const std::string* v = get("host")) c.host = *v;
  if (const std::string* v = get("data-dir")) c.data_dir = *v;
  if (const std::string* v = get("backend")) {
    auto b = context::parse_backend(*v);
    if (!b) return Error{b.error().code, "--backend: " + b.error().message, "backend"};
    c.context.backend = *b;
  }
  if (const std::string* v = get("egl-device")) {
    auto n = number("egl-device", *v, 0, 1024);
    if (!n) return n.error();
    c.context.egl_device = static_cast<int>(*n);
  }
  if (c.workers == 0)
    c.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (c.queue_capacity == 0) c.queue_capacity = static_cast<std::size_t>(4 * c.workers);
  if (c.memory_budget_bytes == 0) c.memory_budget_bytes = default_memory_budget();
  c.scene_limits.max_total_bytes = std::min(c.scene_limits.max_total_bytes, c.max_body_bytes);
  return c;
}

}  // namespace terrell::service
