// Terrell service: the civetweb adapter. Every URI goes to one handler that reads the request
// (the body with our own bounded loop: at most max_body_bytes, and all of it within
// request_timeout_ms or 408), calls App::handle and writes the response. No document_root is
// set, so civetweb's file serving (CVE-2025-55763) is never reached, and no exception crosses
// civetweb's C callbacks.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "renderer/core/result.h"
#include "service/app.h"

struct mg_context;
struct mg_connection;

namespace terrell::service {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port; port() tells which
  int threads = 16;
  // civetweb's timeout of each socket read, and our deadline for a whole request body (from
  // the start of its read; a client still sending then gets 408).
  int request_timeout_ms = 30000;
  std::size_t max_body_bytes = 64u << 20;
};

class BodyWatchdog;  // http_server.cpp

class HttpServer {
 public:
  HttpServer(App& app, HttpOptions options);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  Status start();
  // Answers new requests 503 (Retry-After), waits up to `timeout_ms` for the requests in flight
  // to finish writing their responses, then stops. civetweb refuses writes once mg_stop has
  // begun, so the wait must come first.
  void drain(int timeout_ms);
  // Stops at once (requests in flight lose their responses).
  void stop();
  int port() const { return port_; }
  long in_flight() const { return in_flight_.load(); }

  // civetweb's request callback (public for the C trampoline).
  int serve(mg_connection* conn);

 private:
  App& app_;
  HttpOptions options_;
  mg_context* ctx_ = nullptr;
  int port_ = 0;
  std::atomic<long> in_flight_{0};
  std::atomic<bool> draining_{false};
  std::unique_ptr<BodyWatchdog> watchdog_;  // ends body reads at their deadline
};

}  // namespace terrell::service
