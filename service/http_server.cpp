// Terrell service: civetweb adapter (see http_server.h).
#include "service/http_server.h"

#include <civetweb.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

namespace terrell::service {

namespace {

const char* reason(int status) {
  switch (status) {
    case 200: return "OK";
    case 201: return "Created";
    case 202: return "Accepted";
    case 204: return "No Content";
    case 400: return "Bad Request";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 422: return "Unprocessable Content";
    case 429: return "Too Many Requests";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return "Status";
  }
}

int trampoline(mg_connection* conn, void* cbdata) {
  try {
    return static_cast<HttpServer*>(cbdata)->serve(conn);
  } catch (...) {
    // Nothing may cross into civetweb's C code; a response may already be half written.
    return 500;
  }
}

bool write_all(mg_connection* conn, const char* data, std::size_t size) {
  while (size > 0) {
    const std::size_t chunk = size < (1u << 20) ? size : (1u << 20);
    const int n = mg_write(conn, data, chunk);
    if (n <= 0) return false;  // the client went away
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void send(mg_connection* conn, const HttpResponse& r, bool head) {
  std::string out = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  std::size_t length = r.body.size();
  std::ifstream file;
  if (!r.body_file.empty()) {
    file.open(r.body_file, std::ios::binary | std::ios::ate);
    length = file ? static_cast<std::size_t>(file.tellg()) : 0;
    file.seekg(0);
  }
  for (const auto& [k, v] : r.headers) out += k + ": " + v + "\r\n";
  out += "Content-Length: " + std::to_string(length) + "\r\nConnection: close\r\n\r\n";
  if (!write_all(conn, out.data(), out.size()) || head) return;
  if (r.body_file.empty()) {
    write_all(conn, r.body.data(), r.body.size());
    return;
  }
  std::vector<char> buf(1u << 20);
  while (file && length > 0) {
    file.read(buf.data(), static_cast<std::streamsize>(std::min(buf.size(), length)));
    const auto got = static_cast<std::size_t>(file.gcount());
    if (got == 0 || !write_all(conn, buf.data(), got)) return;
    length -= got;
  }
}

std::once_flag g_init;

}  // namespace

HttpServer::HttpServer(App& app, HttpOptions options) : app_(app), options_(std::move(options)) {}

HttpServer::~HttpServer() { stop(); }

Status HttpServer::start() {
  std::call_once(g_init, [] { mg_init_library(0); });
  const std::string ports =
      (options_.host.find(':') != std::string::npos ? "[" + options_.host + "]" : options_.host) +
      ":" + std::to_string(options_.port);
  const std::string threads = std::to_string(options_.threads);
  const std::string timeout = std::to_string(options_.request_timeout_ms);
  // No document_root: civetweb never serves files.
  const char* opts[] = {"listening_ports",
                        ports.c_str(),
                        "num_threads",
                        threads.c_str(),
                        "request_timeout_ms",
                        timeout.c_str(),
                        "enable_keep_alive",
                        "no",
                        "max_request_size",
                        "65536",
                        nullptr};
  mg_callbacks callbacks;
  std::memset(&callbacks, 0, sizeof callbacks);
  ctx_ = mg_start(&callbacks, this, opts);
  if (ctx_ == nullptr) {
    return make_error(ErrorCode::io,
                      "cannot listen on " + ports + " (port in use or address not available)",
                      "port");
  }
  mg_set_request_handler(ctx_, "/", &trampoline, this);
  mg_server_port sp[4];
  const int n = mg_get_server_ports(ctx_, 4, sp);
  port_ = n > 0 ? sp[0].port : options_.port;
  return {};
}

void HttpServer::drain(int timeout_ms) {
  draining_ = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (in_flight_.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop();
}

void HttpServer::stop() {
  if (ctx_ != nullptr) {
    mg_stop(ctx_);  // waits for the worker threads, i.e. the requests in flight
    ctx_ = nullptr;
  }
}

int HttpServer::serve(mg_connection* conn) {
  if (draining_) {  // answered at once, so not counted as in flight
    HttpResponse r =
        problem_response(make_error(ErrorCode::unavailable, "the service is shutting down"));
    r.set("Retry-After", "1");
    send(conn, r, false);
    return r.status;
  }
  ++in_flight_;
  struct Guard {
    std::atomic<long>& n;
    ~Guard() { --n; }
  } guard{in_flight_};
  const mg_request_info* info = mg_get_request_info(conn);
  HttpRequest req;
  req.method = info->request_method != nullptr ? info->request_method : "";
  req.path = info->local_uri != nullptr ? info->local_uri : "/";
  req.query = info->query_string != nullptr ? info->query_string : "";
  for (int i = 0; i < info->num_headers; ++i) {
    std::string name = info->http_headers[i].name != nullptr ? info->http_headers[i].name : "";
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    req.headers[name] = info->http_headers[i].value != nullptr ? info->http_headers[i].value : "";
  }
  // The body, with our own bound: Content-Length over the limit is refused before reading;
  // a chunked body is read up to the limit.
  const long long declared = info->content_length;
  if (declared > 0 && static_cast<unsigned long long>(declared) > options_.max_body_bytes) {
    HttpResponse r = problem_response(make_error(
        ErrorCode::too_large,
        "the request body of " + std::to_string(declared) + " bytes is over the limit of " +
            std::to_string(options_.max_body_bytes) + " bytes",
        "body"));
    send(conn, app_.handle_rejected(req, r), false);
    return r.status;
  }
  std::vector<char> buf(64 * 1024);
  bool over = false;
  for (;;) {
    const int n = mg_read(conn, buf.data(), buf.size());
    if (n <= 0) break;  // end of body, or the client stopped sending (timeout)
    if (req.body.size() + static_cast<std::size_t>(n) > options_.max_body_bytes) {
      over = true;
      break;
    }
    req.body.append(buf.data(), static_cast<std::size_t>(n));
  }
  if (declared > 0 && !over && req.body.size() < static_cast<std::size_t>(declared)) {
    HttpResponse r = problem_response(
        make_error(ErrorCode::invalid_argument,
                   "the request body ended after " + std::to_string(req.body.size()) + " of " +
                       std::to_string(declared) + " bytes",
                   "body"),
        true);
    send(conn, app_.handle_rejected(req, r), false);
    return r.status;
  }
  if (over) {
    HttpResponse r =
        problem_response(make_error(ErrorCode::too_large,
                                    "the request body is over the limit of " +
                                        std::to_string(options_.max_body_bytes) + " bytes",
                                    "body"));
    send(conn, app_.handle_rejected(req, r), false);
    return r.status;
  }
  const HttpResponse r = app_.handle(req);
  send(conn, r, req.method == "HEAD");
  return r.status;
}

}  // namespace terrell::service
