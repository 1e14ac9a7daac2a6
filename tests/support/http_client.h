// Terrell test support: a tiny blocking HTTP/1.1 client over POSIX sockets (loopback only),
// and a fixture helper that runs the real `terrell serve` as a child process.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace terrell::testing {

struct HttpResult {
  int status = 0;                              // 0: no response (connection failed)
  std::map<std::string, std::string> headers;  // names lower-case
  std::string body;
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

// Sends one request to 127.0.0.1:port and reads the response until the server closes.
HttpResult http_request(int port, const std::string& method, const std::string& path,
                        const std::string& body = {},
                        const std::map<std::string, std::string>& headers = {},
                        int timeout_ms = 60000);

// A raw loopback connection (a socket fd, -1 on failure), for clients that misbehave.
// `from`: the source address (another loopback address stands for another client).
int connect_raw(int port, const char* from = nullptr);

// A raw HTTP/1.1 response head (and what follows it) as HttpResult (status 0 if it is not one).
HttpResult parse_response(const std::string& raw);

// One client connection that sends requests and reads answers one at a time, by their
// Content-Length (the server keeps the connection open between them): keep-alive clients.
class RawConnection {
 public:
  explicit RawConnection(int port) : fd_(connect_raw(port)) {}
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  bool ok() const { return fd_ >= 0; }
  bool send(const std::string& bytes);
  // The next answer (status 0 if none came within timeout_ms). `head`: it has no body.
  HttpResult next(int timeout_ms = 10000, bool head = false);
  // Whether the server closes the connection within timeout_ms (with nothing more sent).
  bool closed_within(int timeout_ms);

 private:
  bool fill(std::chrono::steady_clock::time_point deadline);
  int fd_;
  std::string buf_;
  bool eof_ = false;
};

// Builds a multipart/form-data body; returns the Content-Type to send with it.
struct FormPart {
  std::string name;
  std::string filename;  // empty: a plain field
  std::string content_type;
  std::string bytes;
};
std::string multipart_body(const std::vector<FormPart>& parts, std::string* content_type);

// A running `terrell serve` on 127.0.0.1 with a free port. Its stdout and stderr (the access
// log among them) are read all the time by a thread of its own, so the server never blocks on a
// full pipe however many requests a test makes.
class ServerProcess {
 public:
  // Starts the binary with the args (after "serve"), waits for its "listening on" line and
  // for GET /readyz to answer 200. Check ok() afterwards.
  // With require_ready false, ok() once it listens (for services that start not ready).
  ServerProcess(const std::string& binary, const std::vector<std::string>& args,
                int ready_timeout_ms = 60000, bool require_ready = true);
  ~ServerProcess();  // SIGTERM and wait
  bool ok() const { return port_ > 0; }
  int port() const { return port_; }
  int pid() const { return pid_; }
  std::string log() const;  // what the server has written so far
  // SIGTERM, wait; returns the exit status (or -1).
  int terminate(int timeout_ms = 60000);
  // SIGKILL, wait.
  void kill_now();

 private:
  void read_output();  // the reader thread: the pipe into log_, until the server closes it
  void stop_reading();
  int pid_ = -1;
  int port_ = 0;
  int out_fd_ = -1;
  mutable std::mutex log_mutex_;
  std::string log_;
  std::atomic<bool> stop_{false};
  std::thread reader_;
};

}  // namespace terrell::testing
