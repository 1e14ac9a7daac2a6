// Terrell end-to-end: the real `terrell serve` on 127.0.0.1 with a free port, waited for on
// /readyz and stopped with SIGTERM. Frames posted in both body forms are diffed against the
// goldens in tests/golden; every error status is provoked and its problem+json checked;
// batches run to done, resume after SIGTERM and restart; 8 clients at once; same request,
// same bytes.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "renderer/image/image.h"
#include "tests/e2e/e2e_support.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string temp_dir(const std::string& name) { return fresh_dir("e2e", name); }

// A one-triangle glTF whose buffer is a data: URI, corners p[0..2], p[3..5], p[6..8].
json triangle_gltf(const float (&p)[9]) {
  std::vector<std::uint8_t> bytes(sizeof p);
  std::memcpy(bytes.data(), p, sizeof p);
  const glm::vec3 a(p[0], p[1], p[2]), b(p[3], p[4], p[5]), c(p[6], p[7], p[8]);
  const glm::vec3 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
  return terrell::testing::triangle_gltf("data:application/octet-stream;base64," + base64(bytes),
                                         lo, hi);
}

// Decodes a PNG response and checks it against a golden (tests/golden/<name>.png).
void expect_golden(const HttpResult& r, const std::string& name) {
  ASSERT_EQ(r.status, 200) << r.body;
  ASSERT_EQ(r.header("content-type"), "image/png");
  auto img = image::decode8(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
  ASSERT_TRUE(img) << img.error().message;
  const auto st =
      image::check_golden(*img, golden_dir() + "/" + name + ".png", output_dir() + "/e2e_" + name);
  EXPECT_TRUE(st) << st.error().message;
}

void expect_problem(const HttpResult& r, int status, const std::string& field = {}) {
  EXPECT_EQ(r.status, status) << r.body;
  EXPECT_EQ(r.header("content-type"), "application/problem+json") << r.body;
  const json j = json::parse(r.body, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.body;
  EXPECT_EQ(j.value("status", 0), status);
  EXPECT_FALSE(j.value("title", std::string()).empty());
  EXPECT_FALSE(j.value("type", std::string()).empty());
  EXPECT_FALSE(j.value("detail", std::string()).empty());
  if (!field.empty()) {
    EXPECT_EQ(j.value("field", std::string()), field) << r.body;
  }
}

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new std::string(temp_dir("shared"));
    server_ = new ServerProcess(terrell_binary(), server_args(*data_));
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    delete data_;
  }
  void SetUp() override {
    if (!server_->ok()) {
      const char* req = std::getenv("TERRELL_REQUIRE_GL");
      if (req != nullptr && std::string(req) == "1")
        FAIL() << "server did not become ready:\n" << server_->log();
      GTEST_SKIP() << "server did not become ready (no GL context?):\n" << server_->log();
    }
  }
  int port() const { return server_->port(); }
  static ServerProcess* server_;
  static std::string* data_;
};
ServerProcess* ServerTest::server_ = nullptr;
std::string* ServerTest::data_ = nullptr;

const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

TEST_F(ServerTest, HealthReadyInfoOpenApiMetrics) {
  EXPECT_EQ(http_request(port(), "GET", "/healthz").status, 200);
  EXPECT_EQ(http_request(port(), "GET", "/readyz").status, 200);
  const auto info = http_request(port(), "GET", "/v1/info");
  ASSERT_EQ(info.status, 200);
  const json j = json::parse(info.body);
  EXPECT_EQ(j["renderer"]["workers"], 2);
  EXPECT_TRUE(j["limits"].contains("max_body_bytes"));
  EXPECT_FALSE(j["renderer"]["gl_renderer"].get<std::string>().empty());
  const std::string gl_renderer = j["renderer"]["gl_renderer"];
  const std::string mesa = j["renderer"]["mesa_version"];
  if (gl_renderer.find("llvmpipe") != std::string::npos) {
    EXPECT_FALSE(mesa.empty());
  }
  const auto spec = http_request(port(), "GET", "/v1/openapi.yaml");
  ASSERT_EQ(spec.status, 200);
  EXPECT_NE(spec.body.find("openapi: 3.1"), std::string::npos);
  EXPECT_NE(spec.body.find("/v1/render"), std::string::npos);
  http_request(port(), "POST", "/v1/render", "{}", kJson);
  const auto m = http_request(port(), "GET", "/metrics");
  ASSERT_EQ(m.status, 200);
  EXPECT_NE(m.body.find("terrell_http_requests_total{"), std::string::npos);
  EXPECT_NE(m.body.find("route=\"/v1/render\""), std::string::npos);
  EXPECT_NE(m.body.find("terrell_render_stage_seconds_bucket{"), std::string::npos);
  EXPECT_NE(m.body.find("terrell_render_queue_depth"), std::string::npos);
  EXPECT_NE(m.body.find("terrell_scene_cache_bytes"), std::string::npos);
  EXPECT_NE(m.body.find("terrell_build_info{"), std::string::npos);
  EXPECT_NE(m.body.find("mesa=\"" + mesa + "\""), std::string::npos) << m.body;
}

TEST_F(ServerTest, EmptyBodyRendersTheBoxRoomLikeTheReadme) {
  // What `curl -X POST localhost:8080/v1/render -d '{}' -o frame.png` sends.
  const auto r = http_request(port(), "POST", "/v1/render", "{}",
                              {{"Content-Type", "application/x-www-form-urlencoded"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.header("content-type"), "image/png");
  const std::string timing = r.header("server-timing");
  for (const char* stage : {"faces_render", "faces_transfer", "sphere", "readback", "encode",
                            "total", "queue", "scene_load"}) {
    EXPECT_NE(timing.find(std::string(stage) + ";dur="), std::string::npos) << timing;
  }
}

TEST_F(ServerTest, BoxRoomMatchesTheGoldens) {
  for (const auto& [beta, tag] :
       std::vector<std::pair<double, std::string>>{{0.0, "0"}, {0.9, "0_9"}, {0.99, "0_99"}}) {
    const json body = {{"observer", {{"velocity", {0.0, 0.0, -beta}}}},
                       {"image", {{"width", 256}, {"height", 256}}}};
    expect_golden(http_request(port(), "POST", "/v1/render", body.dump(), kJson),
                  "box_room_beta_" + tag);
  }
}

struct CorpusScene {
  std::string folder, file, golden;
};

class CorpusServerTest : public ServerTest {
 protected:
  std::map<std::string, std::string> files(const CorpusScene& c) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::directory_iterator(*scenes_dir() + "/" + c.folder)) {
      if (!e.is_regular_file()) continue;
      auto bytes = read_file(e.path().string());
      out[e.path().filename().string()] = std::string(bytes->begin(), bytes->end());
    }
    return out;
  }
};

// Runs the CLI (`terrell render ARGS --out FILE`) and returns the file's bytes.
std::string cli_render(const std::string& args, const std::string& out) {
  const std::string cmd =
      std::string(terrell_binary()) + " render " + args + " --out " + out + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto bytes = read_file(out);
  EXPECT_TRUE(bytes.has_value()) << out;
  return bytes ? std::string(bytes->begin(), bytes->end()) : std::string();
}

// Both front ends: the same request gives the same bytes over HTTP as from the CLI (one code
// path), for every method, effect, projection and background.
TEST_F(ServerTest, MethodsEffectsPanoramasAndBackgroundsMatchTheCli) {
  const std::string dir = temp_dir("issue5");
  struct Case {
    json body;
    std::string cli;
    std::string type;
  };
  const std::vector<Case> cases = {
      {{{"observer", {{"velocity", {0, 0, -0.9}}}},
        {"image",
         {{"width", 256},
          {"projection", "equirect"},
          {"tonemap", "aces"},
          {"exposure", -3},
          {"png_level", 6}}},
        {"render", {{"method", "exact"}, {"effects", {{"doppler", true}, {"searchlight", true}}}}}},
       "--velocity 0,0,-0.9 --width 256 --projection equirect --tonemap aces --exposure -3 "
       "--png-level 6 "
       "--method exact --doppler --searchlight",
       "image/png"},
      {{{"observer",
         {{"velocity", {0.5, 0, -0.5}}, {"position", {0, 1.6, 40}}, {"look_at", {0, 1.6, 0}}}},
        {"image", {{"width", 200}, {"height", 160}, {"projection", "fisheye"}, {"fov_y", 200}}},
        {"render", {{"method", "polygon"}}},
        {"scene", {{"background", {{"stars", {{"count", 5000}, {"seed", 3}}}}}}}},
       "--velocity 0.5,0,-0.5 --position 0,1.6,40 --look-at 0,1.6,0 --width 200 --height 160 "
       "--projection fisheye --fov-y 200 --method polygon --background stars:5000:3",
       "image/png"},
      {{{"observer", {{"velocity", {0, 0.3, -0.6}}}},
        {"image",
         {{"width", 96},
          {"height", 64},
          {"format", "exr"},
          {"doppler_channel", true},
          {"exr_compression", "piz"}}},
        {"render",
         {{"method", "cubemap"}, {"effects", {{"doppler", true}}}, {"illuminant_k", 5000}}},
        {"scene", {{"background", {{"color", {0.1, 0.2, 0.3}}}}}}},
       "--velocity 0,0.3,-0.6 --width 96 --height 64 --format exr --doppler-channel "
       "--exr-compression piz --method "
       "cubemap --doppler --illuminant-k 5000 --background color:0.1,0.2,0.3",
       "image/x-exr"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const auto r = http_request(port(), "POST", "/v1/render", c.body.dump(), kJson);
    ASSERT_EQ(r.status, 200) << c.body.dump() << "\n" << r.body;
    EXPECT_EQ(r.header("content-type"), c.type);
    const std::string cli = cli_render(
        c.cli, dir + "/cli" + std::to_string(n++) + (c.type == "image/png" ? ".png" : ".exr"));
    EXPECT_TRUE(r.body == cli) << "HTTP and CLI differ for " << c.cli;
  }
  // An environment image: as a multipart part named by scene.background.environment, and as
  // environment_base64 in JSON; both equal the CLI's --background env:FILE.
  const std::string env_path = dir + "/env.png";
  const std::string env =
      cli_render("--velocity 0,0,0 --width 256 --projection equirect", env_path);
  ASSERT_FALSE(env.empty());
  // A one-triangle glTF (its buffer a data: URI) for the multipart scene, beside the image.
  const json gltf = triangle_gltf({-1, 0, -5, 1, 0, -5, 0, 1, -5});
  const std::string gltf_path = dir + "/tri.gltf";
  { std::ofstream(gltf_path) << gltf.dump(); }
  const json request = {
      {"observer",
       {{"velocity", {0, 0, -0.8}}, {"position", {0, 0.3, 0}}, {"look_at", {0, 0.3, -5}}}},
      {"image", {{"width", 128}, {"height", 128}}},
      {"scene", {{"background", {{"environment", "sky.png"}}}}}};
  std::string type;
  const std::string body = multipart_body({{"request", "", "application/json", request.dump()},
                                           {"scene", "tri.gltf", "model/gltf+json", gltf.dump()},
                                           {"sky", "sky.png", "image/png", env}},
                                          &type);
  const auto multipart = http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}});
  ASSERT_EQ(multipart.status, 200) << multipart.body;
  json inline_env = request;
  inline_env["scene"] = {
      {"gltf", gltf},
      {"background",
       {{"environment_base64", base64(std::vector<std::uint8_t>(env.begin(), env.end()))}}}};
  const auto json_env = http_request(port(), "POST", "/v1/render", inline_env.dump(), kJson);
  ASSERT_EQ(json_env.status, 200) << json_env.body;
  const std::string cli = cli_render("--scene " + gltf_path +
                                         " --velocity 0,0,-0.8 --position 0,0.3,0 --look-at "
                                         "0,0.3,-5 --width 128 --height 128 --background env:" +
                                         env_path,
                                     dir + "/cli_env.png");
  EXPECT_TRUE(json_env.body == cli);
  EXPECT_TRUE(multipart.body == cli);
  // And the errors name the field.
  expect_problem(
      http_request(port(), "POST", "/v1/render",
                   R"({"image": {"projection": "equirect", "width": 300, "height": 300}})", kJson),
      422, "image.width");
  expect_problem(
      http_request(port(), "POST", "/v1/render",
                   R"({"scene": {"background": {"environment_base64": "AAAA"}}})", kJson),
      422, "scene.background.environment");
  expect_problem(http_request(port(), "POST", "/v1/render",
                              R"({"render": {"effects": {"doppler": "yes"}}})", kJson),
                 400, "render.effects.doppler");
}

TEST_F(CorpusServerTest, SharedScenesInBothBodyFormsMatchTheGoldens) {
  if (!scenes_dir()) GTEST_SKIP() << scenes_dir_skip_message();
  // The goldens move toward the centre from the default pose, direction -(0, 0.35, 1)/|.|.
  const double n = std::sqrt(0.35 * 0.35 + 1.0);
  const json request = {{"observer", {{"velocity", {0.0, -0.9 * 0.35 / n, -0.9 / n}}}},
                        {"image", {{"width", 256}, {"height", 256}}}};
  // A .glb as JSON (base64) and as multipart.
  const CorpusScene glb{"MetalRoughSpheresNoTextures", "MetalRoughSpheresNoTextures.glb",
                        "metal_rough_spheres_beta_0_9"};
  const auto glb_files = files(glb);
  json with_scene = request;
  const std::string& glb_bytes = glb_files.at(glb.file);
  with_scene["scene"] = {
      {"glb_base64", base64(std::vector<std::uint8_t>(glb_bytes.begin(), glb_bytes.end()))}};
  expect_golden(http_request(port(), "POST", "/v1/render", with_scene.dump(), kJson), glb.golden);
  std::string type;
  std::string body = multipart_body({{"request", "", "application/json", request.dump()},
                                     {"scene", glb.file, "model/gltf-binary", glb_bytes}},
                                    &type);
  expect_golden(http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}}),
                glb.golden);
  // A .gltf with its .bin as multipart.
  const CorpusScene gltf{"OrientationTest", "OrientationTest.gltf", "orientation_test_beta_0_9"};
  std::vector<FormPart> parts = {{"request", "", "application/json", request.dump()}};
  for (const auto& [name, bytes] : files(gltf)) {
    if (name.find(".gltf") != std::string::npos || name.find(".bin") != std::string::npos) {
      parts.push_back({"file", name, "application/octet-stream", bytes});
    }
  }
  body = multipart_body(parts, &type);
  expect_golden(http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}}),
                gltf.golden);
}

TEST_F(CorpusServerTest, InlineGltfWithDataUris) {
  if (!scenes_dir()) GTEST_SKIP() << scenes_dir_skip_message();
  // SimpleMeshes embeds its buffer as a data: URI, so it can travel inline.
  const auto bytes = read_file(*scenes_dir() + "/SimpleMeshes/SimpleMeshes.gltf");
  ASSERT_TRUE(bytes);
  json body = {{"scene", {{"gltf", json::parse(std::string(bytes->begin(), bytes->end()))}}},
               {"image", {{"width", 64}, {"height", 64}}}};
  const auto r = http_request(port(), "POST", "/v1/render", body.dump(), kJson);
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.header("content-type"), "image/png");
}

TEST_F(ServerTest, ScenesAreContentAddressed) {
  const json gltf = triangle_gltf({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const json up = {{"gltf", gltf}};
  const auto a = http_request(port(), "POST", "/v1/scenes", up.dump(), kJson);
  ASSERT_TRUE(a.status == 201 || a.status == 200) << a.body;
  const json ja = json::parse(a.body);
  const std::string id = ja["id"];
  EXPECT_EQ(id.rfind("sha256:", 0), 0u);
  EXPECT_EQ(a.header("location"), "/v1/scenes/" + id);
  EXPECT_EQ(ja["triangles"], 1);
  EXPECT_EQ(ja["meshes"], 1);
  const auto b = http_request(port(), "POST", "/v1/scenes", up.dump(), kJson);
  EXPECT_EQ(json::parse(b.body)["id"], id);
  EXPECT_EQ(http_request(port(), "GET", "/v1/scenes/" + id).status, 200);
  const json render = {{"scene", {{"id", id}}}, {"image", {{"width", 32}, {"height", 32}}}};
  EXPECT_EQ(http_request(port(), "POST", "/v1/render", render.dump(), kJson).status, 200);
  EXPECT_EQ(http_request(port(), "DELETE", "/v1/scenes/" + id).status, 204);
  expect_problem(http_request(port(), "GET", "/v1/scenes/" + id), 404);
  expect_problem(http_request(port(), "POST", "/v1/render", render.dump(), kJson), 404);
}

TEST_F(ServerTest, AcceptJsonGivesTimingsAndBase64) {
  const json body = {{"image", {{"width", 64}, {"height", 48}, {"format", "exr"}}}};
  auto headers = kJson;
  headers["Accept"] = "application/json";
  const auto r = http_request(port(), "POST", "/v1/render", body.dump(), headers);
  ASSERT_EQ(r.status, 200) << r.body;
  const json j = json::parse(r.body);
  EXPECT_EQ(j["format"], "exr");
  EXPECT_EQ(j["width"], 64);
  for (const char* k : {"faces_render", "faces_transfer", "sphere", "readback", "encode", "total",
                        "queue", "scene_load"}) {
    EXPECT_TRUE(j["timings"].contains(k)) << k;
  }
  EXPECT_GT(j["image_base64"].get<std::string>().size(), 100u);
}

// render.sky_reuse through HTTP, on the suite's server of two workers: a beta drag at one place
// stays on the worker that holds its sky (the first frame fresh, the second filling the cache,
// every later one reusing tiles), each frame says so (JSON `tiles`, Server-Timing) and is as
// close to the exact reference (method exact at twice the size, box-filtered) as the fresh
// frame, within 0.5 dB; without the flag nothing is cached.
TEST_F(ServerTest, SkyReuseKeepsAPlaceOnItsWorkerAndThePicture) {
  auto headers = kJson;
  headers["Accept"] = "application/json";
  auto render = [&](double beta, bool reuse, const char* method = "sphere", int size = 128) {
    json body = {{"observer", {{"velocity", {0.0, 0.0, -beta}}}},
                 {"image", {{"width", size}, {"height", size}}},
                 {"render", {{"method", method}, {"sky_reuse", reuse}}}};
    const auto r = http_request(port(), "POST", "/v1/render", body.dump(), headers);
    EXPECT_EQ(r.status, 200) << r.body;
    return r;
  };
  auto picture = [](const HttpResult& r) {
    const auto bytes = api::decode_base64(json::parse(r.body)["image_base64"].get<std::string>());
    if (!bytes) return image::Image8{};
    auto img = image::decode8(*bytes);
    EXPECT_TRUE(img);
    return img ? *img : image::Image8{};
  };
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    const double beta = 0.5 + 0.05 * k;
    const auto cached = render(beta, true);
    const auto fresh = render(beta, false);
    const json c = json::parse(cached.body), f = json::parse(fresh.body);
    EXPECT_EQ(c["tiles"]["sky_cache"], k > 0) << "a place's first frame is fresh";
    EXPECT_FALSE(f["tiles"]["sky_cache"]);
    if (k > 1) {
      EXPECT_GT(c["tiles"]["reused"].get<int>(), 0) << "the same worker, its sky kept";
    }
    EXPECT_NE(cached.header("server-timing").find("tiles;desc=\""), std::string::npos);
    const image::Image8 ref = image::downsample(picture(render(beta, false, "exact", 256)), 2);
    EXPECT_GE(image::compare(picture(cached), ref).psnr_db,
              image::compare(picture(fresh), ref).psnr_db - 0.5);
  }
  const json info = json::parse(http_request(port(), "GET", "/v1/info").body);
  EXPECT_EQ(info["limits"]["sky_cache_bytes_per_worker"], 128 << 20);
}

TEST_F(ServerTest, EveryErrorIsProblemJson) {
  expect_problem(http_request(port(), "POST", "/v1/render", "{\"observer\": ", kJson), 400);
  expect_problem(
      http_request(port(), "POST", "/v1/render", R"({"image": {"width": "big"}})", kJson), 400,
      "image.width");
  expect_problem(http_request(port(), "GET", "/v1/nothing-here"), 404);
  expect_problem(http_request(port(), "GET", "/v1/batches/b-0123456789abcdef"), 404);
  expect_problem(http_request(port(), "GET", "/v1/render"), 405);
  EXPECT_EQ(http_request(port(), "GET", "/v1/render").header("allow"), "POST, OPTIONS");
  expect_problem(http_request(port(), "POST", "/v1/render", "x", {{"Content-Type", "text/plain"}}),
                 415);
  expect_problem(http_request(port(), "POST", "/v1/render",
                              R"({"observer": {"velocity": [0, 0, 1.0]}})", kJson),
                 422, "observer.velocity");
  expect_problem(http_request(port(), "POST", "/v1/render", R"({"image": {"width": 0}})", kJson),
                 422, "image.width");
  expect_problem(
      http_request(
          port(), "POST", "/v1/render",
          R"({"scene": {"gltf": {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "/etc/passwd"}]}}})",
          kJson),
      422);
}

// The box room's red box flying across at u = 0.9, seen 11 m of light travel after it left its
// place: a different picture from the room at rest, the same bytes for the same request, and a
// problem naming the field for a node the scene lacks or a speed of light.
TEST_F(ServerTest, MovingBodiesThroughHttp) {
  const std::string moving =
      R"({"scene": {"motions": [{"node": "box-red", "velocity": [0.9, 0, 0]}]},
          "observer": {"velocity": [0, 0, 0], "time": 11}, "image": {"width": 128, "height": 128}})";
  const std::string still =
      R"({"observer": {"velocity": [0, 0, 0], "time": 11}, "image": {"width": 128, "height": 128}})";
  const auto a = http_request(port(), "POST", "/v1/render", moving, kJson);
  const auto b = http_request(port(), "POST", "/v1/render", moving, kJson);
  const auto c = http_request(port(), "POST", "/v1/render", still, kJson);
  ASSERT_EQ(a.status, 200) << a.body;
  ASSERT_EQ(c.status, 200) << c.body;
  EXPECT_EQ(a.body, b.body) << "the same request, the same bytes";
  EXPECT_NE(a.body, c.body) << "the moving box should change the picture";
  expect_problem(
      http_request(port(), "POST", "/v1/render",
                   R"({"scene": {"motions": [{"node": "box-purple", "velocity": [0.5, 0, 0]}]}})",
                   kJson),
      422, "scene.motions[0].node");
  expect_problem(
      http_request(port(), "POST", "/v1/render",
                   R"({"scene": {"motions": [{"node": 0, "velocity": [0, 0, 1]}]}})", kJson),
      422, "scene.motions[0].velocity");
  expect_problem(
      http_request(port(), "POST", "/v1/render", R"({"observer": {"time": "now"}})", kJson), 400,
      "observer.time");
}

TEST_F(ServerTest, BodyOverTheLimitIs413) {
  const std::string data = temp_dir("small");
  ServerProcess small(terrell_binary(),
                      server_args(data, {"--max-body-bytes", "2048", "--workers", "1"}));
  ASSERT_TRUE(small.ok()) << small.log();
  expect_problem(http_request(small.port(), "POST", "/v1/render", std::string(4096, ' '), kJson),
                 413);
  EXPECT_EQ(small.terminate(), 0);
}

TEST_F(ServerTest, OverloadAnswers503WithRetryAfter) {
  const std::string data = temp_dir("overload");
  ServerProcess tiny(terrell_binary(), server_args(data, {"--workers", "1", "--queue", "1"}));
  ASSERT_TRUE(tiny.ok()) << tiny.log();
  const json heavy = {{"image", {{"width", 1024}, {"height", 1024}}},
                      {"observer", {{"velocity", {0, 0, -0.9}}}}};
  std::atomic<int> ok{0}, overloaded{0}, other{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < 6; ++i) {
    clients.emplace_back([&] {
      const auto r = http_request(tiny.port(), "POST", "/v1/render", heavy.dump(), kJson);
      if (r.status == 200) {
        ++ok;
      } else if (r.status == 503 && !r.header("retry-after").empty() &&
                 r.header("content-type") == "application/problem+json") {
        ++overloaded;
      } else {
        ++other;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_GE(ok.load(), 1);
  EXPECT_GE(overloaded.load(), 1);
  EXPECT_EQ(other.load(), 0);
  EXPECT_EQ(tiny.terminate(), 0);
}

TEST_F(ServerTest, EightClientsAtOnceGetCorrectFrames) {
  std::vector<std::thread> clients;
  std::vector<HttpResult> results(8);
  for (int i = 0; i < 8; ++i) {
    clients.emplace_back([&, i] {
      const double beta = i % 2 == 0 ? 0.9 : 0.0;
      const json body = {{"observer", {{"velocity", {0.0, 0.0, -beta}}}},
                         {"image", {{"width", 256}, {"height", 256}}}};
      results[static_cast<std::size_t>(i)] =
          http_request(port(), "POST", "/v1/render", body.dump(), kJson, 120000);
    });
  }
  for (auto& t : clients) t.join();
  for (int i = 0; i < 8; ++i) {
    SCOPED_TRACE(i);
    expect_golden(results[static_cast<std::size_t>(i)],
                  i % 2 == 0 ? "box_room_beta_0_9" : "box_room_beta_0");
  }
}

TEST_F(ServerTest, SameRequestSameBytes) {
  const json body = {{"observer", {{"velocity", {0.2, 0.1, -0.7}}, {"position", {1, 1.5, 0}}}},
                     {"image", {{"width", 160}, {"height", 90}}}};
  const auto a = http_request(port(), "POST", "/v1/render", body.dump(), kJson);
  const auto b = http_request(port(), "POST", "/v1/render", body.dump(), kJson);
  ASSERT_EQ(a.status, 200);
  EXPECT_EQ(a.body, b.body);
}

// The encoding options change the bytes, never the pixels: PNG at zlib level 0 is larger than
// at 9, EXR with piz differs from zip, and each decodes to the same image.
TEST_F(ServerTest, EncodingOptionsChangeBytesNotPixels) {
  auto render = [&](const json& image) {
    json im = {{"width", 160}, {"height", 90}};
    for (const auto& [k, v] : image.items()) im[k] = v;
    const json body = {{"observer", {{"velocity", {0, 0, -0.6}}}}, {"image", im}};
    const auto r = http_request(port(), "POST", "/v1/render", body.dump(), kJson);
    EXPECT_EQ(r.status, 200) << r.body;
    return std::vector<std::uint8_t>(r.body.begin(), r.body.end());
  };
  const auto stored = render({{"png_level", 0}});
  const auto smallest = render({{"png_level", 9}});
  EXPECT_GT(stored.size(), smallest.size());
  auto a = image::decode8(stored);
  auto b = image::decode8(smallest);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->pixels, b->pixels);
  const auto zip = render({{"format", "exr"}});
  const auto piz = render({{"format", "exr"}, {"exr_compression", "piz"}});
  EXPECT_NE(zip, piz);
  auto fz = image::decodef(zip);
  auto fp = image::decodef(piz);
  ASSERT_TRUE(fz && fp);
  EXPECT_EQ(fz->pixels, fp->pixels);
}

// Reads the ustar archive's member names.
std::vector<std::string> tar_members(const std::string& tar) {
  std::vector<std::string> names;
  std::size_t at = 0;
  while (at + 512 <= tar.size()) {
    const std::string name(tar.c_str() + at);
    if (name.empty()) break;
    const std::size_t size = std::stoul(std::string(tar.c_str() + at + 124, 11), nullptr, 8);
    names.push_back(name);
    at += 512 + (size + 511) / 512 * 512;
  }
  return names;
}

json wait_batch(int port, const std::string& id, const std::string& state, int timeout_s) {
  json j;
  for (int i = 0; i < timeout_s * 10; ++i) {
    const auto r = http_request(port, "GET", "/v1/batches/" + id);
    if (r.status != 200) return json();
    j = json::parse(r.body);
    if (j["state"] == state || j["state"] == "failed") return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return j;
}

json path_batch(int frames) {
  return {{"image", {{"width", 64}, {"height", 64}}},
          {"path",
           {{"frames", frames},
            {"keyframes",
             {{{"position", {0, 1.6, 2.5}}, {"orientation", {0, 0, 0, 1}}, {"velocity", {0, 0, 0}}},
              {{"position", {0, 1.6, -8}},
               {"look_at", {0, 1.6, -20}},
               {"velocity", {0, 0, -0.95}}}}}}}};
}

TEST_F(ServerTest, BatchAlongAPathRunsToDoneWithEveryFrameInTheArchive) {
  const auto created = http_request(port(), "POST", "/v1/batches", path_batch(24).dump(), kJson);
  ASSERT_EQ(created.status, 202) << created.body;
  const std::string id = json::parse(created.body)["id"];
  EXPECT_EQ(created.header("location"), "/v1/batches/" + id);
  const json st = wait_batch(port(), id, "done", 300);
  ASSERT_EQ(st["state"], "done") << st.dump();
  EXPECT_EQ(st["frames_done"], 24);
  EXPECT_GT(st["timings"]["total"].get<double>(), 0.0);
  const auto frame = http_request(port(), "GET", "/v1/batches/" + id + "/frames/23");
  EXPECT_EQ(frame.status, 200);
  EXPECT_EQ(frame.header("content-type"), "image/png");
  expect_problem(http_request(port(), "GET", "/v1/batches/" + id + "/frames/24"), 404);
  const auto tar = http_request(port(), "GET", "/v1/batches/" + id + "/archive");
  ASSERT_EQ(tar.status, 200);
  const auto names = tar_members(tar.body);
  int frames = 0;
  for (const auto& n : names) frames += n.find("frame_") == 0 ? 1 : 0;
  EXPECT_EQ(frames, 24);
  EXPECT_NE(std::find(names.begin(), names.end(), "timings.json"), names.end());
}

TEST_F(ServerTest, BatchInterruptedBySigtermResumesAfterRestart) {
  const std::string data = temp_dir("resume");
  std::string id;
  {
    ServerProcess first(terrell_binary(), server_args(data, {"--workers", "1"}));
    ASSERT_TRUE(first.ok()) << first.log();
    json big = path_batch(120);
    big["image"] = {{"width", 192}, {"height", 192}};
    const auto created = http_request(first.port(), "POST", "/v1/batches", big.dump(), kJson);
    ASSERT_EQ(created.status, 202) << created.body;
    id = json::parse(created.body)["id"];
    for (int i = 0; i < 600; ++i) {
      const json j = json::parse(http_request(first.port(), "GET", "/v1/batches/" + id).body);
      if (j["frames_done"].get<int>() >= 3) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(first.terminate(), 0) << first.log();
  }
  ServerProcess second(terrell_binary(), server_args(data, {"--workers", "1"}));
  ASSERT_TRUE(second.ok()) << second.log();
  const json before = json::parse(http_request(second.port(), "GET", "/v1/batches/" + id).body);
  EXPECT_LT(before["frames_done"].get<int>(), 120)
      << "the batch finished before SIGTERM: make it longer";
  const json st = wait_batch(second.port(), id, "done", 600);
  ASSERT_EQ(st["state"], "done") << st.dump();
  const auto names =
      tar_members(http_request(second.port(), "GET", "/v1/batches/" + id + "/archive").body);
  std::set<std::string> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), names.size()) << "a member appears twice";
  int frames = 0;
  for (const auto& n : names) frames += n.find("frame_") == 0 ? 1 : 0;
  EXPECT_EQ(frames, 120);
}

TEST_F(ServerTest, SigtermDrainsARenderInFlight) {
  const std::string data = temp_dir("drain");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1"}));
  ASSERT_TRUE(s.ok()) << s.log();
  HttpResult r;
  std::thread client([&] {
    const json heavy = {{"image", {{"width", 1024}, {"height", 1024}}},
                        {"observer", {{"velocity", {0, 0, -0.9}}}}};
    r = http_request(s.port(), "POST", "/v1/render", heavy.dump(), kJson);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(s.terminate(), 0) << s.log();
  client.join();
  EXPECT_EQ(r.status, 200) << "the render in flight was dropped\n" << s.log();
}

}  // namespace
}  // namespace terrell::testing
