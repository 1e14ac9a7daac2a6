// Terrell end-to-end: the viewer's page and files as a real `terrell serve` answers them (their
// types, the Content-Security-Policy, only relative URLs in them), and the two lists the page
// reads, GET /v1/scenes and GET /v1/batches, each with what its caller made and nothing else.
// The page itself in a browser: tests/browser/viewer_test.py.
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/support/http_client.h"

namespace terrell::testing {
namespace {

using nlohmann::json;

constexpr const char* kFirst = "viewer-first-token-0123456789";
constexpr const char* kSecond = "viewer-second-token-0123456789";
const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

std::map<std::string, std::string> as(const char* token, bool json_body = false) {
  std::map<std::string, std::string> h = {{"Authorization", std::string("Bearer ") + token}};
  if (json_body) h["Content-Type"] = "application/json";
  return h;
}

class ViewerRoutes : public SharedServerSuite<ViewerRoutes> {
 public:
  static std::vector<std::string> server_arguments(const std::string& data) {
    const std::string tokens = data + "/tokens";
    std::ofstream(tokens) << kFirst << "\n" << kSecond << "\n";
    return server_args(data + "/data", {"--auth-tokens-file", tokens});
  }
};

TEST_F(ViewerRoutes, ThePageAndItsFilesAreOpenTypedAndUnderTheirPolicy) {
  const HttpResult root = http_request(port(), "GET", "/");
  const HttpResult page = http_request(port(), "GET", "/viewer");
  ASSERT_EQ(root.status, 200) << root.body;
  ASSERT_EQ(page.status, 200);
  EXPECT_EQ(root.body, page.body);
  EXPECT_EQ(root.header("content-type"), "text/html; charset=utf-8");
  const std::map<std::string, std::string> files = {{"viewer.js", "text/javascript; charset=utf-8"},
                                                    {"viewer.css", "text/css; charset=utf-8"},
                                                    {"favicon.svg", "image/svg+xml"}};
  for (const auto& [file, type] : files) {
    const HttpResult r = http_request(port(), "GET", "/viewer/" + file);
    ASSERT_EQ(r.status, 200) << file;
    EXPECT_EQ(r.header("content-type"), type) << file;
    EXPECT_EQ(r.header("x-content-type-options"), "nosniff") << file;
    // Nothing from another origin: no absolute URL anywhere in the page's files (an SVG's
    // namespace name is not fetched).
    std::string body = r.body;
    const std::string svg_ns = "xmlns=\"http://www.w3.org/2000/svg\"";
    if (const auto at = body.find(svg_ns); at != std::string::npos) body.erase(at, svg_ns.size());
    EXPECT_EQ(body.find("://"), std::string::npos) << file;
    EXPECT_NE(root.body.find("viewer/" + file), std::string::npos) << "the page names " << file;
  }
  EXPECT_EQ(root.body.find("://"), std::string::npos);
  EXPECT_EQ(root.body.find("<script>"), std::string::npos) << "no inline script";
  EXPECT_EQ(root.body.find("style="), std::string::npos) << "no inline style";
  const std::string csp = root.header("content-security-policy");
  for (const char* part :
       {"default-src 'none'", "script-src 'self'", "style-src 'self'", "connect-src 'self'",
        "img-src 'self' blob:", "frame-ancestors 'none'"}) {
    EXPECT_NE(csp.find(part), std::string::npos) << part << " in " << csp;
  }
  EXPECT_EQ(csp.find("unsafe"), std::string::npos) << csp;
  // The page is open; what it calls is not.
  EXPECT_EQ(http_request(port(), "GET", "/v1/scenes").status, 401);
  EXPECT_EQ(http_request(port(), "GET", "/v1/batches").status, 401);
  const HttpResult post = http_request(port(), "POST", "/viewer", "x");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.header("allow"), "GET, HEAD, OPTIONS");
  for (const char* path : {"/viewer/nothing.js", "/viewer/viewer.js/x", "/viewer/..%2ftokens"}) {
    const HttpResult r = http_request(port(), "GET", path, {}, as(kFirst));
    EXPECT_EQ(r.status, 404) << path;
    EXPECT_EQ(r.header("content-type"), "application/problem+json") << path;
  }
}

TEST_F(ViewerRoutes, ListsHoldWhatTheCallerMadeAndNothingElse) {
  const json up = {{"gltf", inline_triangle_gltf()}};
  const HttpResult stored = http_request(port(), "POST", "/v1/scenes", up.dump(), as(kFirst, true));
  ASSERT_TRUE(stored.status == 201 || stored.status == 200) << stored.body;
  const std::string scene = json::parse(stored.body)["id"];
  const json batch = {
      {"image", {{"width", 32}, {"height", 32}}},
      {"path",
       {{"frames", 2},
        {"keyframes", {{{"position", {0, 1.6, 2.5}}, {"orientation", {0, 0, 0, 1}}}}}}}};
  const HttpResult created =
      http_request(port(), "POST", "/v1/batches", batch.dump(), as(kFirst, true));
  ASSERT_EQ(created.status, 202) << created.body;
  const std::string id = json::parse(created.body)["id"];

  const auto list = [&](const char* token, const char* what) {
    const HttpResult r = http_request(port(), "GET", std::string("/v1/") + what, {}, as(token));
    EXPECT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.header("content-type"), "application/json");
    return json::parse(r.body)[what];
  };
  const json scenes = list(kFirst, "scenes");
  ASSERT_EQ(scenes.size(), 1u) << scenes.dump();
  EXPECT_EQ(scenes[0]["id"], scene);
  EXPECT_EQ(scenes[0]["triangles"], 1);
  EXPECT_TRUE(list(kSecond, "scenes").empty()) << "another token sees none of them";
  EXPECT_TRUE(list(kSecond, "batches").empty());

  json mine;
  for (int i = 0; i < 3000; ++i) {
    mine = list(kFirst, "batches");
    if (mine.size() == 1 && mine[0]["state"] == "done") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(mine.size(), 1u) << mine.dump();
  EXPECT_EQ(mine[0]["id"], id);
  EXPECT_EQ(mine[0]["state"], "done");
  EXPECT_EQ(mine[0]["frames_done"], 2);
  EXPECT_EQ(mine[0]["frames_total"], 2);
  EXPECT_GT(mine[0]["timings"]["total"].get<double>(), 0.0);
  // The list says what GET /v1/batches/{id} says.
  const HttpResult one = http_request(port(), "GET", "/v1/batches/" + id, {}, as(kFirst));
  EXPECT_EQ(json::parse(one.body), mine[0]);

  // A second batch lists first (newest first); deleted ones and scenes leave the lists.
  const HttpResult again =
      http_request(port(), "POST", "/v1/batches", batch.dump(), as(kFirst, true));
  ASSERT_EQ(again.status, 202) << again.body;
  const std::string second = json::parse(again.body)["id"];
  const json both = list(kFirst, "batches");
  ASSERT_EQ(both.size(), 2u) << both.dump();
  EXPECT_EQ(both[0]["id"], second);
  EXPECT_EQ(http_request(port(), "DELETE", "/v1/batches/" + second, {}, as(kFirst)).status, 204);
  EXPECT_EQ(http_request(port(), "DELETE", "/v1/batches/" + id, {}, as(kFirst)).status, 204);
  EXPECT_TRUE(list(kFirst, "batches").empty());
  EXPECT_EQ(http_request(port(), "DELETE", "/v1/scenes/" + scene, {}, as(kFirst)).status, 204);
  EXPECT_TRUE(list(kFirst, "scenes").empty());
}

}  // namespace
}  // namespace terrell::testing
