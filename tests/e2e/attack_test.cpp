// Terrell end-to-end attacks on the service's bounds: connections, work, memory, signals and
// parsing, each by a client that tries to break it (loopback only, bounded in count and time).
// Attackers connect from other loopback addresses (127.0.0.2, ...) so that the per-client
// request cap and the shared thread pool are each tested on their own; the well-behaved
// client is 127.0.0.1.
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

// Sends all of `data` (true) or fails.
bool send_all(int fd, const std::string& data) {
  return ::send(fd, data.data(), data.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(data.size());
}

// The slowest /healthz answer and the 64x64 render time seen while `busy` holds.
struct Probe {
  double worst_health_s = 0.0;
  double render_s = -1.0;
  int render_status = 0;
  int health_failures = 0;
};

Probe probe_while(int port, const std::atomic<bool>& busy) {
  Probe p;
  bool rendered = false;
  while (busy) {
    const auto t0 = Clock::now();
    const auto h = http_request(port, "GET", "/healthz", {}, {}, 5000);
    p.worst_health_s = std::max(p.worst_health_s, seconds_since(t0));
    if (h.status != 200) ++p.health_failures;
    if (!rendered) {
      const json small = {{"image", {{"width", 64}, {"height", 64}}}};
      const auto t1 = Clock::now();
      const auto r = http_request(port, "POST", "/v1/render", small.dump(), kJson, 10000);
      p.render_s = seconds_since(t1);
      p.render_status = r.status;
      rendered = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Connections.

// 64 clients send their request heads a byte every 500 ms from 127.0.0.2, and 32 clients
// from 127.0.0.3 declare a body of 2^63-1 bytes and trickle it; every one that is closed
// connects again. For 8 s (longer than the 5 s header timeout) /healthz answers within 1 s
// and a 64x64 render within 5 s; each huge body gets its 413 at once and its connection is
// closed within the linger time, though the client goes on sending.
TEST(AttackConnections, SlowHeadsAndRefusedBodiesDoNotStarveOthers) {
  const std::string data = fresh_dir("attack", "slow");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1"}));
  TERRELL_NEED_SERVER(s);
  const json warm = {{"image", {{"width", 64}, {"height", 64}}}};  // shaders compiled before
  ASSERT_EQ(http_request(s.port(), "POST", "/v1/render", warm.dump(), kJson).status, 200);
  std::atomic<bool> running{true};
  std::atomic<int> heads_closed{0}, refused_413{0}, refusals_slow{0}, connect_failures{0};
  std::vector<std::thread> attackers;
  for (int i = 0; i < 64; ++i) {
    attackers.emplace_back([&] {
      const std::string head = "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ";
      while (running) {
        const int fd = connect_raw(s.port(), "127.0.0.2");
        if (fd < 0) {
          ++connect_failures;
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          continue;
        }
        for (std::size_t k = 0; running; ++k) {
          if (!send_all(fd, std::string(1, head[k % head.size()]))) break;
          pollfd p{fd, POLLIN, 0};
          if (::poll(&p, 1, 500) > 0) break;  // answered or closed
        }
        ++heads_closed;
        ::close(fd);
      }
    });
  }
  for (int i = 0; i < 32; ++i) {
    attackers.emplace_back([&] {
      const std::string head =
          "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
          "Content-Length: 9223372036854775807\r\n\r\n";
      while (running) {
        const int fd = connect_raw(s.port(), "127.0.0.3");
        if (fd < 0 || !send_all(fd, head)) {
          if (fd >= 0) ::close(fd);
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          continue;
        }
        const auto t0 = Clock::now();
        std::string got;
        bool closed = false;
        while (running && !closed && seconds_since(t0) < 30) {
          (void)send_all(fd, std::string(4096, ' '));  // keeps sending the "body"
          pollfd p{fd, POLLIN, 0};
          if (::poll(&p, 1, 100) <= 0) continue;
          char buf[4096];
          const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
          if (n <= 0) {
            closed = true;
          } else {
            got.append(buf, static_cast<std::size_t>(n));
          }
        }
        if (got.rfind("HTTP/1.1 413", 0) == 0) ++refused_413;
        if (closed && seconds_since(t0) > 3.0) ++refusals_slow;
        ::close(fd);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));  // then renews it
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the attack is under way
  std::atomic<bool> probing{true};
  Probe probe;
  std::thread prober([&] { probe = probe_while(s.port(), probing); });
  std::this_thread::sleep_for(std::chrono::seconds(8));
  probing = false;
  prober.join();
  running = false;
  for (auto& t : attackers) t.join();
  std::printf(
      "[ attack ] slowest /healthz %.3f s, 64x64 render %.3f s (status %d); %d heads "
      "closed, %d bodies refused 413, %d closed later than 3 s\n",
      probe.worst_health_s, probe.render_s, probe.render_status, heads_closed.load(),
      refused_413.load(), refusals_slow.load());
  EXPECT_EQ(probe.health_failures, 0);
  EXPECT_LT(probe.worst_health_s, 1.0);
  EXPECT_EQ(probe.render_status, 200);
  EXPECT_LT(probe.render_s, 5.0);
  EXPECT_GE(heads_closed.load(), 64);  // every slow head was cut at the header timeout
  EXPECT_GE(refused_413.load(), 32);
  EXPECT_EQ(refusals_slow.load(), 0);
  EXPECT_EQ(connect_failures.load(), 0);
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// One client address may have --max-requests-per-client requests in progress (here four
// whose bodies never come); its next request is answered 503 (problem+json, Retry-After) at
// once, other clients are not affected, and once the four end it is served again.
TEST(AttackConnections, PerClientCapRefusesTheExtraRequest) {
  const std::string data = fresh_dir("attack", "cap");
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "1", "--max-requests-per-client", "4"}));
  TERRELL_NEED_SERVER(s);
  std::vector<int> held;
  for (int i = 0; i < 4; ++i) {
    held.push_back(connect_raw(s.port(), "127.0.0.4"));
    ASSERT_GE(held.back(), 0);
    ASSERT_TRUE(send_all(held.back(),
                         "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Length: 1000\r\n\r\n"));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // all four wait for their body
  const int extra = connect_raw(s.port(), "127.0.0.4");
  ASSERT_GE(extra, 0);
  const auto t0 = Clock::now();
  ASSERT_TRUE(send_all(extra, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  bool closed = false;
  const HttpResult r = parse_response(read_until_close(extra, 3000, &closed));
  ::close(extra);
  std::printf("[ attack ] the 5th request was answered %d after %.3f s\n", r.status,
              seconds_since(t0));
  EXPECT_TRUE(is_problem(r, 503, 503)) << r.body;
  EXPECT_EQ(r.header("retry-after"), "1");
  EXPECT_TRUE(closed);
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_EQ(http_request(s.port(), "GET", "/healthz").status, 200);  // from 127.0.0.1
  for (const int fd : held) ::close(fd);  // their bodies end short: 400, and they are uncounted
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int again = connect_raw(s.port(), "127.0.0.4");
  ASSERT_GE(again, 0);
  ASSERT_TRUE(send_all(again, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  const HttpResult ok = parse_response(read_until_close(again, 3000, &closed));
  ::close(again);
  EXPECT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// ---------------------------------------------------------------------------------------------
// Work.

// One triangle far larger than the view, indexed `repeats` times, drawn by `instances` nodes
// in front of an eye at the origin looking down -Z: every draw shades every pixel of every
// tile it lands in. About 0.8 MB of JSON.
json overdraw_request(int repeats, int instances, int size) {
  const float pos[9] = {-1000, -1000, -3, 1000, -1000, -3, 0, 1000, -3};
  std::string bin(reinterpret_cast<const char*>(pos), sizeof pos);
  for (int i = 0; i < repeats; ++i) {
    for (std::uint32_t k = 0; k < 3; ++k) bin.append(reinterpret_cast<const char*>(&k), 4);
  }
  const std::size_t index_bytes = static_cast<std::size_t>(repeats) * 12;
  json nodes = json::array(), roots = json::array();
  for (int i = 0; i < instances; ++i) {
    nodes.push_back({{"mesh", 0}});
    roots.push_back(i);
  }
  const json gltf = {
      {"asset", {{"version", "2.0"}}},
      {"buffers",
       {{{"byteLength", bin.size()},
         {"uri", "data:application/octet-stream;base64," + base64(bin)}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteLength", 36}},
        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", index_bytes}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 3},
         {"type", "VEC3"},
         {"min", {-1000, -1000, -3}},
         {"max", {1000, 1000, -3}}},
        {{"bufferView", 1}, {"componentType", 5125}, {"count", repeats * 3}, {"type", "SCALAR"}}}},
      {"materials", {{{"doubleSided", true}}}},
      {"meshes",
       {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"material", 0}}}}}}},
      {"nodes", nodes},
      {"scenes", {{{"nodes", roots}}}},
      {"scene", 0}};
  return {{"scene", {{"gltf", gltf}}},
          {"observer", {{"position", {0, 0, 0}}, {"velocity", {0, 0, -0.5}}}},
          {"image", {{"width", size}, {"height", size}}}};
}

// Waits until no render worker is busy; returns the seconds it took (or -1 after `limit_s`).
double seconds_until_idle(int port, double limit_s) {
  const auto t0 = Clock::now();
  while (seconds_since(t0) < limit_s) {
    if (metric(port, "terrell_render_workers_busy") == 0.0 &&
        metric(port, "terrell_render_queue_depth") == 0.0) {
      return seconds_since(t0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return -1.0;
}

// A render that would take about a minute is answered 503 at its deadline, its worker is
// free within 2 s after, and the next render is served.
TEST(AttackWork, OverdrawRequestStopsAtItsDeadline) {
  const std::string data = fresh_dir("attack", "overdraw");
  const int timeout_ms = 3000;
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1", "--timeout-ms",
                                                       std::to_string(timeout_ms)}));
  TERRELL_NEED_SERVER(s);
  const std::string body = overdraw_request(100000, 8, 64).dump();
  const auto t0 = Clock::now();
  const auto r = http_request(s.port(), "POST", "/v1/render", body, kJson, 60000);
  const double answered_s = seconds_since(t0);
  const double idle_s = seconds_until_idle(s.port(), 30.0);
  std::printf("[ attack ] overdraw: %d after %.2f s (deadline %.1f s), worker free %.2f s later\n",
              r.status, answered_s, timeout_ms / 1000.0, idle_s);
  EXPECT_TRUE(is_problem(r, 503, 503)) << r.body;
  EXPECT_GE(answered_s, timeout_ms / 1000.0 * 0.9);
  EXPECT_LT(answered_s, timeout_ms / 1000.0 + 2.0);
  EXPECT_GE(idle_s, 0.0);
  EXPECT_LT(idle_s, 2.0);
  const json small = {{"image", {{"width", 64}, {"height", 64}}}};
  EXPECT_EQ(http_request(s.port(), "POST", "/v1/render", small.dump(), kJson, 10000).status, 200);
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// SIGTERM while the overdraw renders (its deadline a minute away): the service abandons it
// at the end of --drain-timeout-ms, its client gets 503, and the process exits 0 soon after.
TEST(AttackWork, SigtermDrainEndsWithinItsTimeout) {
  const std::string data = fresh_dir("attack", "drain");
  const int drain_ms = 2000;
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "1", "--timeout-ms", "60000",
                                     "--drain-timeout-ms", std::to_string(drain_ms)}));
  TERRELL_NEED_SERVER(s);
  const std::string body = overdraw_request(100000, 8, 64).dump();
  HttpResult r;
  std::thread client([&] { r = http_request(s.port(), "POST", "/v1/render", body, kJson, 60000); });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // rendering by now
  const auto t0 = Clock::now();
  const int status = s.terminate(30000);
  const double exit_s = seconds_since(t0);
  client.join();
  std::printf(
      "[ attack ] SIGTERM mid-render: exit %d after %.2f s (drain timeout %.1f s), the "
      "client got %d\n",
      status, exit_s, drain_ms / 1000.0, r.status);
  EXPECT_EQ(status, 0) << s.log();
  EXPECT_LT(exit_s, drain_ms / 1000.0 + 3.0);
  EXPECT_TRUE(is_problem(r, 503, 503)) << r.body;
}

// ---------------------------------------------------------------------------------------------
// Memory.

// A render request whose scene has one triangle and one texture that decodes to 8192^2 RGBA.
json texture_bomb_request(int salt) {
  json gltf = inline_triangle_gltf();
  add_texture_bomb(gltf, 8192, salt);
  return {{"scene", {{"gltf", gltf}}}, {"image", {{"width", 32}, {"height", 32}}}};
}

long hwm_kib(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

// 16 concurrent 64 MB scene uploads, then 16 concurrent renders of texture bombs (distinct
// scenes, each decoding to 256 MiB): the service's peak RSS stays within its memory budget over
// its idle RSS, every answer is a 2xx, a 503 with Retry-After, or a 413, and it serves after.
TEST(AttackMemory, ConcurrentUploadsAndTextureBombsStayUnderTheBudget) {
  const std::string data = fresh_dir("attack", "memory");
  const long budget = 1L << 30;
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "1", "--memory-budget-bytes",
                                     std::to_string(budget), "--timeout-ms", "60000"}));
  TERRELL_NEED_SERVER(s);
  const json small = {{"image", {{"width", 64}, {"height", 64}}}};
  ASSERT_EQ(http_request(s.port(), "POST", "/v1/render", small.dump(), kJson).status, 200);
  const long idle_kib = rss_kib(s.pid());
  std::atomic<int> ok{0}, busy{0}, too_large{0}, other{0};
  auto tally = [&](const HttpResult& r) {
    if (r.status >= 200 && r.status < 300) {
      ++ok;
    } else if (r.status == 503 && r.header("retry-after") == "1") {
      ++busy;
    } else if (r.status == 413) {
      ++too_large;
    } else {
      ++other;
      std::printf("[ attack ] unexpected %d: %s\n", r.status, r.body.substr(0, 300).c_str());
    }
  };
  {
    std::vector<std::thread> clients;
    for (int i = 0; i < 16; ++i) {
      clients.emplace_back([&, i] {
        std::string bin(64000000, '\0');        // 64 MB, under the 64 MiB body limit
        std::memcpy(bin.data(), &i, sizeof i);  // a distinct scene each
        json gltf = triangle_gltf("big.bin");
        gltf["buffers"][0]["byteLength"] = bin.size();
        std::string type;
        const std::string form =
            multipart_body({{"scene", "scene.gltf", "model/gltf+json", gltf.dump()},
                            {"file", "big.bin", "application/octet-stream", bin}},
                           &type);
        tally(http_request(s.port(), "POST", "/v1/scenes", form, {{"Content-Type", type}}, 60000));
      });
    }
    for (auto& t : clients) t.join();
  }
  const int uploads_ok = ok.load(), uploads_busy = busy.load();
  const long uploads_peak_kib = hwm_kib(s.pid());
  {
    std::vector<std::thread> clients;
    for (int i = 0; i < 16; ++i) {
      clients.emplace_back([&, i] {
        tally(http_request(s.port(), "POST", "/v1/render", texture_bomb_request(i).dump(), kJson,
                           60000));
      });
    }
    for (auto& t : clients) t.join();
  }
  const long peak_kib = hwm_kib(s.pid());
  std::printf(
      "[ attack ] memory: idle RSS %ld MiB, peak %ld MiB (+%ld MiB, budget %ld MiB; "
      "+%ld MiB after the uploads); uploads %d ok / %d busy; bombs %d ok / %d busy; %d "
      "too large, %d other\n",
      idle_kib >> 10, peak_kib >> 10, (peak_kib - idle_kib) >> 10, budget >> 20,
      (uploads_peak_kib - idle_kib) >> 10, uploads_ok, uploads_busy, ok.load() - uploads_ok,
      busy.load() - uploads_busy, too_large.load(), other.load());
  EXPECT_EQ(other.load(), 0);
  EXPECT_GT(uploads_ok, 0);
  EXPECT_GT(ok.load() - uploads_ok, 0);  // some bombs did render
  EXPECT_LT((peak_kib - idle_kib) * 1024, budget);
  EXPECT_EQ(http_request(s.port(), "POST", "/v1/render", small.dump(), kJson).status, 200);
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// What the driver keeps (llvmpipe compiles a shader variant per pipeline state and keeps
// them, and its pools) is memory no budget sees: a load that walks every method, projection,
// effect and format grows it. Once idle, a worker over --recycle-rss-bytes remakes its
// context, so the RSS beyond what the budget accounts for comes back under the bound, the GL
// objects come back to what one worker holds, and the frames stay the same bytes.
TEST(AttackMemory, DriverMemoryIsGivenBackOnceIdle) {
  const std::string data = fresh_dir("attack", "driver-memory");
  const long bound = 128L << 20;
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1", "--recycle-rss-bytes",
                                                       std::to_string(bound)}));
  TERRELL_NEED_SERVER(s);
  const json probe = {{"observer", {{"velocity", {0, 0, -0.9}}}},
                      {"image", {{"width", 96}, {"height", 64}}}};
  const HttpResult before = http_request(s.port(), "POST", "/v1/render", probe.dump(), kJson);
  ASSERT_EQ(before.status, 200) << before.body;
  const auto settled = [&] {  // idle: the worker looks 2 s after its last job, then twice a second
    std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  };
  settled();
  // At least what the server had at start (its floor for the bound).
  const long floor_kib = rss_kib(s.pid());
  const double objects_idle = metric(s.port(), "terrell_gl_objects");
  const double recycled_before = metric(s.port(), "terrell_gl_contexts_recycled");
  long peak_kib = 0;
  int renders = 0;
  for (const char* method : {"sphere", "cubemap", "exact", "polygon", "plain"}) {
    for (const char* projection : {"perspective", "equirect", "fisheye"}) {
      if (std::string(method) == "plain" && std::string(projection) != "perspective") continue;
      for (const bool effects : {false, true}) {
        if (effects && std::string(method) == "plain") continue;  // plain has no motion
        for (const char* format : {"png", "exr"}) {
          const bool equirect = std::string(projection) == "equirect";
          json r = {{"observer", {{"velocity", {0, 0, -0.9}}}},
                    {"image",
                     {{"width", equirect ? 512 : 300},
                      {"height", equirect ? 256 : 300},
                      {"projection", projection},
                      {"format", format}}},
                    {"render",
                     {{"method", method},
                      {"effects", {{"doppler", effects}, {"searchlight", effects}}}}}};
          if (effects) r["scene"] = {{"background", {{"stars", {{"count", 2000}}}}}};
          const HttpResult got = http_request(s.port(), "POST", "/v1/render", r.dump(), kJson);
          ASSERT_EQ(got.status, 200) << r.dump() << ": " << got.body;
          peak_kib = std::max(peak_kib, rss_kib(s.pid()));
          ++renders;
        }
      }
    }
  }
  const double used_at_peak = metric(s.port(), "terrell_memory_budget_bytes{kind=\"used\"}");
  settled();
  const long idle_kib = rss_kib(s.pid());
  const double used = metric(s.port(), "terrell_memory_budget_bytes{kind=\"used\"}");
  const double recycled = metric(s.port(), "terrell_gl_contexts_recycled") - recycled_before;
  std::printf(
      "[ attack ] driver memory: %d renders; RSS warm %ld MiB, peak %ld MiB, idle %ld MiB; "
      "budget used %.0f MiB; bound %ld MiB; contexts remade %.0f\n",
      renders, floor_kib >> 10, peak_kib >> 10, idle_kib >> 10, used / (1 << 20), bound >> 20,
      recycled);
  ASSERT_GT(peak_kib * 1024.0, floor_kib * 1024.0 + used_at_peak + static_cast<double>(bound))
      << "the load did not push the RSS past the bound: the test proves nothing";
  EXPECT_GE(recycled, 1.0);
  EXPECT_LE(idle_kib * 1024.0, floor_kib * 1024.0 + used + static_cast<double>(bound));
  const HttpResult after = http_request(s.port(), "POST", "/v1/render", probe.dump(), kJson);
  ASSERT_EQ(after.status, 200);
  EXPECT_TRUE(after.body == before.body) << "a remade context rendered other bytes";
  settled();
  EXPECT_EQ(metric(s.port(), "terrell_gl_objects"), objects_idle);
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// ---------------------------------------------------------------------------------------------
// Signals and parsing.

TEST(AttackSignals, SighupIsLoggedAndIgnored) {
  const std::string data = fresh_dir("attack", "sighup");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1"}));
  TERRELL_NEED_SERVER(s);
  ASSERT_EQ(::kill(s.pid(), SIGHUP), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(http_request(s.port(), "GET", "/healthz").status, 200);
  EXPECT_EQ(s.terminate(), 0);
  EXPECT_NE(s.log().find("SIGHUP received: no tokens file to reload, ignored"), std::string::npos)
      << s.log();
}

// Framing and paths that a lenient server would misread: each is a 400 problem+json.
TEST(AttackParsing, MalformedFramingAndPathsAre400) {
  const std::string data = fresh_dir("attack", "parsing");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1"}));
  TERRELL_NEED_SERVER(s);
  const std::string post =
      "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n";
  const struct {
    const char* what;
    std::string raw;
    bool close_after;  // the client ends its side after sending (a cut-off body)
  } cases[] = {
      {"chunk size beyond 64 bits",
       post + "Transfer-Encoding: chunked\r\n\r\nFFFFFFFFFFFFFFFFFFFFFFFF\r\n{}", true},
      {"chunk size not hex", post + "Transfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n\r\n",
       false},
      {"body cut before its last chunk", post + "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n",
       true},
      {"Content-Length in hex", post + "Content-Length: 0x22\r\n\r\n{}", false},
      {"two Content-Lengths", post + "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}", false},
      {"Content-Length and chunked",
       post + "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n{}", false},
      {"%00 in the path", "GET /v1/batches/b-x%00/frames/0 HTTP/1.1\r\nHost: x\r\n\r\n", false},
      {"%0a in the path", "GET /healthz%0a HTTP/1.1\r\nHost: x\r\n\r\n", false},
      {"a malformed escape", "GET /v1/info%zz HTTP/1.1\r\nHost: x\r\n\r\n", false},
  };
  for (const auto& c : cases) {
    const int fd = connect_raw(s.port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(send_all(fd, c.raw));
    if (c.close_after) ::shutdown(fd, SHUT_WR);
    bool closed = false;
    const auto t0 = Clock::now();
    const HttpResult r = parse_response(read_until_close(fd, 5000, &closed));
    ::close(fd);
    EXPECT_TRUE(is_problem(r, 400, 400)) << c.what << ": " << r.status << " " << r.body;
    EXPECT_LT(seconds_since(t0), 2.0) << c.what;
  }
  // A well-formed chunked body is still served.
  const int fd = connect_raw(s.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(send_all(fd, post + "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n"));
  bool closed = false;
  const HttpResult ok = parse_response(read_until_close(fd, 30000, &closed));
  ::close(fd);
  EXPECT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

}  // namespace
}  // namespace terrell::testing
