// terrell_bench's "http" section (see http_bench.h).
#include "tests/bench/http_bench.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "tests/support/http_client.h"

namespace terrell::bench {

namespace {

using Clock = std::chrono::steady_clock;
using testing::HttpResult;
using testing::RawConnection;

struct Request {
  std::string what, method, path, body;
  int count = 0;
};

std::string wire(const Request& r, bool close) {
  std::string s = r.method + " " + r.path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  if (close) s += "Connection: close\r\n";
  if (!r.body.empty()) {
    s += "Content-Type: application/json\r\nContent-Length: " + std::to_string(r.body.size()) +
         "\r\n";
  }
  return s + "\r\n" + r.body;
}

// Requests per second over kept-alive connections; 0 when an answer is not 200.
double kept_rate(int port, const Request& r) {
  const std::string bytes = wire(r, false);
  const auto t0 = Clock::now();
  auto conn = std::make_unique<RawConnection>(port);
  for (int i = 0; i < r.count; ++i) {
    if (!conn->send(bytes)) return 0.0;
    const HttpResult a = conn->next(60000);
    if (a.status != 200) return 0.0;
    if (a.header("connection") == "close") conn = std::make_unique<RawConnection>(port);
  }
  return r.count / std::chrono::duration<double>(Clock::now() - t0).count();
}

// Requests per second with a new connection each; 0 when an answer is not 200.
double fresh_rate(int port, const Request& r) {
  const auto t0 = Clock::now();
  for (int i = 0; i < r.count; ++i) {
    std::map<std::string, std::string> headers;
    if (!r.body.empty()) headers["Content-Type"] = "application/json";
    if (testing::http_request(port, r.method, r.path, r.body, headers).status != 200) return 0.0;
  }
  return r.count / std::chrono::duration<double>(Clock::now() - t0).count();
}

// Frames per second of one drag (DragRow); 0 when an answer is not 200.
double drag_rate(int port, bool reuse, int frames) {
  const auto t0 = Clock::now();
  auto conn = std::make_unique<RawConnection>(port);
  for (int i = 0; i < frames; ++i) {
    char body[256];
    std::snprintf(body, sizeof body,
                  R"({"observer": {"velocity": [0, 0, -%.2f]}, "image": {"width": 512, )"
                  R"("height": 512}, "render": {"sky_reuse": %s}})",
                  0.5 + 0.01 * i, reuse ? "true" : "false");
    if (!conn->send(wire(Request{"", "POST", "/v1/render", body, 1}, false))) return 0.0;
    const HttpResult a = conn->next(60000);
    if (a.status != 200) return 0.0;
    if (a.header("connection") == "close") conn = std::make_unique<RawConnection>(port);
  }
  return frames / std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

std::vector<HttpRow> measure_http(const std::string& terrell_binary, int rounds, DragRow& drag,
                                  std::string& error) {
  const std::filesystem::path data =
      std::filesystem::temp_directory_path() / ("terrell_bench_http." + std::to_string(::getpid()));
  testing::ServerProcess server(terrell_binary, {"--host", "127.0.0.1", "--port", "0", "--data-dir",
                                                 data.string(), "--log-format", "off"});
  if (!server.ok()) {
    error = "terrell serve did not start: " + server.log();
    return {};
  }
  const std::vector<Request> requests = {
      {"GET /healthz", "GET", "/healthz", "", 2000},
      {"POST /v1/render, 64², box room, β 0.5", "POST", "/v1/render",
       R"({"observer": {"velocity": [0, 0, -0.5]}, "image": {"width": 64, "height": 64}})", 200},
  };
  std::vector<HttpRow> rows;
  for (const Request& r : requests) {
    HttpRow row{r.what, r.count, {}, {}};
    kept_rate(server.port(), Request{r.what, r.method, r.path, r.body, r.count / 10});  // warm-up
    for (int k = 0; k < rounds; ++k) {
      row.kept.push_back(kept_rate(server.port(), r));
      row.fresh.push_back(fresh_rate(server.port(), r));
      if (row.kept.back() == 0.0 || row.fresh.back() == 0.0) {
        error = r.what + ": an answer was not 200";
        return {};
      }
    }
    rows.push_back(std::move(row));
  }
  // The server's one worker (the default on two cores) holds the sky between the drag's frames.
  drag.frames = 50;
  drag_rate(server.port(), true, 5);  // warm-up: shaders
  for (int k = 0; k < rounds; ++k) {
    drag.reuse.push_back(drag_rate(server.port(), true, drag.frames));
    drag.fresh.push_back(drag_rate(server.port(), false, drag.frames));
    if (drag.reuse.back() == 0.0 || drag.fresh.back() == 0.0) {
      error = "the drag: an answer was not 200";
      return {};
    }
  }
  server.terminate();
  std::error_code ec;
  std::filesystem::remove_all(data, ec);
  return rows;
}

}  // namespace terrell::bench
