// Terrell end-to-end: bearer tokens on a real `terrell serve --auth-tokens-file`: a client
// without a token gets its 401 from the request head, before any body is read (no 100 Continue,
// no waiting for a body it declared); health checks stay open; the access log names the token's
// principal, never the token; SIGHUP swaps the tokens, and a broken file keeps the old ones.
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"

namespace terrell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kFirst = "first-token-0123456789";
constexpr const char* kSecond = "second-token-0123456789";

std::map<std::string, std::string> bearer(const char* token) {
  return {{"Authorization", std::string("Bearer ") + token}};
}

class Auth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new std::string(fresh_dir("auth", "tokens"));
    tokens_ = new std::string(*data_ + "/tokens");
    std::ofstream(*tokens_) << "# e2e\n" << kFirst << "\n";
    server_ = new ServerProcess(terrell_binary(),
                                server_args(*data_ + "/data", {"--auth-tokens-file", *tokens_}));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete tokens_;
    delete data_;
  }
  void SetUp() override { TERRELL_NEED_SERVER(*server_); }
  int port() const { return server_->port(); }
  static ServerProcess* server_;
  static std::string* data_;
  static std::string* tokens_;
};
ServerProcess* Auth::server_ = nullptr;
std::string* Auth::data_ = nullptr;
std::string* Auth::tokens_ = nullptr;

TEST_F(Auth, HealthIsOpenAndEverythingElseIs401WithWwwAuthenticate) {
  EXPECT_EQ(http_request(port(), "GET", "/healthz").status, 200);
  EXPECT_EQ(http_request(port(), "GET", "/readyz").status, 200);
  for (const char* path : {"/v1/info", "/v1/openapi.yaml", "/v1/batches/b-1", "/nowhere"}) {
    const HttpResult r = http_request(port(), "GET", path);
    EXPECT_TRUE(is_problem(r, 401, 401)) << path << ": " << r.body;
    EXPECT_EQ(r.header("www-authenticate"), "Bearer realm=\"terrell\"") << path;
  }
  const HttpResult wrong =
      http_request(port(), "GET", "/v1/info", {}, bearer("not-the-token-0123456789"));
  EXPECT_TRUE(is_problem(wrong, 401, 401));
  EXPECT_EQ(wrong.header("www-authenticate"), "Bearer realm=\"terrell\", error=\"invalid_token\"");
  const HttpResult info = http_request(port(), "GET", "/v1/info", {}, bearer(kFirst));
  ASSERT_EQ(info.status, 200) << info.body;
  EXPECT_EQ(json::parse(info.body)["auth"]["api"], "bearer");
  EXPECT_EQ(http_request(port(), "GET", "/metrics").status, 200);  // no metrics tokens: open
}

TEST_F(Auth, TheRefusalComesFromTheHeadBeforeAnyBody) {
  // A declared body the client never sends: the 401 comes anyway, at once, and no 100 first.
  const auto t0 = std::chrono::steady_clock::now();
  RawConnection refused(port());
  ASSERT_TRUE(refused.send(
      "POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Expect: 100-continue\r\nContent-Length: 1000000\r\n\r\n"));
  const HttpResult first = refused.next(5000);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(is_problem(first, 401, 401)) << first.status << " " << first.body;
  EXPECT_LT(s, 4.0) << "the 401 waited for the body";
  // The same with the token: 100 Continue first.
  RawConnection allowed(port());
  ASSERT_TRUE(allowed.send(
      "POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Authorization: Bearer " +
      std::string(kFirst) + "\r\nExpect: 100-continue\r\nContent-Length: 2\r\n\r\n"));
  EXPECT_EQ(allowed.next(5000, true).status, 100);
}

TEST_F(Auth, TheLogNamesThePrincipalNeverTheToken) {
  const HttpResult r = http_request(
      port(), "GET", "/v1/info", {},
      {{"Authorization", std::string("Bearer ") + kFirst}, {"X-Request-Id", "auth-log-probe"}});
  ASSERT_EQ(r.status, 200);
  std::string line;
  for (int i = 0; i < 100 && line.empty(); ++i) {
    const std::string log = server_->log();
    const auto at = log.find("auth-log-probe");
    if (at != std::string::npos) line = log.substr(at, log.find('\n', at) - at);
    if (line.empty()) std::this_thread::sleep_for(20ms);
  }
  EXPECT_NE(line.find("principal=token:"), std::string::npos) << line;
  EXPECT_EQ(server_->log().find(kFirst), std::string::npos) << "a token reached the log";
}

TEST_F(Auth, SighupSwapsTheTokensAndABrokenFileKeepsThem) {
  const auto status_with = [&](const char* token) {
    return http_request(port(), "GET", "/v1/info", {}, bearer(token)).status;
  };
  const auto reload = [&](const std::string& text, const std::string& expect_in_log) {
    std::ofstream(*tokens_) << text;
    const std::size_t before = server_->log().size();
    ::kill(server_->pid(), SIGHUP);
    for (int i = 0; i < 200; ++i) {
      if (server_->log().find(expect_in_log, before) != std::string::npos) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  ASSERT_EQ(status_with(kFirst), 200);
  ASSERT_EQ(status_with(kSecond), 401);
  ASSERT_TRUE(reload(std::string(kSecond) + "\n", "API tokens reloaded (1)")) << server_->log();
  EXPECT_EQ(status_with(kFirst), 401);
  EXPECT_EQ(status_with(kSecond), 200);
  ASSERT_TRUE(reload("# emptied by mistake\n", "API tokens kept as they were")) << server_->log();
  EXPECT_EQ(status_with(kSecond), 200);
  std::ofstream(*tokens_) << kFirst << "\n";
  ASSERT_TRUE(reload(std::string(kFirst) + "\n", "API tokens reloaded (1)"));
  EXPECT_EQ(status_with(kFirst), 200);
  EXPECT_EQ(::kill(server_->pid(), 0), 0) << "SIGHUP ended the server";
}

TEST(AuthStart, ABadTokensFileStopsTheStartWithTheReason) {
  const std::string dir = fresh_dir("auth", "bad-file");
  std::ofstream(dir + "/tokens") << "short\n";
  ServerProcess bad(terrell_binary(),
                    server_args(dir + "/data", {"--auth-tokens-file", dir + "/tokens"}), 5000,
                    false);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.log().find("line 1: a token must be at least 16 characters"), std::string::npos)
      << bad.log();
  ServerProcess missing(terrell_binary(),
                        server_args(dir + "/data", {"--auth-tokens-file", dir + "/nope"}), 5000,
                        false);
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.log().find("cannot read the tokens file"), std::string::npos) << missing.log();
}

}  // namespace
}  // namespace terrell::testing
