// Terrell service handlers without a server: App::handle with a fake renderer behind the
// FrameRenderer interface, a real SceneStore, and no batch manager (batch routes then answer
// 503). Checks routing, status codes, problem+json bodies, headers and metrics.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "service/app.h"
#include "tests/e2e/e2e_support.h"
#include "tests/unit/service_fakes.h"

namespace terrell::service {
namespace {

using json = nlohmann::json;

class AppTest : public ::testing::Test {
 protected:
  HttpResponse call(const std::string& method, const std::string& path,
                    const std::string& body = {}, const std::string& type = "application/json",
                    const std::string& accept = {}) {
    HttpRequest r;
    r.method = method;
    r.path = path;
    r.body = body;
    if (!type.empty()) r.headers["content-type"] = type;
    if (!accept.empty()) r.headers["accept"] = accept;
    return app.handle(r);
  }
  static std::string header(const HttpResponse& r, const std::string& name) {
    for (const auto& [k, v] : r.headers) {
      if (k == name) return v;
    }
    return {};
  }
  static json problem(const HttpResponse& r) {
    EXPECT_EQ(header(r, "Content-Type"), "application/problem+json");
    return json::parse(r.body, nullptr, false);
  }

  ServiceConfig config;
  FakeRenderer renderer;
  FakeReadiness readiness;
  SceneStore scenes{64u << 20, {}};
  Metrics metrics;
  App app{config, renderer, readiness, scenes, nullptr, metrics, "data folder not writable (test)"};
};

TEST_F(AppTest, RenderPassesTheRequestAndSetsServerTiming) {
  const auto r =
      call("POST", "/v1/render",
           R"({"observer": {"velocity": [0, 0, -0.5]}, "image": {"width": 64, "height": 32}})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(header(r, "Content-Type"), "image/png");
  EXPECT_EQ(r.body.substr(1, 3), "PNG");
  EXPECT_NE(header(r, "Server-Timing").find("faces_render;dur=1.500"), std::string::npos);
  EXPECT_NE(header(r, "Server-Timing").find("queue;dur=0.250"), std::string::npos);
  EXPECT_EQ(renderer.last.request.image.width, 64);
  EXPECT_EQ(renderer.last.request.observer.velocity.z, -0.5);
  EXPECT_EQ(renderer.last.scene_key, kBuiltinSceneKey);
}

TEST_F(AppTest, CurlsDefaultContentTypeWithAJsonBodyIsAccepted) {
  EXPECT_EQ(call("POST", "/v1/render", "{}", "application/x-www-form-urlencoded").status, 200);
  EXPECT_EQ(call("POST", "/v1/render", "", "").status, 200);
}

TEST_F(AppTest, AcceptJson) {
  const auto r = call("POST", "/v1/render", "{}", "application/json", "application/json");
  ASSERT_EQ(r.status, 200);
  const json j = json::parse(r.body);
  EXPECT_EQ(j["image_base64"], "iVBORw==");
  EXPECT_EQ(j["timings"]["faces_render"], 1.5);
  EXPECT_TRUE(j["timings"].contains("scene_load"));
}

TEST_F(AppTest, StatusCodes) {
  EXPECT_EQ(call("POST", "/v1/render", "{nope").status, 400);
  EXPECT_EQ(problem(call("POST", "/v1/render", "{nope"))["status"], 400);
  EXPECT_EQ(call("POST", "/v1/render", R"({"image": {"width": 1.5}})").status, 400);
  EXPECT_EQ(call("POST", "/v1/render", R"({"observer": {"velocity": [1, 0, 0]}})").status, 422);
  EXPECT_EQ(
      problem(call("POST", "/v1/render", R"({"observer": {"velocity": [1, 0, 0]}})"))["field"],
      "observer.velocity");
  EXPECT_EQ(call("POST", "/v1/render", R"({"image": {"width": 100000, "height": 100000}})").status,
            422);
  EXPECT_EQ(call("POST", "/v1/render", "{}", "text/plain").status, 415);
  EXPECT_EQ(call("GET", "/v1/render").status, 405);
  EXPECT_EQ(header(call("GET", "/v1/render"), "Allow"), "POST, OPTIONS");
  EXPECT_EQ(call("PUT", "/v1/scenes/x").status, 405);
  EXPECT_EQ(call("GET", "/v2/render").status, 404);
  EXPECT_EQ(call("GET", "/v1/scenes/sha256:00").status, 404);
  EXPECT_EQ(call("POST", "/v1/render", R"({"scene": {"id": "sha256:00"}})").status, 404);
  EXPECT_EQ(renderer.calls, 0);
}

TEST_F(AppTest, OverloadIs503WithRetryAfter) {
  renderer.fail = make_error(ErrorCode::overloaded, "queue full");
  const auto r = call("POST", "/v1/render", "{}");
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(header(r, "Retry-After"), "1");
  EXPECT_EQ(problem(r)["status"], 503);
}

TEST_F(AppTest, NotReadyIs503AndSaysWhy) {
  readiness.is_ready = false;
  const auto r = call("GET", "/readyz");
  EXPECT_EQ(r.status, 503);
  EXPECT_NE(problem(r)["detail"].get<std::string>().find("no GL context"), std::string::npos);
  EXPECT_EQ(call("GET", "/healthz").status, 200);
}

TEST_F(AppTest, BatchesDisabledAnswer503) {
  const auto r = call("POST", "/v1/batches", R"({"frames": [{}]})");
  EXPECT_EQ(r.status, 503);
  EXPECT_NE(problem(r)["detail"].get<std::string>().find("not writable"), std::string::npos);
}

TEST_F(AppTest, BatchListWithoutBatchesIs503) {
  EXPECT_EQ(call("GET", "/v1/batches").status, 503);
  EXPECT_EQ(call("POST", "/v1/batches", R"({"frames": [{}]})").status, 503);
}

// However many scenes a caller stores, one list answer holds at most 100, most recently used
// first.
TEST_F(AppTest, SceneListHoldsAtMostAHundredMostRecentFirst) {
  std::vector<std::string> ids;
  for (int i = 0; i < 105; ++i) {
    json g = testing::inline_triangle_gltf();
    g["asset"]["generator"] = "scene " + std::to_string(i);
    const auto r = call("POST", "/v1/scenes", json{{"gltf", g}}.dump());
    ASSERT_EQ(r.status, 201) << r.body;
    ids.push_back(json::parse(r.body)["id"]);
  }
  const auto r = call("GET", "/v1/scenes");
  ASSERT_EQ(r.status, 200) << r.body;
  const json list = json::parse(r.body)["scenes"];
  ASSERT_EQ(list.size(), 100u);
  for (std::size_t i = 0; i < list.size(); ++i) EXPECT_EQ(list[i]["id"], ids[104 - i]) << i;
  EXPECT_EQ(list[0]["triangles"], 1);
}

TEST_F(AppTest, InfoReportsLimitsAndMetricsCountRoutes) {
  const auto info = call("GET", "/v1/info");
  ASSERT_EQ(info.status, 200);
  const json j = json::parse(info.body);
  EXPECT_EQ(j["limits"]["max_body_bytes"], config.max_body_bytes);
  EXPECT_EQ(j["limits"]["max_image_pixels"], config.limits.max_image_pixels);
  EXPECT_EQ(j["renderer"]["backend"], "fake");
  call("GET", "/v1/scenes/sha256:00");
  const std::string m = call("GET", "/metrics").body;
  EXPECT_NE(m.find(R"(route="/v1/scenes/{id}")"), std::string::npos) << m;
  EXPECT_NE(m.find(R"(status="404")"), std::string::npos);
}

TEST_F(AppTest, HandlersNeverThrow) {
  renderer.fail = make_error(ErrorCode::internal, "boom");
  EXPECT_EQ(call("POST", "/v1/render", "{}").status, 500);
  EXPECT_EQ(call("POST", "/v1/render", std::string(100000, '[')).status, 400);
}

}  // namespace
}  // namespace terrell::service
