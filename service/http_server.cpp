// Terrell service: civetweb adapter (see http_server.h).
#include "service/http_server.h"

#include <arpa/inet.h>
#include <civetweb.h>
#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <strings.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "api/problem.h"
#include "renderer/scene/loader.h"
#include "service/access_log.h"

namespace terrell::service {

namespace {

const char* reason(int status) {
  switch (status) {
    case 200: return "OK";
    case 201: return "Created";
    case 100: return "Continue";
    case 202: return "Accepted";
    case 204: return "No Content";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 417: return "Expectation Failed";
    case 431: return "Request Header Fields Too Large";
    case 422: return "Unprocessable Content";
    case 429: return "Too Many Requests";
    case 500: return "Internal Server Error";
    case 501: return "Not Implemented";
    case 503: return "Service Unavailable";
    case 507: return "Insufficient Storage";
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

// Writes the answer: its headers, Content-Length, whether the connection stays open (`keep`;
// "Connection: keep-alive" only where HTTP/1.0 needs it said), then the body unless `head`.
void send(mg_connection* conn, const HttpResponse& r, bool head, bool keep, bool http10) {
  std::string out = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  for (const auto& [k, v] : r.headers) out += k + ": " + v + "\r\n";
  out += "Content-Length: " + std::to_string(r.body_bytes()) + "\r\n";
  if (!keep) {
    out += "Connection: close\r\n";
  } else if (http10) {
    out += "Connection: keep-alive\r\n";
  }
  out += "\r\n";
  // A small body goes out with the head, in one write.
  if (!head && r.parts.empty() && r.body.size() <= (64u << 10)) {
    out += r.body;
    write_all(conn, out.data(), out.size());
    return;
  }
  if (!write_all(conn, out.data(), out.size()) || head) return;
  if (r.parts.empty()) {
    write_all(conn, r.body.data(), r.body.size());
    return;
  }
  std::vector<char> buf(1u << 20);  // on the heap: civetweb's threads have small stacks
  for (const BodyPart& part : r.parts) {
    if (part.file.empty()) {
      if (!write_all(conn, part.bytes.data(), part.bytes.size())) return;
      continue;
    }
    std::ifstream file(part.file, std::ios::binary);
    std::uint64_t left = part.file_bytes;
    while (file && left > 0) {
      file.read(buf.data(),
                static_cast<std::streamsize>(std::min<std::uint64_t>(buf.size(), left)));
      const auto got = static_cast<std::size_t>(file.gcount());
      if (got == 0 || !write_all(conn, buf.data(), got)) return;
      left -= got;
    }
    if (left > 0) {
      // The file is shorter than announced (removed meanwhile): end the connection, so the
      // client sees a body cut short rather than the next part where this one's bytes belong.
      mg_disable_connection_keep_alive(conn);
      return;
    }
  }
}

using Clock = std::chrono::steady_clock;

// Port and printable address of a socket address (IPv4 or IPv6); port 0 for anything else.
std::pair<int, std::string> endpoint(const sockaddr_storage& a) {
  char text[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    sockaddr_in in{};
    std::memcpy(&in, &a, sizeof in);
    ::inet_ntop(AF_INET, &in.sin_addr, text, sizeof text);
    return {ntohs(in.sin_port), text};
  }
  if (a.ss_family == AF_INET6) {
    sockaddr_in6 in6{};
    std::memcpy(&in6, &a, sizeof in6);
    ::inet_ntop(AF_INET6, &in6.sin6_addr, text, sizeof text);
    return {ntohs(in6.sin6_port), text};
  }
  return {0, {}};
}

// The connected socket whose peer is addr:port (as civetweb prints them in mg_request_info)
// and whose local port is local_port, or -1. civetweb does not expose a connection's socket,
// so it is looked for among the process's descriptors. (Two live connections could share
// these only if one peer port reached two of our local addresses at once.)
int find_socket(const std::string& addr, int port, int local_port) {
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return -1;
  int found = -1;
  while (const dirent* e = ::readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0') continue;  // "." and ".."
    sockaddr_storage peer{}, local{};
    socklen_t peer_len = sizeof peer, local_len = sizeof local;
    const int s = static_cast<int>(fd);
    if (::getpeername(s, reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0 ||
        ::getsockname(s, reinterpret_cast<sockaddr*>(&local), &local_len) != 0) {
      continue;  // not a connected socket
    }
    if (endpoint(peer) == std::pair<int, std::string>(port, addr) &&
        endpoint(local).first == local_port) {
      found = s;
      break;
    }
  }
  ::closedir(dir);
  return found;
}

// Ends a connection whose request body is not wanted (refused early, or cut at its deadline),
// without waiting on the body as such. civetweb reads and discards every unread body byte
// after a handler returns (so a refused `Content-Length: 9223372036854775807` would hold the
// thread for as long as the client sends, or a read timeout per wait if it does not). Here our
// answer is followed by a FIN, and what the client still sends is read and dropped, as
// nginx's lingering close does, so that a client that sends its whole body before it reads
// (most do) still reads the answer: until the client closes, goes quiet for kLingerQuietMs,
// or `linger_ms` have passed. Then the connection is aborted (connect AF_UNSPEC), so
// civetweb's discard loop ends at once and its close is a plain close of the descriptor.
constexpr int kLingerQuietMs = 500;

void end_connection(int fd, int linger_ms) {
  if (fd < 0) return;
  ::shutdown(fd, SHUT_WR);
  const auto until = Clock::now() + std::chrono::milliseconds(linger_ms);
  std::vector<char> sink(64 * 1024);  // on the heap: civetweb's threads have small stacks
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::min<long>(left.count(), kLingerQuietMs))) <= 0) break;
    const ssize_t n = ::recv(fd, sink.data(), sink.size(), MSG_DONTWAIT);
    if (n <= 0) break;  // the client closed (or the read side was shut down)
  }
  sockaddr unspec{};
  unspec.sa_family = AF_UNSPEC;
  ::connect(fd, &unspec, sizeof unspec);
}

// The socket of civetweb's connection, found by its endpoints (see find_socket).
int socket_of(const mg_request_info& info) {
  return find_socket(info.remote_addr, info.remote_port, info.server_port);
}

}  // namespace

// Ends request-body reads at their deadline. civetweb's request_timeout_ms bounds each wait for
// data, not the body: a client that sends a byte every few seconds would hold a worker thread
// for ever (mg_read returns only when its buffer is full or the socket is quiet for the whole
// timeout). When a read is still going at its deadline, this thread finds the connection's
// socket and shuts down its reading side: the blocked mg_read returns at once and the handler
// answers 408 (the writing side still works). One thread for the server; a read is watched
// from arm() to disarm(), and the socket is touched only in between, while its handler is
// still inside serve() and civetweb cannot close it.
class BodyWatchdog {
 public:
  BodyWatchdog() : thread_([this] { run(); }) {}
  ~BodyWatchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  BodyWatchdog(const BodyWatchdog&) = delete;
  BodyWatchdog& operator=(const BodyWatchdog&) = delete;

  std::uint64_t arm(Clock::time_point deadline, const mg_request_info& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t id = next_++;
    watched_[id] = Watched{deadline, info.remote_addr, info.remote_port, info.server_port, false};
    wake_.notify_all();
    return id;
  }
  // True when the deadline fired, i.e. the reading side was shut down.
  bool disarm(std::uint64_t id) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = watched_.find(id);
    if (it == watched_.end()) return false;
    const bool fired = it->second.fired;
    watched_.erase(it);
    return fired;
  }

 private:
  struct Watched {
    Clock::time_point deadline;
    std::string addr;
    int port = 0;
    int local_port = 0;
    bool fired = false;
  };

  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      const auto now = Clock::now();
      auto next = Clock::time_point::max();
      for (auto& [id, w] : watched_) {
        if (w.fired) continue;
        if (w.deadline <= now) {
          const int fd = find_socket(w.addr, w.port, w.local_port);
          if (fd >= 0) ::shutdown(fd, SHUT_RD);
          w.fired = true;
        } else {
          next = std::min(next, w.deadline);
        }
      }
      if (next == Clock::time_point::max()) {
        wake_.wait(lock);
      } else {
        wake_.wait_until(lock, next);
      }
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::uint64_t, Watched> watched_;
  std::uint64_t next_ = 1;
  bool stop_ = false;
  std::thread thread_;  // last: started once the rest is constructed
};

namespace {

// 408 problem+json: the body did not arrive within the request timeout.
HttpResponse body_timeout_response(int timeout_ms, std::size_t got, long long declared) {
  api::Problem p;
  p.status = 408;
  p.type = "/problems/request-timeout";
  p.title = "Request timeout";
  p.detail = "the request body did not arrive within the request timeout of " +
             std::to_string(timeout_ms) + " ms (" + std::to_string(got) + " of " +
             (declared >= 0 ? std::to_string(declared) : std::string("unknown")) +
             " bytes received)";
  p.field = "body";
  HttpResponse r;
  r.status = 408;
  r.set("Content-Type", "application/problem+json");
  r.body = api::to_json(p);
  return r;
}

HttpResponse malformed(const std::string& message, const std::string& field) {
  return problem_response(make_error(ErrorCode::invalid_argument, message, field), true);
}

// The request's path, percent-decoded by us (civetweb's decode_url is off, so that an encoded
// NUL cannot cut the path short): a malformed escape or a decoded control character is 400.
Result<std::string> decode_path(const char* raw) {
  if (raw == nullptr) return std::string("/");
  auto path = scene::percent_decode(raw);
  if (!path) return make_error(ErrorCode::invalid_argument, "the path has a malformed %-escape");
  for (const char c : *path) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      return make_error(ErrorCode::invalid_argument,
                        "the path holds a control character (after %-decoding)");
    }
  }
  return path;
}

// Content-Length and Transfer-Encoding as RFC 9112 has them: every Content-Length is decimal
// digits alone and they agree; no Content-Length beside Transfer-Encoding; only "chunked".
Status check_framing(const mg_request_info& info) {
  std::string length;
  bool chunked = false, has_length = false;
  for (int i = 0; i < info.num_headers; ++i) {
    const char* name = info.http_headers[i].name;
    const std::string value =
        info.http_headers[i].value != nullptr ? info.http_headers[i].value : "";
    if (name == nullptr) continue;
    if (::strcasecmp(name, "Content-Length") == 0) {
      const bool digits =
          !value.empty() && std::all_of(value.begin(), value.end(),
                                        [](unsigned char c) { return std::isdigit(c) != 0; });
      if (!digits) {
        return make_error(ErrorCode::invalid_argument,
                          "Content-Length must be decimal digits (got '" + value + "')",
                          "Content-Length");
      }
      if (has_length && value != length) {
        return make_error(ErrorCode::invalid_argument, "two different Content-Length headers",
                          "Content-Length");
      }
      has_length = true;
      length = value;
    } else if (::strcasecmp(name, "Transfer-Encoding") == 0) {
      if (::strcasecmp(value.c_str(), "chunked") != 0) {
        return make_error(ErrorCode::invalid_argument,
                          "Transfer-Encoding '" + value + "' is not supported (only chunked)",
                          "Transfer-Encoding");
      }
      chunked = true;
    }
  }
  if (chunked && has_length) {
    return make_error(ErrorCode::invalid_argument,
                      "a request must not have both Content-Length and Transfer-Encoding",
                      "Content-Length");
  }
  return {};
}

// Whether the comma-separated header value lists `token` (case-insensitive).
bool has_token(const std::string& value, const char* token) {
  std::size_t i = 0;
  while (i < value.size()) {
    std::size_t j = value.find(',', i);
    if (j == std::string::npos) j = value.size();
    std::string item = value.substr(i, j - i);
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    item = b == std::string::npos ? std::string() : item.substr(b, e - b + 1);
    if (::strcasecmp(item.c_str(), token) == 0) return true;
    i = j + 1;
  }
  return false;
}

// The request id on the answer (X-Request-Id) and, for a problem, as its `instance`.
void stamp(HttpResponse& r, const std::string& id) {
  r.set("X-Request-Id", id);
  if (r.header("Content-Type") == "application/problem+json") {
    r.body = api::with_instance(r.body, "urn:terrell:request:" + id);
  }
}

// The batch a request is about: the id in its path, or the one its answer created.
std::string batch_of(const HttpRequest& req, const HttpResponse& r) {
  static const std::string kPrefix = "/v1/batches/";
  std::string where = req.path.rfind(kPrefix, 0) == 0 ? req.path : r.header("Location");
  if (where.rfind(kPrefix, 0) != 0) return {};
  where = where.substr(kPrefix.size());
  return where.substr(0, where.find('/'));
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
  // civetweb's request_timeout_ms bounds the whole header read (from the connection's first
  // byte) and each later wait for a body byte or for the client to take our answer; the body
  // as a whole has our own deadline (request_timeout_ms, BodyWatchdog).
  const std::string timeout = std::to_string(options_.header_timeout_ms);
  const std::string keep_alive = options_.keep_alive_timeout_ms > 0 ? "yes" : "no";
  const std::string keep_alive_ms = std::to_string(std::max(options_.keep_alive_timeout_ms, 1));
  // No document_root: civetweb never serves files. decode_url off: the path is decoded here.
  const char* opts[] = {"listening_ports", ports.c_str(), "num_threads", threads.c_str(),
                        "request_timeout_ms", timeout.c_str(), "enable_keep_alive",
                        keep_alive.c_str(), "keep_alive_timeout_ms", keep_alive_ms.c_str(),
                        "decode_url", "no",
                        // Answers go out as written: with Nagle's algorithm a kept-alive
                        // connection's next answer waited for the client's delayed ACK (40 ms).
                        "tcp_nodelay", "1", "max_request_size", "65536", nullptr};
  mg_callbacks callbacks;
  std::memset(&callbacks, 0, sizeof callbacks);
  callbacks.http_error = &HttpServer::on_http_error;
  callbacks.connection_close = &HttpServer::on_connection_close;
  if (!watchdog_) watchdog_ = std::make_unique<BodyWatchdog>();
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

// civetweb 1.15 hands its init_connection callback no client address (mg_get_request_info
// answers null until a request head is read), so the cap counts a client's requests from
// their head on: the bodies being read and the renders in flight, per address.
bool HttpServer::admit(const std::string& client) {
  if (options_.max_requests_per_client <= 0) return true;
  std::lock_guard<std::mutex> lock(clients_mutex_);
  int& n = clients_[client];
  if (n >= options_.max_requests_per_client) return false;
  ++n;
  return true;
}

void HttpServer::release(const std::string& client) {
  if (options_.max_requests_per_client <= 0) return;
  std::lock_guard<std::mutex> lock(clients_mutex_);
  const auto it = clients_.find(client);
  if (it == clients_.end()) return;
  if (--it->second <= 0) clients_.erase(it);
}

bool HttpServer::wait_idle(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (in_flight_.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return in_flight_.load() == 0;
}

void HttpServer::stop() {
  if (ctx_ != nullptr) {
    mg_stop(ctx_);  // waits for the worker threads, i.e. the requests in flight
    ctx_ = nullptr;
  }
  watchdog_.reset();  // after mg_stop: no handler is left to watch
}

// Writes the answer (with the request's id) and its access-log line.
void HttpServer::answer(mg_connection* conn, const HttpRequest& req, HttpResponse& r, bool keep) {
  stamp(r, req.id);
  const bool head = req.method == "HEAD";
  send(conn, r, head, keep, req.http10);
  AccessRecord a;
  a.time = log_time_now();
  a.request_id = req.id;
  a.client = req.client;
  a.method = req.method;
  a.path = req.path;
  a.status = r.status;
  a.bytes = head ? 0 : static_cast<std::size_t>(r.body_bytes());
  a.duration_ms = std::chrono::duration<double, std::milli>(Clock::now() - req.started).count();
  a.server_timing = r.header("Server-Timing");
  a.batch = batch_of(req, r);
  a.principal = req.principal.value_or("");
  write_access(std::cerr, a, options_.log_format);
}

// Kept-alive connections waiting for their next request may hold at most half the connection
// threads (the rest serve new connections): past that, answers close their connections. A
// connection counts as waiting from its kept answer to its next request head or its close: the
// kIdle bit of civetweb's per-connection user data, whose other bits count its requests (a new
// connection starts at zero).
namespace {
constexpr std::uintptr_t kIdle = std::uintptr_t{1} << 31;
}

void HttpServer::claim_connection(mg_connection* conn) {
  const auto v = reinterpret_cast<std::uintptr_t>(mg_get_user_connection_data(conn));
  if ((v & kIdle) == 0) return;
  --idle_kept_;
  mg_set_user_connection_data(conn, reinterpret_cast<void*>(v & ~kIdle));
}

void HttpServer::on_connection_close(const mg_connection* conn) {
  const auto v = reinterpret_cast<std::uintptr_t>(mg_get_user_connection_data(conn));
  auto* server = static_cast<HttpServer*>(mg_get_user_data(mg_get_context(conn)));
  if ((v & kIdle) != 0 && server != nullptr) --server->idle_kept_;
}

// Whether the connection stays open after this request: the client asks for it (HTTP/1.1 by
// default, 1.0 with Connection: keep-alive, as civetweb decides), keep-alive is on, the
// service is not draining, the connection is under its request cap and a waiting place is free.
bool HttpServer::keep_connection(mg_connection* conn, const HttpRequest& req) {
  const auto n = (reinterpret_cast<std::uintptr_t>(mg_get_user_connection_data(conn)) & ~kIdle) + 1;
  const std::string connection = req.header("connection");
  bool keep = options_.keep_alive_timeout_ms > 0 && !draining_ &&
              n < static_cast<std::uintptr_t>(options_.max_requests_per_connection);
  if (!connection.empty() && !has_token(connection, "keep-alive")) keep = false;
  if (connection.empty() && req.http10) keep = false;
  if (keep && ++idle_kept_ > std::max(1, options_.threads / 2)) {
    --idle_kept_;
    keep = false;
  }
  mg_set_user_connection_data(conn, reinterpret_cast<void*>(keep ? (n | kIdle) : n));
  if (!keep) mg_disable_connection_keep_alive(conn);
  return keep;
}

// Answers a request whose body is not read (refused before it, or cut at its deadline), and
// ends the connection without waiting for that body.
int HttpServer::refuse(mg_connection* conn, const HttpRequest& req, HttpResponse r) {
  r = app_.handle_rejected(req, std::move(r));
  mg_disable_connection_keep_alive(conn);
  answer(conn, req, r, false);
  // A body within the limit (refused for memory, say, or malformed) may take the request's
  // time to arrive; one over it, or of no declared size, gets only linger_ms.
  const mg_request_info& info = *mg_get_request_info(conn);
  const bool fits = info.content_length > 0 &&
                    static_cast<unsigned long long>(info.content_length) <= options_.max_body_bytes;
  end_connection(socket_of(info), fits ? options_.request_timeout_ms : options_.linger_ms);
  return r.status;
}

// civetweb's own refusals (a request head it cannot parse, a method it does not know, a head
// over max_request_size) as problem+json. A method civetweb does not know (TRACE, QUERY, ...)
// is answered as the resource answers any method it does not take: 405 with Allow (404 for no
// resource). civetweb closes the connection afterwards.
int HttpServer::on_http_error(mg_connection* conn, int status, const char* message) {
  try {
    auto* server = static_cast<HttpServer*>(mg_get_user_data(mg_get_context(conn)));
    if (server == nullptr) return 1;
    const mg_request_info* info = mg_get_request_info(conn);
    HttpRequest req;
    req.started = Clock::now();
    req.id = request_id("");
    req.client = info != nullptr ? info->remote_addr : "";
    // The head parsed up to its version, so the method is what civetweb refused.
    const bool unknown_method = status == 400 && info != nullptr &&
                                info->request_method != nullptr && info->request_uri != nullptr &&
                                info->http_version != nullptr &&
                                (std::strcmp(info->http_version, "1.1") == 0 ||
                                 std::strcmp(info->http_version, "1.0") == 0);
    HttpResponse r;
    if (unknown_method) {
      req.method = std::string(info->request_method).substr(0, 32);
      const std::string raw(info->request_uri);
      auto path = decode_path(raw.substr(0, raw.find('?')).c_str());
      req.path = path ? *path : std::string("/");
      r = server->app_.handle(req);
    } else {
      r.status = status;
      r.set("Content-Type", "application/problem+json");
      r.body = api::to_json(
          api::make_problem(status, reason(status), message != nullptr ? message : "", "request"));
      r = server->app_.handle_rejected(req, std::move(r));
    }
    server->answer(conn, req, r, false);
    return 0;
  } catch (...) {
    return 1;  // civetweb's own plain answer
  }
}

int HttpServer::serve(mg_connection* conn) {
  claim_connection(conn);
  const mg_request_info* info = mg_get_request_info(conn);
  HttpRequest req;
  req.started = Clock::now();
  req.method = info->request_method != nullptr ? info->request_method : "";
  req.query = info->query_string != nullptr ? info->query_string : "";
  req.client = info->remote_addr;
  req.http10 = info->http_version != nullptr && std::strcmp(info->http_version, "1.0") == 0;
  for (int i = 0; i < info->num_headers; ++i) {
    std::string name = info->http_headers[i].name != nullptr ? info->http_headers[i].name : "";
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    req.headers[name] = info->http_headers[i].value != nullptr ? info->http_headers[i].value : "";
  }
  req.id = request_id(req.header("x-request-id"));
  auto path = decode_path(info->local_uri);
  req.path = path ? *path : std::string("/");
  if (draining_) {  // answered at once, so not counted as in flight
    HttpResponse r =
        problem_response(make_error(ErrorCode::unavailable, "the service is shutting down"));
    r.set("Retry-After", "1");
    return refuse(conn, req, std::move(r));
  }
  ++in_flight_;
  struct Guard {
    std::atomic<long>& n;
    ~Guard() { --n; }
  } guard{in_flight_};
  const std::string& client = req.client;
  if (!admit(client)) {
    HttpResponse r = problem_response(
        make_error(ErrorCode::overloaded, "this client already has " +
                                              std::to_string(options_.max_requests_per_client) +
                                              " requests in progress (the per-client limit)"));
    r.set("Retry-After", "1");
    return refuse(conn, req, std::move(r));
  }
  struct Admitted {
    HttpServer& server;
    const std::string& client;
    ~Admitted() { server.release(client); }
  } admitted{*this, client};
  if (!path) return refuse(conn, req, malformed(path.error().message, "path"));
  if (auto st = check_framing(*info); !st) {
    return refuse(conn, req, malformed(st.error().message, st.error().field));
  }
  // Before the body: a client without a token sends no more than its head.
  std::string who;
  if (auto r = app_.refuse_unauthorized(req, &who)) return refuse(conn, req, std::move(*r));
  req.principal = std::move(who);
  // The body, with our own bounds: Content-Length over the limit, or more than the memory
  // budget can hold now, is refused before reading; a chunked body is read up to the limit.
  const long long declared = info->content_length;
  if (declared > 0 && static_cast<unsigned long long>(declared) > options_.max_body_bytes) {
    return refuse(
        conn, req,
        problem_response(make_error(ErrorCode::too_large,
                                    "the request body of " + std::to_string(declared) +
                                        " bytes is over the limit of " +
                                        std::to_string(options_.max_body_bytes) + " bytes",
                                    "body")));
  }
  MemoryBudget::Reservation memory;
  if (options_.memory != nullptr) {
    memory = options_.memory->empty();
    const auto expected = static_cast<std::size_t>(declared > 0 ? declared : 0);
    if (auto st = memory.grow(expected * kBodyMemoryFactor, "the request body and its copies");
        !st) {
      return refuse(conn, req, problem_response(st.error()));
    }
  }
  if (auto r = expect_continue(conn, req, declared)) return refuse(conn, req, std::move(*r));
  if (auto r = read_body(conn, *info, memory, req)) return refuse(conn, req, std::move(*r));
  const bool keep = keep_connection(conn, req);
  HttpResponse r = app_.handle(req);
  answer(conn, req, r, keep);
  return r.status;
}

// Expect: 100-continue (HTTP/1.1, a body to come) is answered "100 Continue" once the request
// has passed every check that needs no body, so that the client sends it only when it will be
// read; any other expectation is 417. HTTP/1.0 requests' Expect is ignored (RFC 9110).
std::optional<HttpResponse> HttpServer::expect_continue(mg_connection* conn, const HttpRequest& req,
                                                        long long declared) {
  const std::string expect = req.header("expect");
  if (expect.empty() || req.http10) return std::nullopt;
  if (::strcasecmp(expect.c_str(), "100-continue") != 0) {
    HttpResponse r;
    r.status = 417;
    r.set("Content-Type", "application/problem+json");
    r.body = api::to_json(api::make_problem(417, "Expectation Failed",
                                            "only Expect: 100-continue is understood", "Expect"));
    return r;
  }
  if (declared == 0) return std::nullopt;
  static const char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
  write_all(conn, kContinue, sizeof kContinue - 1);
  return std::nullopt;
}

// Reads the whole body into req.body, or returns the answer that refuses it. All of it must
// arrive within the request timeout, counted from here: the watchdog cuts a read that is still
// going then (see BodyWatchdog), and a read that returns late ends the loop.
std::optional<HttpResponse> HttpServer::read_body(mg_connection* conn, const mg_request_info& info,
                                                  MemoryBudget::Reservation& memory,
                                                  HttpRequest& req) {
  const long long declared = info.content_length;
  const bool chunked = declared < 0 && !req.header("transfer-encoding").empty();
  const auto deadline = Clock::now() + std::chrono::milliseconds(options_.request_timeout_ms);
  struct Watch {
    BodyWatchdog& dog;
    std::uint64_t id;
    bool fired = false;
    bool disarm() {
      if (id != 0) fired = dog.disarm(id);
      id = 0;
      return fired;
    }
    ~Watch() { disarm(); }
  } watch{*watchdog_, declared == 0 ? 0 : watchdog_->arm(deadline, info)};
  // A declared body is within the limit and already reserved: one allocation, no doubling.
  if (declared > 0) req.body.reserve(static_cast<std::size_t>(declared));
  std::vector<char> buf(64 * 1024);
  bool over = false, late = false, broken = false;
  while (declared != 0) {
    const int n = mg_read(conn, buf.data(), buf.size());
    if (n < 0) broken = true;  // a read error, a stall, or a malformed chunk
    if (n <= 0) break;         // end of body, the client stopped sending, or the watchdog cut it
    if (req.body.size() + static_cast<std::size_t>(n) > options_.max_body_bytes) {
      over = true;
      break;
    }
    if (declared < 0 && memory.budget_bound()) {
      if (auto st = memory.grow(static_cast<std::size_t>(n) * kBodyMemoryFactor,
                                "the request body and its copies");
          !st) {
        return problem_response(st.error());
      }
    }
    req.body.append(buf.data(), static_cast<std::size_t>(n));
    if (declared > 0 && req.body.size() >= static_cast<std::size_t>(declared)) break;
    if (Clock::now() >= deadline) {
      late = true;
      break;
    }
  }
  late = watch.disarm() || late;
  if (over) {
    return problem_response(make_error(ErrorCode::too_large,
                                       "the request body is over the limit of " +
                                           std::to_string(options_.max_body_bytes) + " bytes",
                                       "body"));
  }
  const bool complete =
      declared > 0 ? req.body.size() >= static_cast<std::size_t>(declared) : !late && !broken;
  if (complete) return std::nullopt;
  // Short of its end: 408 if the time ran out (civetweb's own read timeout, a stall, ends no
  // earlier than the deadline), else 400 (the client ended the body early, or a chunked body
  // was malformed or cut off).
  if (late || Clock::now() >= deadline) {
    return body_timeout_response(options_.request_timeout_ms, req.body.size(), declared);
  }
  if (chunked) {
    return malformed("the chunked request body is malformed or ended before its last chunk",
                     "body");
  }
  return malformed("the request body ended after " + std::to_string(req.body.size()) + " of " +
                       std::to_string(declared) + " bytes",
                   "body");
}

}  // namespace terrell::service
