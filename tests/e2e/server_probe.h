// Terrell end-to-end tests: probing a running server as a client would, also a misbehaving
// one: raw loopback sockets (optionally from another 127.0.0.0/8 source address), raw HTTP
// answers, problem+json checks, a metric's value, the server's RSS.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/http_client.h"

namespace terrell::testing {

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline bool require_gl() {
  const char* req = std::getenv("TERRELL_REQUIRE_GL");
  return req != nullptr && std::string(req) == "1";
}

#define TERRELL_NEED_SERVER(s)                                                        \
  do {                                                                                \
    if (!(s).ok()) {                                                                  \
      if (require_gl()) {                                                             \
        FAIL() << "server did not become ready:\n" << (s).log();                      \
      }                                                                               \
      GTEST_SKIP() << "server did not become ready (no GL context?):\n" << (s).log(); \
    }                                                                                 \
  } while (0)

// A well-formed problem+json of a 4xx (or the given) status.
inline ::testing::AssertionResult is_problem(const HttpResult& r, int lo, int hi) {
  if (r.status < lo || r.status > hi) {
    return ::testing::AssertionFailure()
           << "status " << r.status << " not in [" << lo << ", " << hi << "]: " << r.body;
  }
  if (r.header("content-type") != "application/problem+json") {
    return ::testing::AssertionFailure()
           << "content-type '" << r.header("content-type") << "': " << r.body;
  }
  const nlohmann::json j = nlohmann::json::parse(r.body, nullptr, false);
  if (!j.is_object() || j.value("status", 0) != r.status ||
      j.value("title", std::string()).empty() || j.value("detail", std::string()).empty() ||
      j.value("type", std::string()).empty()) {
    return ::testing::AssertionFailure() << "not a problem document: " << r.body;
  }
  return ::testing::AssertionSuccess();
}

inline long rss_kib(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

inline double metric(int port, const std::string& name) {
  const auto m = http_request(port, "GET", "/metrics");
  std::size_t at = 0;
  while ((at = m.body.find(name, at)) != std::string::npos) {
    if ((at == 0 || m.body[at - 1] == '\n') && at + name.size() < m.body.size() &&
        (m.body[at + name.size()] == ' ' || m.body[at + name.size()] == '{')) {
      const std::size_t sp = m.body.find(' ', at);
      return std::atof(m.body.c_str() + sp + 1);
    }
    at += name.size();
  }
  return -1.0;
}

// A raw loopback connection, for clients that misbehave.
// `from`: the source address (another loopback address stands for another client).
inline int connect_raw(int port, const char* from = nullptr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (from != nullptr) {
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &src.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0) {
      ::close(fd);
      return -1;
    }
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Reads until the server closes or `timeout_ms` passes; returns what arrived.
inline std::string read_until_close(int fd, int timeout_ms, bool* closed) {
  std::string got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  *closed = false;
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) {
      *closed = true;
      break;
    }
    got.append(buf, static_cast<std::size_t>(n));
  }
  return got;
}

// A raw HTTP/1.1 response as HttpResult (status 0 if it is not one).
inline HttpResult parse_response(const std::string& raw) {
  HttpResult r;
  const auto end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || end == std::string::npos) return r;
  r.status = std::atoi(raw.c_str() + 9);
  for (std::size_t pos = raw.find("\r\n") + 2; pos < end;) {
    const std::size_t eol = raw.find("\r\n", pos);
    const std::string line = raw.substr(pos, eol - pos);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string name = line.substr(0, colon);
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      r.headers[name] = line.substr(line.find_first_not_of(' ', colon + 1));
    }
    pos = eol + 2;
  }
  r.body = raw.substr(end + 4);
  return r;
}

}  // namespace terrell::testing
