// Terrell service: the HTTP API as a plain function of a request, independent of civetweb (so
// handlers are tested without a server). Routes, body parsing, problem+json errors, the
// Server-Timing header, metrics. Never throws: every failure becomes a response.
#pragma once

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "renderer/context/context.h"
#include "service/access_policy.h"
#include "service/batch_manager.h"
#include "service/body_part.h"
#include "service/config.h"
#include "service/frame_renderer.h"
#include "service/memory_budget.h"
#include "service/metrics.h"
#include "service/scene_store.h"

namespace terrell::service {

struct HttpRequest {
  std::string method;                          // "GET", "POST", ...
  std::string path;                            // decoded path, no query
  std::string query;                           // raw query string
  std::map<std::string, std::string> headers;  // names lower-case
  std::string body;
  // What the server knows of the request besides its message.
  std::string id;      // X-Request-Id: the client's, when sane, else made up
  std::string client;  // the client's address
  // Who it acts as, once the server authenticated its head (access_policy.h); handle()
  // authenticates a request that has none yet.
  std::optional<std::string> principal;
  bool http10 = false;
  std::chrono::steady_clock::time_point started{};  // the head was read
  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
};

struct HttpResponse {
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
  std::vector<BodyPart> parts;  // when not empty, the body is these parts (streamed), not `body`
  void set(const std::string& name, const std::string& value) { headers.emplace_back(name, value); }
  // The value of the header `name` (any case), or empty.
  std::string header(const std::string& name) const {
    for (const auto& [k, v] : headers) {
      if (k.size() == name.size() &&
          std::equal(k.begin(), k.end(), name.begin(), [](char a, char b) {
            return std::tolower(static_cast<unsigned char>(a)) ==
                   std::tolower(static_cast<unsigned char>(b));
          })) {
        return v;
      }
    }
    return {};
  }
  std::uint64_t body_bytes() const {
    if (parts.empty()) return body.size();
    std::uint64_t n = 0;
    for (const BodyPart& p : parts) n += p.size();
    return n;
  }
};

// The status of the pool, as the app sees it (tests fake it).
class Readiness {
 public:
  virtual ~Readiness() = default;
  virtual bool ready() const = 0;
  virtual std::string why() const = 0;        // when not ready
  virtual std::string info_json() const = 0;  // backend, GL strings, workers
  virtual double queue_depth() const = 0;
  virtual double busy_workers() const = 0;
  virtual double gpu_scene_bytes() const { return 0.0; }    // uploaded scenes, all workers
  virtual double contexts_recycled() const { return 0.0; }  // PoolOptions::recycle_rss_bytes
  // The first render worker's context (empty until one is up): the build-info metric's labels.
  virtual context::ContextInfo context_info() const { return {}; }
};

class App {
 public:
  // batches may be null when the data folder cannot be used (batch routes then answer 503).
  // memory may be null (no service-wide budget: tests). `access` says which routes need a
  // bearer token; a request sees only the scenes and batches of its own principal.
  App(const ServiceConfig& config, FrameRenderer& renderer, Readiness& readiness,
      SceneStore& scenes, BatchManager* batches, Metrics& metrics, std::string batches_error = {},
      const MemoryBudget* memory = nullptr, AccessPolicy access = {});

  // Authenticates (a 401 unless the route is open or the token is known) unless the server
  // already did (HttpRequest::principal), then routes.
  HttpResponse handle(const HttpRequest& request);
  // The 401 a request's head earns (the server asks before it reads a body), else nullopt and
  // *principal set.
  std::optional<HttpResponse> refuse_unauthorized(const HttpRequest& request,
                                                  std::string* principal) const;
  // Counts a response the HTTP layer made itself (body over its limit, truncated) and returns it.
  HttpResponse handle_rejected(const HttpRequest& request, HttpResponse response);
  Metrics& metrics() { return metrics_; }

 private:
  // `who` is the request's principal: what it makes is its own, and it sees nothing else.
  HttpResponse route(const HttpRequest& request, const std::string& who, std::string* route_name);
  HttpResponse post_render(const HttpRequest& request, const std::string& who);
  HttpResponse post_scene(const HttpRequest& request, const std::string& who);
  HttpResponse get_scene(const std::string& id, const std::string& who);
  HttpResponse list_scenes(const std::string& who);
  HttpResponse delete_scene(const std::string& id, const std::string& who);
  HttpResponse post_batch(const HttpRequest& request, const std::string& who);
  HttpResponse get_batch(const std::string& id, const std::string& who);
  HttpResponse list_batches(const std::string& who);
  HttpResponse delete_batch(const std::string& id, const std::string& who);
  HttpResponse get_batch_frame(const std::string& id, const std::string& n, const std::string& who);
  HttpResponse get_batch_archive(const std::string& id, const std::string& who);
  // The batch's status when `who` made it; not_found (as for an unknown id) otherwise.
  Result<BatchStatus> own_batch(const std::string& id, const std::string& who) const;
  HttpResponse info();
  HttpResponse ready();

  const ServiceConfig& config_;
  FrameRenderer& renderer_;
  Readiness& readiness_;
  SceneStore& scenes_;
  BatchManager* batches_;
  Metrics& metrics_;
  std::string batches_error_;
  const MemoryBudget* memory_;
  AccessPolicy access_;
};

// A problem+json response.
HttpResponse problem_response(const Error& error, bool malformed = false);

}  // namespace terrell::service
