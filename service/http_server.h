// Terrell service: the civetweb adapter. Every URI goes to one handler that reads the request
// (the body with our own bounded loop: at most max_body_bytes, and all of it within
// request_timeout_ms or 408), calls App::handle and writes the response. No document_root is
// set, so civetweb's file serving (CVE-2025-55763) is never reached, and no exception crosses
// civetweb's C callbacks.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "renderer/core/result.h"
#include "service/access_log.h"
#include "service/app.h"
#include "service/memory_budget.h"

struct mg_context;
struct mg_connection;
struct mg_request_info;

namespace terrell::service {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port; port() tells which
  // civetweb's connection threads, one per open connection. Threads that wait on a socket cost
  // little (an untouched stack, a 64 KiB request buffer), and every slow client holds one
  // until its header timeout: enough of them that a handful of slow clients cannot take them
  // all (ServiceConfig::http_threads says how the default was sized).
  int threads = 256;
  // The whole request head must arrive within this (civetweb's request_timeout_ms, which also
  // bounds each wait for a body byte and for the client to take our answer).
  int header_timeout_ms = 5000;
  // Our deadline for a whole request body, from the start of its read (then 408).
  int request_timeout_ms = 30000;
  std::size_t max_body_bytes = 64u << 20;
  // Requests one client address may have in progress at once (from their head on: bodies
  // being read, renders in flight); more are answered 503 at once. 0: no cap (behind a proxy,
  // whose address every request has, leave it to the proxy's own limit_conn).
  int max_requests_per_client = 64;
  // After an answer that leaves a body over max_body_bytes (or of no declared size) unread:
  // how long what the client still sends is read and dropped before the connection is
  // aborted. A body within the limit gets up to request_timeout_ms; either way the reading
  // stops once the client is quiet for half a second.
  int linger_ms = 1000;
  // HTTP/1.1 keep-alive (and 1.0 with Connection: keep-alive): how long a connection waits for
  // its next request head (0: every answer closes), and how many requests it may carry. A
  // kept-alive connection holds one of `threads` while it waits, as a slow head does.
  int keep_alive_timeout_ms = 5000;
  int max_requests_per_connection = 100;
  // One access-log line per request on stderr (access_log.h).
  LogFormat log_format = LogFormat::text;
  // When set, request bodies (kBodyMemoryFactor times their size) are reserved against it
  // before they are read.
  MemoryBudget* memory = nullptr;
};

// A request body is held as received and, while it is parsed, as up to two more copies (the
// multipart parts or the decoded base64, then the scene's file set): what a body reserves.
inline constexpr std::size_t kBodyMemoryFactor = 3;

class BodyWatchdog;  // http_server.cpp

class HttpServer {
 public:
  HttpServer(App& app, HttpOptions options);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  Status start();
  // A drain: start_draining() answers new requests 503 (Retry-After) from now on; wait_idle()
  // waits up to `timeout_ms` for the requests in flight to finish writing their responses
  // (true when none is left); then stop(). civetweb refuses writes once mg_stop has begun, so
  // the wait must come first.
  void start_draining() { draining_ = true; }
  bool wait_idle(int timeout_ms);
  // Stops at once (requests in flight lose their responses).
  void stop();
  int port() const { return port_; }
  long in_flight() const { return in_flight_.load(); }

  // civetweb's request callback (public for the C trampoline).
  int serve(mg_connection* conn);
  // civetweb's error callback: its own refusals as problem+json.
  static int on_http_error(mg_connection* conn, int status, const char* message);
  // civetweb's close callback: a kept-alive connection stops counting as waiting.
  static void on_connection_close(const mg_connection* conn);

 private:
  App& app_;
  HttpOptions options_;
  mg_context* ctx_ = nullptr;
  int port_ = 0;
  std::atomic<long> in_flight_{0};
  std::atomic<bool> draining_{false};
  std::unique_ptr<BodyWatchdog> watchdog_;  // ends body reads at their deadline
  std::mutex clients_mutex_;
  std::map<std::string, int> clients_;  // requests in progress per client address

  // Counts a request against its client's cap; false (not counted) when it is over.
  bool admit(const std::string& client);
  void release(const std::string& client);

  int refuse(mg_connection* conn, const HttpRequest& req, HttpResponse response);
  void answer(mg_connection* conn, const HttpRequest& req, HttpResponse& r, bool keep);
  bool keep_connection(mg_connection* conn, const HttpRequest& req);
  void claim_connection(mg_connection* conn);  // a waiting connection's next request arrived
  std::atomic<int> idle_kept_{0};              // kept-alive connections waiting
  std::optional<HttpResponse> expect_continue(mg_connection* conn, const HttpRequest& req,
                                              long long declared);
  std::optional<HttpResponse> read_body(mg_connection* conn, const mg_request_info& info,
                                        MemoryBudget::Reservation& memory, HttpRequest& req);
};

}  // namespace terrell::service
