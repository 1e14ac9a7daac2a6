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
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/terrell_binary.h"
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

// A suite whose tests share one `terrell serve`, started before its first test and stopped
// after its last: Suite::server_arguments(data_dir) gives the server's arguments, data_dir a
// fresh folder for the suite.
template <typename Suite>
class SharedServerSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = std::make_unique<std::string>(
        fresh_dir("suite", ::testing::UnitTest::GetInstance()->current_test_suite()->name()));
    server_ = std::make_unique<ServerProcess>(terrell_binary(), Suite::server_arguments(*data_));
  }
  static void TearDownTestSuite() {
    server_.reset();
    data_.reset();
  }
  void SetUp() override { TERRELL_NEED_SERVER(*server_); }
  int port() const { return server_->port(); }
  static inline std::unique_ptr<ServerProcess> server_;
  static inline std::unique_ptr<std::string> data_;
};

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

}  // namespace terrell::testing
