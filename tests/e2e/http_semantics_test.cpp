// Terrell end-to-end: the HTTP contract as careful clients see it, over raw sockets against a
// real `terrell serve`: keep-alive (reuse, HTTP/1.0, the per-connection cap, the idle
// timeout), Expect: 100-continue, HEAD and OPTIONS, unknown methods, request ids, the access
// log, and batches whose frames are refused before 202.
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"

namespace terrell::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kCap = 5;            // --max-requests-per-connection
constexpr int kKeepAliveMs = 800;  // --keep-alive-timeout-ms

std::string get(const std::string& path, const std::string& extra = {},
                const char* method = "GET") {
  return std::string(method) + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra + "\r\n";
}

class HttpSemantics : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new std::string(fresh_dir("http", "semantics"));
    server_ = new ServerProcess(
        terrell_binary(),
        server_args(*data_, {"--max-requests-per-connection", std::to_string(kCap),
                             "--keep-alive-timeout-ms", std::to_string(kKeepAliveMs),
                             "--max-body-bytes", "1048576"}));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete data_;
  }
  void SetUp() override { TERRELL_NEED_SERVER(*server_); }
  int port() const { return server_->port(); }
  static ServerProcess* server_;
  static std::string* data_;
};
ServerProcess* HttpSemantics::server_ = nullptr;
std::string* HttpSemantics::data_ = nullptr;

TEST_F(HttpSemantics, OneConnectionCarriesRequestsUpToItsCap) {
  RawConnection c(port());
  ASSERT_TRUE(c.ok());
  for (int i = 1; i <= kCap; ++i) {
    ASSERT_TRUE(c.send(get(i % 2 ? "/healthz" : "/v1/info")));
    const HttpResult r = c.next();
    ASSERT_EQ(r.status, 200) << "request " << i << " on one connection";
    if (i < kCap) {
      EXPECT_EQ(r.header("connection"), "") << "request " << i;
    } else {
      EXPECT_EQ(r.header("connection"), "close") << "the cap's last answer says so";
    }
  }
  EXPECT_TRUE(c.closed_within(2000)) << "the connection outlived its cap";
}

TEST_F(HttpSemantics, AnIdleConnectionClosesAfterTheKeepAliveTimeout) {
  RawConnection c(port());
  ASSERT_TRUE(c.send(get("/healthz")));
  ASSERT_EQ(c.next().status, 200);
  const auto t0 = Clock::now();
  EXPECT_TRUE(c.closed_within(kKeepAliveMs + 3000));
  EXPECT_GE(seconds_since(t0), 0.5 * kKeepAliveMs / 1000.0) << "closed before its idle timeout";
}

TEST_F(HttpSemantics, Http10KeepsAliveOnlyWhenAsked) {
  {
    RawConnection c(port());
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.0\r\n\r\n"));
    const HttpResult r = c.next();
    EXPECT_EQ(r.status, 200);
    EXPECT_EQ(r.header("connection"), "close");
    EXPECT_TRUE(c.closed_within(2000));
  }
  RawConnection c(port());
  ASSERT_TRUE(c.send("GET /healthz HTTP/1.0\r\nConnection: keep-alive\r\n\r\n"));
  const HttpResult r = c.next();
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.header("connection"), "keep-alive");
  ASSERT_TRUE(c.send("GET /healthz HTTP/1.0\r\nConnection: keep-alive\r\n\r\n"));
  EXPECT_EQ(c.next().status, 200) << "the second request on the kept HTTP/1.0 connection";
  // And an HTTP/1.1 client that says close is closed.
  RawConnection closing(port());
  ASSERT_TRUE(closing.send(get("/healthz", "Connection: close\r\n")));
  EXPECT_EQ(closing.next().header("connection"), "close");
  EXPECT_TRUE(closing.closed_within(2000));
}

TEST_F(HttpSemantics, HundredContinueComesBeforeTheBodyAndNotForARefusal) {
  const std::string body = R"({"image": {"width": 32, "height": 32}})";
  RawConnection c(port());
  ASSERT_TRUE(
      c.send("POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
             "application/json\r\nExpect: 100-continue\r\nContent-Length: " +
             std::to_string(body.size()) + "\r\n\r\n"));
  const HttpResult interim = c.next(5000, true);
  ASSERT_EQ(interim.status, 100) << "no 100 Continue before the body was sent";
  ASSERT_TRUE(c.send(body));
  const HttpResult r = c.next(60000);
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.header("content-type"), "image/png");
  // A body over the limit is refused at once, without a 100 (the client need not send it).
  RawConnection big(port());
  ASSERT_TRUE(
      big.send("POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nExpect: "
               "100-continue\r\nContent-Length: 2000000\r\n\r\n"));
  const HttpResult refused = big.next(5000);
  EXPECT_EQ(refused.status, 413);
  EXPECT_TRUE(is_problem(refused, 413, 413));
  // An expectation the server does not know is 417.
  RawConnection odd(port());
  ASSERT_TRUE(
      odd.send("POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nExpect: "
               "something-else\r\nContent-Length: 2\r\n\r\n{}"));
  EXPECT_TRUE(is_problem(odd.next(5000), 417, 417));
}

TEST_F(HttpSemantics, HeadWorksWhereGetDoesAndOptionsSaysWhatIsAllowed) {
  for (const char* path : {"/healthz", "/readyz", "/v1/info", "/v1/openapi.yaml", "/metrics"}) {
    RawConnection c(port());
    ASSERT_TRUE(c.send(get(path)));
    const HttpResult full = c.next();
    ASSERT_EQ(full.status, 200) << path;
    ASSERT_TRUE(c.send(get(path, {}, "HEAD")));
    const HttpResult head = c.next(10000, true);
    EXPECT_EQ(head.status, 200) << path;
    EXPECT_EQ(head.header("content-type"), full.header("content-type")) << path;
    if (std::string(path) != "/metrics") {  // the metrics change between the two
      EXPECT_EQ(head.header("content-length"), full.header("content-length")) << path;
    }
    // No body followed the HEAD answer: the next answer on the connection parses.
    ASSERT_TRUE(c.send(get("/healthz")));
    EXPECT_EQ(c.next().body, R"({"status":"alive"})") << "after HEAD " << path;
  }
  const auto options = http_request(port(), "OPTIONS", "/v1/render");
  EXPECT_EQ(options.status, 204);
  EXPECT_EQ(options.header("allow"), "POST, OPTIONS");
  const auto wrong = http_request(port(), "DELETE", "/healthz");
  EXPECT_TRUE(is_problem(wrong, 405, 405));
  EXPECT_EQ(wrong.header("allow"), "GET, HEAD, OPTIONS");
  const auto scene = http_request(port(), "PUT", "/v1/scenes/sha256:00");
  EXPECT_TRUE(is_problem(scene, 405, 405));
  EXPECT_EQ(scene.header("allow"), "GET, HEAD, DELETE, OPTIONS");
}

TEST_F(HttpSemantics, UnknownMethodsAre405ProblemsAndCivetwebsRefusalsToo) {
  // Methods civetweb itself does not know are answered like any method a resource does not take.
  for (const char* method : {"TRACE", "QUERY", "BREW"}) {
    const auto r = http_request(port(), method, "/healthz");
    EXPECT_TRUE(is_problem(r, 405, 405)) << method;
    EXPECT_EQ(r.header("allow"), "GET, HEAD, OPTIONS") << method;
  }
  EXPECT_TRUE(is_problem(http_request(port(), "TRACE", "/nowhere"), 404, 404));
  RawConnection c(port());
  ASSERT_TRUE(c.send("this is not http\r\n\r\n"));
  EXPECT_TRUE(is_problem(c.next(5000), 400, 400));
}

TEST_F(HttpSemantics, RequestIdsAreEchoedOrMadeAndLogged) {
  const auto mine = http_request(port(), "GET", "/healthz", {}, {{"X-Request-Id", "job-42.a:7"}});
  EXPECT_EQ(mine.header("x-request-id"), "job-42.a:7");
  const auto odd = http_request(port(), "GET", "/nope", {}, {{"X-Request-Id", "has space"}});
  const std::string made = odd.header("x-request-id");
  EXPECT_EQ(made.size(), 16u) << made;
  EXPECT_NE(made, "has space");
  ASSERT_TRUE(is_problem(odd, 404, 404));
  EXPECT_EQ(json::parse(odd.body).value("instance", ""), "urn:terrell:request:" + made);
  // Both are in the access log, each on its line with its status.
  std::string log;
  for (int i = 0; i < 50 && log.find(made) == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    log = server_->log();
  }
  EXPECT_NE(log.find(" job-42.a:7 127.0.0.1 GET /healthz 200 "), std::string::npos) << log;
  EXPECT_NE(log.find(" " + made + " 127.0.0.1 GET /nope 404 "), std::string::npos) << log;
}

TEST_F(HttpSemantics, ABatchWithAFrameThatCannotRenderIsRefusedBefore202) {
  const json body = {{"frames",
                      {{{"observer", {{"position", {0, 1.6, 0}}, {"look_at", {0, 1.6, -5}}}}},
                       {{"observer", {{"position", {0, 0, 0}}, {"look_at", {0, 5, 0}}}}}}}};
  const auto r = http_request(port(), "POST", "/v1/batches", body.dump(),
                              {{"Content-Type", "application/json"}});
  ASSERT_TRUE(is_problem(r, 422, 422)) << r.body;
  EXPECT_EQ(json::parse(r.body).value("field", ""), "frames[1].observer.up") << r.body;
  const auto none = http_request(port(), "GET", "/v1/batches/b-0");
  EXPECT_EQ(none.status, 404);
}

// An attack on the connection threads with keep-alive: every connection makes one request and
// then idles. Waiting connections may hold at most half the threads, so others still get in.
TEST(HttpKeepAliveAttack, IdleConnectionsHoldAtMostHalfTheThreads) {
  constexpr int kThreads = 16;
  const std::string data = fresh_dir("http", "idle");
  ServerProcess server(terrell_binary(),
                       server_args(data, {"--http-threads", std::to_string(kThreads),
                                          "--keep-alive-timeout-ms", "20000"}));
  TERRELL_NEED_SERVER(server);
  std::vector<std::unique_ptr<RawConnection>> idle;
  int kept = 0;
  for (int i = 0; i < kThreads; ++i) {
    idle.push_back(std::make_unique<RawConnection>(server.port()));
    ASSERT_TRUE(idle.back()->send(get("/healthz")));
    const HttpResult r = idle.back()->next(5000);
    ASSERT_EQ(r.status, 200) << "connection " << i;
    if (r.header("connection") != "close") ++kept;
  }
  EXPECT_LE(kept, kThreads / 2) << "kept-alive connections took more than half the threads";
  EXPECT_GE(kept, kThreads / 2 - 1) << "keep-alive was refused too early";
  // With the idlers still open, a new client is served at once, again and again.
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    EXPECT_EQ(http_request(server.port(), "GET", "/healthz", {}, {}, 3000).status, 200);
    EXPECT_LT(seconds_since(t0), 1.0) << "a new client waited behind idle connections";
  }
  // When idlers leave, their places are free again.
  idle.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  RawConnection again(server.port());
  ASSERT_TRUE(again.send(get("/healthz")));
  EXPECT_EQ(again.next().header("connection"), "");
}

// A kept-alive connection answers at once: with Nagle's algorithm on the server's socket each
// answer after the first waited for the client's delayed ACK (about 40 ms), 23 answers a second.
TEST(HttpKeepAlive, AnswersOnAKeptConnectionAreNotDelayed) {
  const std::string data = fresh_dir("http", "nodelay");
  ServerProcess server(terrell_binary(), server_args(data));
  TERRELL_NEED_SERVER(server);
  RawConnection c(server.port());
  constexpr int kRequests = 90;  // under the default cap of 100 a connection
  const auto t0 = Clock::now();
  for (int i = 0; i < kRequests; ++i) {
    ASSERT_TRUE(c.send(get("/healthz")));
    ASSERT_EQ(c.next().status, 200) << "request " << i;
  }
  // 40 ms each would be 3.6 s; undelayed they take a few milliseconds in all.
  EXPECT_LT(seconds_since(t0), 2.0) << kRequests << " answers on one connection";
}

}  // namespace
}  // namespace terrell::testing
