// Terrell end-to-end reliability: the real `terrell serve` against hostile input (URI escapes
// aimed at real files outside the upload, malformed JSON and multipart, a PNG that declares
// 60000x60000), slow and vanishing clients, faults (no GL context, an unusable data folder,
// SIGKILL mid-batch), 32 concurrent clients mixing valid and invalid requests, and a soak that
// watches the server's RSS and live GL objects (TERRELL_SOAK_RENDERS, default 200; the full
// form is 2000).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "renderer/image/image.h"
#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string temp_dir(const std::string& name) { return fresh_dir("rel", name); }
using Clock = std::chrono::steady_clock;

const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

void expect_healthy(int port) {
  EXPECT_EQ(http_request(port, "GET", "/healthz").status, 200);
  EXPECT_EQ(http_request(port, "GET", "/readyz").status, 200);
  const json small = {{"image", {{"width", 32}, {"height", 32}}}};
  const auto r = http_request(port, "POST", "/v1/render", small.dump(), kJson);
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.header("content-type"), "image/png");
}

std::string read_text(const std::string& path) {
  const auto bytes = read_file(path);
  return bytes ? std::string(bytes->begin(), bytes->end()) : std::string();
}

// ---------------------------------------------------------------------------------------------
// Hostile input, against one shared server.

class ReliabilityInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new std::string(temp_dir("input"));
    server_ = new ServerProcess(terrell_binary(), server_args(*data_));
  }
  static void TearDownTestSuite() {
    if (server_ != nullptr) {
      EXPECT_EQ(server_->terminate(), 0) << server_->log();
    }
    delete server_;
    server_ = nullptr;
    delete data_;
  }
  void SetUp() override { TERRELL_NEED_SERVER(*server_); }
  int port() const { return server_->port(); }
  static ServerProcess* server_;
  static std::string* data_;
};
ServerProcess* ReliabilityInput::server_ = nullptr;
std::string* ReliabilityInput::data_ = nullptr;

TEST_F(ReliabilityInput, SceneUrisNeverEscapeTheUpload) {
  // A real file outside the upload holding exactly the 36 bytes the scene needs: if any URI
  // below reached it, the render would succeed. Also placed in the server's working directory
  // and one folder up, where relative tricks would land.
  const std::string outside_dir = temp_dir("outside");
  const std::string secret = outside_dir + "/secret.bin";
  { std::ofstream(secret, std::ios::binary) << triangle_bytes(); }
  const std::string cwd = fs::current_path().string();
  { std::ofstream(cwd + "/secret.bin", std::ios::binary) << triangle_bytes(); }
  const std::string passwd = read_text("/etc/passwd");
  const std::string passwd_line = passwd.substr(0, passwd.find('\n'));
  std::string up;
  for (int i = 0; i < 12; ++i) up += "../";
  const std::vector<std::string> uris = {
      secret,
      "file://" + secret,
      "file:" + secret,
      "FILE://" + secret,
      "file://localhost" + secret,
      up + secret.substr(1),
      "./" + up + secret.substr(1),
      "../secret.bin",
      "sub/../../secret.bin",
      "/etc/passwd",
      "//etc/passwd",
      up + "etc/passwd",
      "file:///etc/passwd",
      "http://127.0.0.1:1/secret.bin",
      "https://example.invalid/secret.bin",
      "ftp://example.invalid/secret.bin",
      "%2e%2e/%2e%2e/%2e%2e/etc/passwd",
      "%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
      "..%2f..%2f..%2fetc%2fpasswd",
      "%2fetc%2fpasswd",
      "%252e%252e/etc/passwd",
      "..\\..\\..\\etc\\passwd",
      "..%5c..%5cetc%5cpasswd",
      "C:/Windows/win.ini",
      "C:\\Windows\\win.ini",
      "\\\\server\\share\\secret.bin",
      "%c0%ae%c0%ae/%c0%ae%c0%ae/etc/passwd",                          // overlong UTF-8 '.'
      "\xef\xbc\x8e\xef\xbc\x8e/\xef\xbc\x8e\xef\xbc\x8e/etc/passwd",  // fullwidth full stops
      "\xe2\x80\xa5/etc/passwd",                                       // two dot leader
      "..\xe2\x88\x95..\xe2\x88\x95"
      "etc\xe2\x88\x95"
      "passwd",  // division slash
      "b.bin%00/../../etc/passwd",
      std::string("b.bin\0/../../etc/passwd", 24),
      "b.bin\n/../../etc/passwd",
      "data:application/octet-stream;base64,@@@@",
      "secret.bin",  // a name in the working directory, not in the upload
  };
  int tried = 0;
  for (const std::string& uri : uris) {
    SCOPED_TRACE(uri);
    ++tried;
    // As a buffer URI, in a multipart upload that also carries a harmless b.bin.
    std::string type;
    const std::string body = multipart_body(
        {{"request", "", "application/json", R"({"image": {"width": 16, "height": 16}})"},
         {"file", "scene.gltf", "model/gltf+json", triangle_gltf(uri).dump()},
         {"file", "b.bin", "application/octet-stream", triangle_bytes()}},
        &type);
    const auto r = http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}});
    EXPECT_TRUE(is_problem(r, 400, 499));
    EXPECT_EQ(r.body.find(passwd_line), std::string::npos) << "the problem carries /etc/passwd";
    // As an image URI too (a texture).
    json g = triangle_gltf("b.bin");
    g["images"] = {{{"uri", uri}}};
    g["textures"] = {{{"source", 0}}};
    g["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    g["meshes"][0]["primitives"][0]["material"] = 0;
    const std::string body2 = multipart_body(
        {{"request", "", "application/json", R"({"image": {"width": 16, "height": 16}})"},
         {"file", "scene.gltf", "model/gltf+json", g.dump()},
         {"file", "b.bin", "application/octet-stream", triangle_bytes()}},
        &type);
    const auto r2 = http_request(port(), "POST", "/v1/render", body2, {{"Content-Type", type}});
    // A texture that cannot be resolved is refused, never read from outside.
    EXPECT_TRUE(is_problem(r2, 400, 499));
    EXPECT_EQ(r2.body.find(passwd_line), std::string::npos);
    // Inline (JSON) and as an upload.
    const json inline_body = {{"scene", {{"gltf", triangle_gltf(uri)}}}};
    EXPECT_TRUE(is_problem(http_request(port(), "POST", "/v1/render", inline_body.dump(), kJson),
                           400, 499));
    EXPECT_TRUE(is_problem(http_request(port(), "POST", "/v1/scenes",
                                        json{{"gltf", triangle_gltf(uri)}}.dump(), kJson),
                           400, 499));
  }
  // The control: the same scene with its buffer in the upload renders.
  std::string type;
  const std::string ok_body = multipart_body(
      {{"request", "", "application/json", R"({"image": {"width": 16, "height": 16}})"},
       {"file", "scene.gltf", "model/gltf+json", triangle_gltf("b.bin").dump()},
       {"file", "b.bin", "application/octet-stream", triangle_bytes()}},
      &type);
  EXPECT_EQ(http_request(port(), "POST", "/v1/render", ok_body, {{"Content-Type", type}}).status,
            200);
  fs::remove(cwd + "/secret.bin");
  std::printf("[ reliability ] %d escaping URIs x 4 request forms refused\n", tried);
  expect_healthy(port());
}

TEST_F(ReliabilityInput, MalformedJsonIsAlways4xx) {
  std::string deep_array(100000, '[');
  std::string deep_object;
  for (int i = 0; i < 5000; ++i) deep_object += "{\"observer\":";
  const std::vector<std::string> bodies = {
      "{",
      "}",
      "[",
      "{\"observer\": ",
      "{\"observer\": {\"velocity\": [0, 0,",
      "{\"image\": {\"width\": 64",
      "null",
      "[]",
      "[{}]",
      "\"text\"",
      "42",
      "true",
      "{} {}",
      "{}garbage",
      "{\"a\":1}",
      "\xef\xbb\xbf{\"x\":1}",
      R"({"observer": []})",
      R"({"observer": "fast"})",
      R"({"observer": {"velocity": "0.9"}})",
      R"({"observer": {"velocity": [0, 0]}})",
      R"({"observer": {"velocity": [0, 0, 0, 0]}})",
      R"({"observer": {"velocity": [null, 0, 0]}})",
      R"({"observer": {"velocity": [true, 0, 0]}})",
      R"({"observer": {"velocity": NaN}})",
      R"({"observer": {"velocity": [NaN, 0, 0]}})",
      R"({"observer": {"velocity": [Infinity, 0, 0]}})",
      R"({"observer": {"velocity": [-Infinity, 0, 0]}})",
      R"({"observer": {"position": [1e999, 0, 0]}})",
      R"({"observer": {"position": [-1e999, 0, 0]}})",
      R"({"observer": {"orientation": [0, 0, 0, 0]}})",
      R"({"observer": {"look_at": [0, 1.6, 2.5], "position": [0, 1.6, 2.5]}})",
      R"({"image": {"width": 1e30}})",
      R"({"image": {"width": 99999999999999999999999}})",
      R"({"image": {"width": -5}})",
      R"({"image": {"width": 64.5}})",
      R"({"image": {"width": 2147483648}})",
      R"({"image": {"width": 100000, "height": 100000}})",
      R"({"image": {"fov_y": 0}})",
      R"({"image": {"fov_y": 180}})",
      R"({"image": {"fov_y": -1e-300}})",
      R"({"image": {"format": "gif"}})",
      R"({"image": {"format": 1}})",
      R"({"render": {"method": "raytrace"}})",
      R"({"render": {"face_size": 1000000000}})",
      R"({"render": {"tessellation": -1}})",
      R"({"render": {"face_size": 3}})",
      R"({"image": {"width": 64}, "image": {"width": 64}})",
      R"({"observer": {"velocity": [0,0,0], "velocity": [0,0,0]}})",
      R"({"scene": {"id": 5}})",
      R"({"scene": {"id": "sha256:../../etc/passwd"}})",
      R"({"scene": {"glb_base64": "!!!"}})",
      R"({"scene": {"glb_base64": ""}})",
      R"({"scene": {"gltf": "not an object"}})",
      R"({"scene": {"gltf": {}}})",
      R"({"scene": {"id": "sha256:00", "gltf": {}}})",
      R"({"scene": []})",
      R"({"unknown": 1})",
      std::string("{\"observer\": {}}\0trailing", 25),
      "{\"\xff\xfe\": 1}",
      "{\"image\": {\"format\": \"png\xc3\"}}",
      deep_array,
      deep_object,
  };
  int tried = 0;
  for (const std::string& b : bodies) {
    SCOPED_TRACE(b.substr(0, 120));
    ++tried;
    EXPECT_TRUE(is_problem(http_request(port(), "POST", "/v1/render", b, kJson), 400, 499));
    EXPECT_TRUE(is_problem(http_request(port(), "POST", "/v1/batches", b, kJson), 400, 499));
    EXPECT_TRUE(is_problem(http_request(port(), "POST", "/v1/scenes", b, kJson), 400, 499));
  }
  std::printf("[ reliability ] %d malformed JSON bodies x 3 routes refused\n", tried);
  expect_healthy(port());
}

TEST_F(ReliabilityInput, WrongContentTypesAndBadMultipartAre4xx) {
  int tried = 0;
  for (const char* type :
       {"text/plain", "application/xml", "image/png", "application/octet-stream",
        "multipart/mixed; boundary=x", "application/x-msgpack", "text/html; charset=utf-8"}) {
    SCOPED_TRACE(type);
    ++tried;
    EXPECT_TRUE(is_problem(
        http_request(port(), "POST", "/v1/render", "{}", {{"Content-Type", type}}), 415, 415));
  }
  std::string type;
  const std::string request_part = R"({"image": {"width": 16, "height": 16}})";
  const std::string gltf = triangle_gltf("b.bin").dump();
  const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> cases = {
      // {what, {content type, body}}
      {"no boundary", {"multipart/form-data", "--x\r\n\r\n--x--\r\n"}},
      {"empty boundary", {"multipart/form-data; boundary=", "--\r\n\r\n----\r\n"}},
      {"boundary too long", {"multipart/form-data; boundary=" + std::string(200, 'b'), "x"}},
      {"empty body", {"multipart/form-data; boundary=x", ""}},
      {"no close delimiter",
       {"multipart/form-data; boundary=x",
        "--x\r\nContent-Disposition: form-data; name=\"request\"\r\n\r\n" + request_part + "\r\n"}},
      {"no content-disposition",
       {"multipart/form-data; boundary=x",
        "--x\r\nContent-Type: text/plain\r\n\r\nhi\r\n--x--\r\n"}},
      {"headers never end",
       {"multipart/form-data; boundary=x",
        "--x\r\nContent-Disposition: form-data; name=\"request\"\r\n"}},
      {"garbage", {"multipart/form-data; boundary=x", std::string(5000, '-')}},
  };
  for (const auto& [what, c] : cases) {
    SCOPED_TRACE(what);
    ++tried;
    EXPECT_TRUE(is_problem(
        http_request(port(), "POST", "/v1/render", c.second, {{"Content-Type", c.first}}), 400,
        499));
  }
  const std::vector<std::pair<std::string, std::vector<FormPart>>> part_cases = {
      {"request is not JSON", {{"request", "", "application/json", "{not json"}}},
      {"request carries a scene",
       {{"request", "", "application/json", R"({"scene": {"id": "sha256:00"}})"},
        {"file", "scene.gltf", "model/gltf+json", gltf},
        {"file", "b.bin", "", triangle_bytes()}}},
      {"two request parts",
       {{"request", "", "application/json", request_part},
        {"request", "", "application/json", request_part}}},
      {"buffer missing",
       {{"request", "", "application/json", request_part},
        {"file", "scene.gltf", "model/gltf+json", gltf}}},
      {"two scene files",
       {{"request", "", "application/json", request_part},
        {"file", "a.gltf", "model/gltf+json", gltf},
        {"file", "c.gltf", "model/gltf+json", gltf},
        {"file", "b.bin", "", triangle_bytes()}}},
      {"only a buffer",
       {{"request", "", "application/json", request_part},
        {"file", "b.bin", "", triangle_bytes()}}},
      {"gltf is not JSON",
       {{"file", "scene.gltf", "model/gltf+json", "{{{{"},
        {"file", "b.bin", "", triangle_bytes()}}},
      {"glb is truncated",
       {{"file", "scene.glb", "model/gltf-binary",
         std::string("glTF\x02\x00\x00\x00\xff\xff\x00\x00", 12)}}},
      {"unknown field part",
       {{"request", "", "application/json", request_part},
        {"extra", "", "text/plain", "x"},
        {"file", "scene.gltf", "model/gltf+json", gltf},
        {"file", "b.bin", "", triangle_bytes()}}},
  };
  for (const auto& [what, parts] : part_cases) {
    SCOPED_TRACE(what);
    ++tried;
    const std::string body = multipart_body(parts, &type);
    EXPECT_TRUE(is_problem(
        http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}}), 400, 499));
  }
  // A body shorter than its Content-Length: the server answers 400 once the client stops.
  {
    const int fd = connect_raw(port());
    ASSERT_GE(fd, 0);
    const std::string req =
        "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: "
        "100\r\n\r\n{\"image\":";
    ASSERT_EQ(::send(fd, req.data(), req.size(), MSG_NOSIGNAL), static_cast<ssize_t>(req.size()));
    ::shutdown(fd, SHUT_WR);
    bool closed = false;
    const std::string got = read_until_close(fd, 60000, &closed);
    ::close(fd);
    EXPECT_TRUE(closed);
    EXPECT_EQ(got.rfind("HTTP/1.1 4", 0), 0u) << got;
    ++tried;
  }
  std::printf("[ reliability ] %d content-type and multipart cases refused\n", tried);
  expect_healthy(port());
}

// A PNG of a few dozen bytes whose header declares width x height.
std::string png_declaring(std::uint32_t width, std::uint32_t height) {
  auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  auto crc32 = [](const std::string& s) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char ch : s) {
      c ^= ch;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc32(type + data));
  };
  std::string ihdr = be32(width) + be32(height) + std::string("\x08\x06\x00\x00\x00", 5);  // RGBA8
  // A zlib stream of a few zero bytes: far too short for the declared size.
  const std::string idat("\x78\x9c\x63\x00\x00\x00\x01\x00\x01", 9);
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", idat) +
         chunk("IEND", "");
}

TEST_F(ReliabilityInput, HugeDeclaredTextureIsRefusedBeforeDecoding) {
  const long rss_before = rss_kib(server_->pid());
  for (const auto& [w, h] : std::vector<std::pair<std::uint32_t, std::uint32_t>>{
           {60000, 60000}, {60000, 1}, {1, 60000}, {2147483647u, 2147483647u}}) {
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    json g = triangle_gltf("b.bin");
    g["images"] = {{{"uri", "huge.png"}}};
    g["textures"] = {{{"source", 0}}};
    g["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    g["meshes"][0]["primitives"][0]["material"] = 0;
    std::string type;
    const std::string png = png_declaring(w, h);
    ASSERT_LT(png.size(), 100u);
    const std::string body = multipart_body(
        {{"request", "", "application/json", R"({"image": {"width": 16, "height": 16}})"},
         {"file", "scene.gltf", "model/gltf+json", g.dump()},
         {"file", "b.bin", "", triangle_bytes()},
         {"file", "huge.png", "image/png", png}},
        &type);
    const auto r = http_request(port(), "POST", "/v1/render", body, {{"Content-Type", type}});
    EXPECT_TRUE(is_problem(r, 413, 422));
    EXPECT_NE(r.body.find("max_texture_dimension"), std::string::npos) << r.body;
    // The same inside a GLB-free inline scene (data: URI).
    g["images"][0]["uri"] = "data:image/png;base64," + base64(png);
    g["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(triangle_bytes());
    const auto r2 =
        http_request(port(), "POST", "/v1/render", json{{"scene", {{"gltf", g}}}}.dump(), kJson);
    EXPECT_TRUE(is_problem(r2, 413, 422));
    EXPECT_NE(r2.body.find("max_texture_dimension"), std::string::npos) << r2.body;
  }
  const long rss_after = rss_kib(server_->pid());
  EXPECT_LT(rss_after - rss_before, 256 * 1024)
      << "RSS grew from " << rss_before << " to " << rss_after << " KiB";
  const json info = json::parse(http_request(port(), "GET", "/v1/info").body);
  EXPECT_TRUE(info["limits"]["scene"].contains("max_texture_dimension"));
  expect_healthy(port());
}

// ---------------------------------------------------------------------------------------------
// Clients that vanish mid-response, and one that sends its body slower than the request timeout.

TEST(ReliabilityClients, DisconnectsMidResponseFreeTheWorker) {
  const std::string data = temp_dir("clients");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1", "--http-threads", "3",
                                                       "--timeout-ms", "1000"}));
  TERRELL_NEED_SERVER(s);
  // Clients that send a heavy render and vanish (reset) before the answer, and some that read
  // a few bytes of the answer and vanish: the one worker must come back every time.
  const json heavy = {{"image", {{"width", 512}, {"height", 512}}},
                      {"observer", {{"velocity", {0, 0, -0.9}}}}};
  const std::string body = heavy.dump();
  const std::string req =
      "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n" + body;
  for (int i = 0; i < 6; ++i) {
    const int fd = connect_raw(s.port());
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::send(fd, req.data(), req.size(), MSG_NOSIGNAL), static_cast<ssize_t>(req.size()));
    if (i % 2 == 1) {
      pollfd p{fd, POLLIN, 0};
      ::poll(&p, 1, 30000);
      char b[16];
      (void)::recv(fd, b, sizeof b, 0);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    linger lg{1, 0};  // RST, not FIN
    ::setsockopt(fd, SOL_SOCKET, SO_LINGER, &lg, sizeof lg);
    ::close(fd);
  }
  // The worker finishes what it had and is free again.
  bool idle = false;
  for (int i = 0; i < 600 && !idle; ++i) {
    idle = metric(s.port(), "terrell_render_workers_busy") == 0.0 &&
           metric(s.port(), "terrell_render_queue_depth") == 0.0;
    if (!idle) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(idle);
  expect_healthy(s.port());
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// civetweb's request timeout bounds each read, not the body. A client that sends its headers
// and then one byte of a 100000-byte body every 200 ms (it would take 5.5 hours) is answered
// 408 once the request timeout has passed since its body began, and the one HTTP thread is
// free again; a body that pauses for less than the timeout is still served.
TEST(ReliabilityClients, SlowBodyIsCutOffAtTheRequestTimeout) {
  const std::string data = temp_dir("slowbody");
  const int timeout_ms = 2000;
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "1", "--http-threads", "1", "--timeout-ms",
                                     std::to_string(timeout_ms)}));
  TERRELL_NEED_SERVER(s);
  const int fd = connect_raw(s.port());
  ASSERT_GE(fd, 0);
  const std::string head =
      "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
      "Content-Length: 100000\r\n\r\n";
  ASSERT_EQ(::send(fd, head.data(), head.size(), MSG_NOSIGNAL), static_cast<ssize_t>(head.size()));
  const auto start = Clock::now();
  std::string got;
  bool closed = false;
  int sent = 0;
  // Trickle until the server says something or closes, for at most 60 s.
  while (got.empty() && !closed && Clock::now() - start < std::chrono::seconds(60)) {
    if (::send(fd, " ", 1, MSG_NOSIGNAL) == 1) ++sent;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 200) > 0) got = read_until_close(fd, 10000, &closed);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("[ slow body ] answered after %.2f s and %d trickled bytes\n", seconds, sent);
  ASSERT_FALSE(got.empty() && !closed) << "the server was still reading the body after 60 s";
  EXPECT_GE(seconds, 0.9 * timeout_ms / 1000.0);  // not cut before the timeout
  EXPECT_LE(seconds, timeout_ms / 1000.0 + 5.0);  // but soon after it (slack for sanitizers)
  const HttpResult r = parse_response(got);
  EXPECT_TRUE(is_problem(r, 408, 408)) << got;
  EXPECT_EQ(json::parse(r.body, nullptr, false).value("type", ""), "/problems/request-timeout");
  EXPECT_TRUE(closed);  // the server closed the connection: its handler returned
  // The only HTTP thread serves the next requests, while the slow client's socket is still open.
  expect_healthy(s.port());
  ::close(fd);
  // A body sent in two halves 500 ms apart, well within the timeout, is served.
  const json small = {{"image", {{"width", 32}, {"height", 32}}}};
  const std::string body = small.dump();
  const std::string req =
      "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n" + body;
  const std::size_t half = req.size() - body.size() / 2;
  const int fd2 = connect_raw(s.port());
  ASSERT_GE(fd2, 0);
  ASSERT_EQ(::send(fd2, req.data(), half, MSG_NOSIGNAL), static_cast<ssize_t>(half));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_EQ(::send(fd2, req.data() + half, req.size() - half, MSG_NOSIGNAL),
            static_cast<ssize_t>(req.size() - half));
  bool closed2 = false;
  const HttpResult ok = parse_response(read_until_close(fd2, 30000, &closed2));
  ::close(fd2);
  EXPECT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(ok.header("content-type"), "image/png");
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// ---------------------------------------------------------------------------------------------
// Faults.

// A fatal signal (here SIGSEGV raised on purpose) leaves a backtrace on stderr and still ends
// the process by that signal (shell status 128 + 11), so supervisors and core dumps see it.
TEST(ReliabilityFaults, FatalSignalWritesABacktraceAndKeepsTheSignal) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under AddressSanitizer the service leaves SIGSEGV to ASan's own report";
#endif
  const std::string cmd =
      std::string("'") + terrell_binary() + "' crash-report-test 2>&1; echo \"status=$?\"";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  ::pclose(p);
  EXPECT_NE(out.find("terrell: fatal signal 11; backtrace:"), std::string::npos) << out;
  EXPECT_NE(out.find("terrell("), std::string::npos) << "no frame of the program itself: " << out;
  EXPECT_NE(out.find("status=139"), std::string::npos) << out;
}

TEST(ReliabilityFaults, NoGlContextStartsNotReadyAndAnswers503) {
  const std::string data = temp_dir("nogl");
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--backend", "egl", "--egl-device", "99", "--workers", "1"}),
                  60000,
                  /*require_ready=*/false);
  ASSERT_TRUE(s.ok()) << "the service did not start listening:\n" << s.log();
  EXPECT_EQ(http_request(s.port(), "GET", "/healthz").status, 200);
  HttpResult ready;
  for (int i = 0; i < 100; ++i) {  // the workers may still be trying
    ready = http_request(s.port(), "GET", "/readyz");
    if (ready.status == 503) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(ready.status, 503) << ready.body;
  EXPECT_FALSE(ready.body.empty());
  const auto t0 = Clock::now();
  const auto r = http_request(s.port(), "POST", "/v1/render", "{}", kJson, 20000);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 5.0)
      << "a render without a context hung";
  EXPECT_TRUE(is_problem(r, 503, 503));
  EXPECT_FALSE(r.header("retry-after").empty());
  const json info = json::parse(http_request(s.port(), "GET", "/v1/info").body, nullptr, false);
  ASSERT_TRUE(info.is_object());
  EXPECT_EQ(info["ready"], false);
  EXPECT_FALSE(info.value("not_ready_reason", std::string()).empty());
  std::printf("[ reliability ] --egl-device 99: /readyz %d: %s\n", ready.status,
              ready.body.c_str());
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

TEST(ReliabilityFaults, UnusableDataDirDisablesBatchesOnly) {
  const std::string dir = temp_dir("datafile");
  const std::string file = dir + "/not-a-folder";
  { std::ofstream(file) << "x"; }
  ServerProcess s(terrell_binary(), server_args(file, {"--workers", "1"}));
  TERRELL_NEED_SERVER(s);
  const json batch = {{"image", {{"width", 16}, {"height", 16}}},
                      {"frames", {{{"observer", {{"velocity", {0, 0, 0}}}}}}}};
  const auto r = http_request(s.port(), "POST", "/v1/batches", batch.dump(), kJson);
  EXPECT_TRUE(is_problem(r, 503, 503));
  EXPECT_NE(r.body.find("batch"), std::string::npos) << r.body;
  const json info = json::parse(http_request(s.port(), "GET", "/v1/info").body);
  EXPECT_NE(info["batches"].get<std::string>().find("disabled"), std::string::npos) << info.dump();
  expect_healthy(s.port());
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

std::vector<std::pair<std::string, std::string>> tar_files(const std::string& tar) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t at = 0;
  while (at + 512 <= tar.size()) {
    const std::string name(tar.c_str() + at);
    if (name.empty()) break;
    const std::size_t size = std::stoul(std::string(tar.c_str() + at + 124, 11), nullptr, 8);
    out.emplace_back(name, tar.substr(at + 512, size));
    at += 512 + (size + 511) / 512 * 512;
  }
  return out;
}

TEST(ReliabilityFaults, SigkillMidBatchThenRestartGivesEveryFrameExactlyOnce) {
  const std::string data = temp_dir("sigkill");
  constexpr int kFrames = 30;
  const json batch = {
      {"image", {{"width", 160}, {"height", 160}}},
      {"path",
       {{"frames", kFrames},
        {"keyframes",
         {{{"position", {0, 1.6, 2.5}}, {"orientation", {0, 0, 0, 1}}, {"velocity", {0, 0, 0}}},
          {{"position", {0, 1.6, -8}},
           {"look_at", {0, 1.6, -20}},
           {"velocity", {0, 0, -0.95}}}}}}}};
  std::string id;
  int done_at_kill = 0;
  {
    ServerProcess first(terrell_binary(), server_args(data, {"--workers", "1"}));
    TERRELL_NEED_SERVER(first);
    const auto created = http_request(first.port(), "POST", "/v1/batches", batch.dump(), kJson);
    ASSERT_EQ(created.status, 202) << created.body;
    id = json::parse(created.body)["id"];
    for (int i = 0; i < 1200; ++i) {
      const json j = json::parse(http_request(first.port(), "GET", "/v1/batches/" + id).body);
      done_at_kill = j["frames_done"].get<int>();
      if (done_at_kill >= 4) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    first.kill_now();  // no drain, mid-frame
  }
  ServerProcess second(terrell_binary(), server_args(data, {"--workers", "1"}));
  ASSERT_TRUE(second.ok()) << second.log();
  json st;
  for (int i = 0; i < 6000; ++i) {
    st = json::parse(http_request(second.port(), "GET", "/v1/batches/" + id).body, nullptr, false);
    if (!st.is_object() || st["state"] == "done" || st["state"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(st.is_object());
  ASSERT_EQ(st["state"], "done") << st.dump();
  EXPECT_EQ(st["frames_done"], kFrames);
  const auto tar = http_request(second.port(), "GET", "/v1/batches/" + id + "/archive");
  ASSERT_EQ(tar.status, 200);
  std::multiset<std::string> frames;
  for (const auto& [name, bytes] : tar_files(tar.body)) {
    if (name.rfind("frame_", 0) != 0) continue;
    frames.insert(name);
    auto img = image::decode8(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    EXPECT_TRUE(img) << name << " is not a whole PNG";
    if (img) {
      EXPECT_EQ(img->width, 160) << name;
    }
  }
  EXPECT_EQ(frames.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(std::set<std::string>(frames.begin(), frames.end()).size(), frames.size())
      << "a frame appears twice";
  // No temporary file is left in the data folder.
  int stray = 0;
  for (const auto& e : fs::recursive_directory_iterator(data)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp") != std::string::npos || n.find(".part") != std::string::npos) ++stray;
  }
  EXPECT_EQ(stray, 0);
  std::printf(
      "[ reliability ] SIGKILL after %d of %d frames; after restart %zu frames, each once\n",
      done_at_kill, kFrames, frames.size());
  EXPECT_EQ(second.terminate(), 0) << second.log();
}

// ---------------------------------------------------------------------------------------------
// Load.

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

TEST(ReliabilityLoad, ThirtyTwoClientsMixingValidAndInvalidRequests) {
  const std::string data = temp_dir("load");
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "2", "--queue", "4", "--http-threads", "48"}));
  TERRELL_NEED_SERVER(s);
  const int seconds = env_int("TERRELL_LOAD_SECONDS", 15);
  // References for the valid frames, rendered one at a time before the load.
  const std::vector<json> valid = {
      {{"image", {{"width", 64}, {"height", 64}}}, {"observer", {{"velocity", {0, 0, -0.9}}}}},
      {{"image", {{"width", 96}, {"height", 48}}}, {"observer", {{"velocity", {0.5, 0, 0}}}}},
      {{"image", {{"width", 32}, {"height", 32}}}, {"render", {{"method", "plain"}}}},
  };
  std::vector<image::Image8> refs;
  for (const json& v : valid) {
    const auto r = http_request(s.port(), "POST", "/v1/render", v.dump(), kJson);
    ASSERT_EQ(r.status, 200) << r.body;
    auto img = image::decode8(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
    ASSERT_TRUE(img);
    refs.push_back(*img);
  }
  struct Invalid {
    std::string method, path, body, type;
    int status;
  };
  const std::vector<Invalid> invalid = {
      {"POST", "/v1/render", "{\"observer\": ", "application/json", 400},
      {"POST", "/v1/render", R"({"observer": {"velocity": [0, 0, 1.5]}})", "application/json", 422},
      {"POST", "/v1/render", R"({"image": {"width": "wide"}})", "application/json", 400},
      {"POST", "/v1/render", "{}", "text/plain", 415},
      {"GET", "/v1/nowhere", "", "", 404},
      {"GET", "/v1/render", "", "", 405},
      {"POST", "/v1/render",
       R"({"scene": {"gltf": {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "/etc/passwd"}]}}})",
       "application/json", 422},
  };
  std::atomic<long> total{0}, frames_ok{0}, overloaded{0}, refused_ok{0}, bad{0};
  std::mutex log_mutex;
  std::vector<std::string> problems;
  const auto stop_at = Clock::now() + std::chrono::seconds(seconds);
  std::vector<std::thread> clients;
  for (int c = 0; c < 32; ++c) {
    clients.emplace_back([&, c] {
      unsigned k = static_cast<unsigned>(c) * 7919u;
      while (Clock::now() < stop_at) {
        ++k;
        ++total;
        std::string fail;
        if (k % 3 != 0) {  // two in three valid
          const std::size_t v = k % valid.size();
          const auto r =
              http_request(s.port(), "POST", "/v1/render", valid[v].dump(), kJson, 60000);
          if (r.status == 200) {
            auto img = image::decode8(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
            if (!img || r.header("content-type") != "image/png") {
              fail = "a 200 that is not a PNG";
            } else {
              const image::Comparison cmp = image::compare(*img, refs[v], 2);
              if (!cmp.same_size || cmp.max_abs_diff > 2)
                fail = "a frame differs from its reference";
            }
            if (fail.empty()) ++frames_ok;
          } else if (r.status == 503) {
            if (r.header("retry-after").empty() || !is_problem(r, 503, 503))
              fail = "503 without Retry-After/problem";
            ++overloaded;
          } else {
            fail = "status " + std::to_string(r.status) + ": " + r.body.substr(0, 200);
          }
        } else {
          const Invalid& inv = invalid[k % invalid.size()];
          std::map<std::string, std::string> h;
          if (!inv.type.empty()) h["Content-Type"] = inv.type;
          const auto r = http_request(s.port(), inv.method, inv.path, inv.body, h, 60000);
          if (r.status == inv.status && is_problem(r, inv.status, inv.status)) {
            ++refused_ok;
          } else {
            fail = inv.method + " " + inv.path + " -> " + std::to_string(r.status) + " (want " +
                   std::to_string(inv.status) + "): " + r.body.substr(0, 200);
          }
        }
        if (!fail.empty()) {
          ++bad;
          std::lock_guard<std::mutex> lock(log_mutex);
          if (problems.size() < 10) problems.push_back(fail);
        }
      }
    });
  }
  for (auto& t : clients) t.join();
  for (const auto& p : problems) ADD_FAILURE() << p;
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(frames_ok.load(), 10);
  EXPECT_GT(overloaded.load(), 0) << "32 clients on a queue of 4 never overloaded it";
  std::printf(
      "[ reliability ] 32 clients, %d s: %ld requests, %ld correct frames, %ld refused as "
      "expected, "
      "%ld overloaded (503 + Retry-After), %ld bad\n",
      seconds, total.load(), frames_ok.load(), refused_ok.load(), overloaded.load(), bad.load());
  expect_healthy(s.port());
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

TEST(ReliabilityLoad, SoakKeepsRssAndGlObjectsFlat) {
  const int renders = env_int("TERRELL_SOAK_RENDERS", 200);
  const std::string data = temp_dir("soak");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "2"}));
  TERRELL_NEED_SERVER(s);
  // Mixed scenes and sizes: the box room, an inline triangle, and (when the corpus is there) a
  // GLB and a textured glTF sent as multipart.
  std::vector<std::pair<std::string, std::map<std::string, std::string>>>
      requests;  // body, headers
  const std::vector<std::pair<int, int>> sizes = {{32, 32}, {64, 48}, {128, 128}, {200, 120}};
  const json tri =
      triangle_gltf("data:application/octet-stream;base64," + base64(triangle_bytes()));
  std::vector<std::string> glb_b64;
  if (scenes_dir()) {
    const std::string p =
        *scenes_dir() + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb";
    if (fs::exists(p)) glb_b64.push_back(base64(read_text(p)));
  }
  std::vector<std::pair<std::string, std::string>> textured;  // BoxTextured files
  if (scenes_dir() && fs::exists(*scenes_dir() + "/BoxTextured")) {
    for (const auto& e : fs::directory_iterator(*scenes_dir() + "/BoxTextured")) {
      const std::string n = e.path().filename().string();
      if (n.find(".gltf") != std::string::npos || n.find(".bin") != std::string::npos ||
          n.find(".png") != std::string::npos) {
        textured.emplace_back(n, read_text(e.path().string()));
      }
    }
  }
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const auto [w, h] = sizes[i];
    const json img = {{"width", w}, {"height", h}};
    const json obs = {{"velocity", {0, 0, -0.3 * static_cast<double>(i)}}};
    requests.push_back({json{{"image", img}, {"observer", obs}}.dump(), kJson});
    requests.push_back(
        {json{{"image", img}, {"observer", obs}, {"scene", {{"gltf", tri}}}}.dump(), kJson});
    for (const auto& g : glb_b64)
      requests.push_back(
          {json{{"image", img}, {"observer", obs}, {"scene", {{"glb_base64", g}}}}.dump(), kJson});
    if (!textured.empty()) {
      std::vector<FormPart> parts = {
          {"request", "", "application/json", json{{"image", img}, {"observer", obs}}.dump()}};
      for (const auto& [n, b] : textured) parts.push_back({"file", n, "", b});
      std::string type;
      const std::string body = multipart_body(parts, &type);
      requests.push_back({body, {{"Content-Type", type}}});
    }
  }
  const int warmup = std::max(40, renders / 10);
  std::atomic<int> next{0}, failures{0};
  long rss_warm = 0;
  double gl_warm = 0;
  // Render i: request kind i mod kinds; a failure is reported (the first five).
  auto render = [&](int i) {
    const auto& [body, headers] = requests[static_cast<std::size_t>(i) % requests.size()];
    const auto r = http_request(s.port(), "POST", "/v1/render", body, headers, 120000);
    if (r.status != 200 && failures++ < 5)
      ADD_FAILURE() << "render " << i << ": " << r.status << " " << r.body.substr(0, 300);
  };
  auto run = [&](int until) {
    std::vector<std::thread> t;
    for (int c = 0; c < 2; ++c) {
      t.emplace_back([&] {
        for (int i = next++; i < until; i = next++) render(i);
      });
    }
    for (auto& th : t) th.join();
    next = until;
  };
  // Warm-up: first every kind on both workers at once, twice (the service's peak working set:
  // two renders of the heaviest scene at a time), then the mix.
  for (int round = 0; round < 2; ++round) {
    for (int k = 0; k < static_cast<int>(requests.size()); ++k) {
      std::thread other([&, k] { render(k); });
      render(k);
      other.join();
    }
  }
  run(warmup);
  rss_warm = rss_kib(s.pid());
  gl_warm = metric(s.port(), "terrell_gl_objects");
  const auto t0 = Clock::now();
  // RSS after each twentieth of the renders. Growth is judged on the trend, the median of the
  // last five samples against the median of the first five, so that one sample's luck does not
  // decide it; a leak of any size per render shows in it in full. (Before the llvmpipe fence
  // quirk, DriverQuirks::fence_every_triangles, samples wandered 650-765 MiB with the scenes
  // llvmpipe kept binned; docs/design/memory.md.)
  constexpr int kSamples = 20;
  std::vector<long> samples;
  std::string curve;
  for (int k = 1; k <= kSamples; ++k) {
    run(warmup + renders * k / kSamples);
    samples.push_back(rss_kib(s.pid()));
    curve += " " + std::to_string(samples.back() / 1024);
  }
  auto median = [](std::vector<long> v) {
    std::sort(v.begin(), v.end());
    return static_cast<double>(v[v.size() / 2]);
  };
  const double first = median({samples.begin(), samples.begin() + 5});
  const double last = median({samples.end() - 5, samples.end()});
  const double trend = 100.0 * (last - first) / first;
  std::printf(
      "[ reliability ] soak RSS (MiB) at each twentieth:%s; median of the last 5 vs the "
      "first 5: %+.2f %%\n",
      curve.c_str(), trend);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  const long rss_end = rss_kib(s.pid());
  const double gl_end = metric(s.port(), "terrell_gl_objects");
  const double growth =
      100.0 * static_cast<double>(rss_end - rss_warm) / static_cast<double>(rss_warm);
  std::printf(
      "[ reliability ] soak: %d warm-up + %d renders (%zu kinds) in %.1f s; RSS %ld -> %ld KiB "
      "(%+.2f %%); "
      "GL objects %.0f -> %.0f\n",
      warmup, renders, requests.size(), secs, rss_warm, rss_end, growth, gl_warm, gl_end);
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(rss_warm, 0);
  // TERRELL_SOAK_RSS_CHECK=1 enforces the goal of < 5 % on the trend (the end-point growth
  // from the one sample after warm-up is printed above, not judged: it carries that sample's
  // swing).
  if (env_int("TERRELL_SOAK_RSS_CHECK", 0) == 1) {
    EXPECT_LT(trend, 5.0) << "RSS grew by more than 5 % after warm-up (medians of 5 samples)";
  }
  EXPECT_GE(gl_warm, 0.0) << "terrell_gl_objects missing from /metrics";
  EXPECT_LE(gl_end, gl_warm) << "GL objects leak";
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

}  // namespace
}  // namespace terrell::testing
