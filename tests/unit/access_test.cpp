// Terrell service: bearer tokens and who sees what. The tokens file's forms, the header's
// parsing and the constant-time lookup; then App with tokens on: every route of the OpenAPI
// file but the health checks answers 401 without a token (the list comes from the file, so a
// new route cannot be left open unseen), and one token cannot see another's scene or batch.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "api/openapi.h"
#include "service/access_policy.h"
#include "service/app.h"
#include "service/bearer_tokens.h"
#include "service/hex.h"
#include "tests/support/test_support.h"
#include "tests/support/triangle_scene.h"
#include "tests/unit/service_fakes.h"

namespace terrell::service {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kAlice = "alice-token-0123456789";
constexpr const char* kBob = "bob-token-abcdefghijkl";
constexpr const char* kScraper = "scraper-token-0123456789";

std::string hex_sha256(const std::string& text) {
  const TokenDigest d = sha256_of(text);
  return to_hex(d.data(), d.size());
}

fs::path write_tokens(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(terrell::testing::output_dir()) / "access";
  fs::create_directories(dir);
  const fs::path file = dir / name;
  std::ofstream(file) << text;
  return file;
}

TEST(BearerTokens, ATokenAndItsSha256AreTheSamePrincipal) {
  auto plain = parse_tokens(std::string(kAlice) + "\n");
  auto hashed = parse_tokens("sha256:" + hex_sha256(kAlice) + "\n");
  ASSERT_TRUE(plain) << plain.error().message;
  ASSERT_TRUE(hashed) << hashed.error().message;
  BearerTokens a(*plain), b(*hashed);
  ASSERT_TRUE(a.principal(kAlice).has_value());
  EXPECT_EQ(a.principal(kAlice), b.principal(kAlice));
  // The principal is the digest's first 8 bytes in hex, not the token.
  EXPECT_EQ(*a.principal(kAlice), "token:" + hex_sha256(kAlice).substr(0, 16));
  EXPECT_EQ(a.principal(kAlice)->find(kAlice), std::string::npos);
  // Upper-case hex is the same digest.
  std::string upper = hex_sha256(kAlice);
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  auto up = parse_tokens("sha256:" + upper);
  ASSERT_TRUE(up);
  EXPECT_EQ(BearerTokens(*up).principal(kAlice), a.principal(kAlice));
}

TEST(BearerTokens, CommentsBlankLinesAndSpacesAreSkipped) {
  auto t = parse_tokens("# operators' tokens\n\n   " + std::string(kAlice) + "  \r\n\t" + kBob);
  ASSERT_TRUE(t) << t.error().message;
  BearerTokens set(*t);
  EXPECT_EQ(set.size(), 2u);
  EXPECT_TRUE(set.principal(kAlice));
  EXPECT_TRUE(set.principal(kBob));
  EXPECT_NE(set.principal(kAlice), set.principal(kBob));
  EXPECT_FALSE(set.principal("alice-token-012345678"));  // one character short
  EXPECT_FALSE(set.principal(std::string(kAlice) + "0"));
  EXPECT_FALSE(set.principal(""));
}

TEST(BearerTokens, BadFilesAreRefusedNamingTheLineNotTheSecret) {
  const std::string secret_but_short = "short-secret";
  auto shortish = parse_tokens("# c\n" + secret_but_short);
  ASSERT_FALSE(shortish);
  EXPECT_NE(shortish.error().message.find("line 2"), std::string::npos);
  EXPECT_NE(shortish.error().message.find("at least 16"), std::string::npos);
  EXPECT_EQ(shortish.error().message.find(secret_but_short), std::string::npos);
  auto spaced = parse_tokens("two words-in-one-token-line");
  ASSERT_FALSE(spaced);
  EXPECT_NE(spaced.error().message.find("line 1"), std::string::npos);
  EXPECT_FALSE(parse_tokens("sha256:abc"));
  EXPECT_FALSE(parse_tokens("sha256:" + std::string(64, 'g')));
  auto empty = parse_tokens("# nothing here\n\n");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("no token"), std::string::npos);
  EXPECT_FALSE(parse_tokens(""));
}

TEST(BearerTokens, TheAuthorizationHeaderIsBearerAndAToken) {
  EXPECT_EQ(bearer_token("Bearer abc.DEF-123_~+/=="), "abc.DEF-123_~+/==");
  EXPECT_EQ(bearer_token("bearer   tok"), "tok");
  EXPECT_EQ(bearer_token("BEARER tok "), "tok");
  EXPECT_FALSE(bearer_token("Basic YWxhZGRpbjpvcGVuc2VzYW1l"));
  EXPECT_FALSE(bearer_token("Bearer"));
  EXPECT_FALSE(bearer_token("Bearer "));
  EXPECT_FALSE(bearer_token("Bearertok"));
  EXPECT_FALSE(bearer_token("Bearer two tokens"));
  EXPECT_FALSE(bearer_token("Bearer =abc"));
  EXPECT_FALSE(bearer_token(""));
}

TEST(BearerTokens, ReloadSwapsTheSetAndABadFileKeepsIt) {
  const fs::path file = write_tokens("reload", std::string(kAlice) + "\n");
  auto tokens = BearerTokens::load(file);
  ASSERT_TRUE(tokens) << tokens.error().message;
  EXPECT_TRUE((*tokens)->principal(kAlice));
  std::ofstream(file) << kBob << "\n";
  ASSERT_TRUE((*tokens)->reload());
  EXPECT_FALSE((*tokens)->principal(kAlice));
  EXPECT_TRUE((*tokens)->principal(kBob));
  std::ofstream(file) << "# emptied by mistake\n";
  auto st = (*tokens)->reload();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("no token"), std::string::npos);
  EXPECT_TRUE((*tokens)->principal(kBob));  // kept
  fs::remove(file);
  EXPECT_FALSE((*tokens)->reload());
  EXPECT_TRUE((*tokens)->principal(kBob));
  EXPECT_FALSE(BearerTokens::load(file));
  EXPECT_FALSE(BearerTokens::load("/proc/self/status"));  // not a file of data
}

TEST(BearerTokens, LookupsRaceWithReloads) {
  const fs::path file = write_tokens("race", std::string(kAlice) + "\n" + kBob + "\n");
  auto tokens = BearerTokens::load(file);
  ASSERT_TRUE(tokens);
  std::atomic<bool> stop{false};
  std::atomic<int> misses{0};
  std::thread reader([&] {
    while (!stop) {
      if (!(*tokens)->principal(kAlice)) ++misses;
    }
  });
  for (int i = 0; i < 200; ++i) ASSERT_TRUE((*tokens)->reload());
  stop = true;
  reader.join();
  EXPECT_EQ(misses.load(), 0);
}

TEST(AccessPolicy, HealthIsOpenMetricsHasItsOwnTokens) {
  BearerTokens api(*parse_tokens(kAlice));
  BearerTokens scrape(*parse_tokens(kScraper));
  const std::string alice = std::string("Bearer ") + kAlice;
  const std::string scraper = std::string("Bearer ") + kScraper;
  const AccessPolicy both{&api, &scrape};
  EXPECT_TRUE(authenticate(both, "/healthz", ""));
  EXPECT_TRUE(authenticate(both, "/readyz", ""));
  EXPECT_EQ(authenticate(both, "/healthz", "").value().principal, "");
  EXPECT_FALSE(authenticate(both, "/v1/info", ""));
  EXPECT_TRUE(authenticate(both, "/v1/info", alice));
  EXPECT_FALSE(authenticate(both, "/v1/info", scraper));  // a scraper's token cannot render
  EXPECT_FALSE(authenticate(both, "/metrics", alice));
  EXPECT_TRUE(authenticate(both, "/metrics", scraper));
  // The router's spellings of /metrics are /metrics here too.
  EXPECT_FALSE(authenticate(both, "//metrics/", alice));
  EXPECT_TRUE(authenticate(both, "//metrics/", scraper));
  EXPECT_FALSE(authenticate(both, "/healthz/../v1/info", ""));
  const AccessPolicy api_only{&api, nullptr};
  EXPECT_TRUE(authenticate(api_only, "/metrics", ""));
  EXPECT_TRUE(authenticate(api_only, "metrics//", ""));
  const AccessPolicy metrics_only{nullptr, &scrape};
  EXPECT_FALSE(authenticate(metrics_only, "/metrics/", ""));
  EXPECT_FALSE(authenticate(metrics_only, "///metrics", ""));
  EXPECT_TRUE(authenticate(metrics_only, "/v1/render", ""));
  const AccessPolicy open{};
  EXPECT_TRUE(authenticate(open, "/v1/render", "Bearer whatever-is-sent-here"));
  const auto refused = authenticate(both, "/v1/info", "Bearer not-a-known-token-at-all");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::unauthorized);
  EXPECT_EQ(refused.error().message.find("not-a-known"), std::string::npos);
  EXPECT_EQ(www_authenticate(false), "Bearer realm=\"terrell\"");
  EXPECT_EQ(www_authenticate(true), "Bearer realm=\"terrell\", error=\"invalid_token\"");
}

// App with API and metrics tokens, a real scene store and a real batch manager.
class AuthAppTest : public ::testing::Test {
 protected:
  AuthAppTest() {
    const fs::path dir = fs::path(terrell::testing::output_dir()) / "access" / "data";
    std::error_code ec;
    fs::remove_all(dir, ec);
    batches = std::make_unique<BatchManager>(dir.string(), renderer, scenes);
    EXPECT_TRUE(batches->start());
    app = std::make_unique<App>(config, renderer, readiness, scenes, batches.get(), metrics, "",
                                nullptr, AccessPolicy{&api_tokens, &metrics_tokens});
  }
  ~AuthAppTest() override { batches->stop(); }

  HttpResponse call(const std::string& method, const std::string& path, const char* token,
                    const std::string& body = {}) {
    HttpRequest r;
    r.method = method;
    r.path = path;
    r.body = body;
    r.headers["content-type"] = "application/json";
    if (token != nullptr) r.headers["authorization"] = std::string("Bearer ") + token;
    return app->handle(r);
  }
  std::string upload(const char* token) {
    const std::string glb = terrell::testing::triangle_glb();
    const std::vector<std::uint8_t> bytes(glb.begin(), glb.end());
    const std::string body = json{{"glb_base64", api::encode_base64(bytes)}}.dump();
    const HttpResponse r = call("POST", "/v1/scenes", token, body);
    EXPECT_TRUE(r.status == 201 || r.status == 200) << r.body;
    return json::parse(r.body).value("id", "");
  }
  std::string batch(const char* token) {
    const HttpResponse r = call("POST", "/v1/batches", token, R"({"frames": [{}, {}]})");
    EXPECT_EQ(r.status, 202) << r.body;
    const std::string id = json::parse(r.body).value("id", "");
    const auto end = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < end &&
           json::parse(call("GET", "/v1/batches/" + id, token).body).value("state", "") != "done") {
      std::this_thread::sleep_for(5ms);
    }
    return id;
  }

  BearerTokens api_tokens{*parse_tokens(std::string(kAlice) + "\n" + kBob)};
  BearerTokens metrics_tokens{*parse_tokens(kScraper)};
  ServiceConfig config;
  FakeRenderer renderer;
  FakeReadiness readiness;
  SceneStore scenes{64u << 20, {}};
  Metrics metrics;
  std::unique_ptr<BatchManager> batches;
  std::unique_ptr<App> app;
};

// Every (method, path) of the OpenAPI file, with its parameters filled in: the lines
// "  /path:" under "paths:" and their "    get:" (post, put, patch, delete) lines.
std::vector<std::pair<std::string, std::string>> documented_operations() {
  std::vector<std::pair<std::string, std::string>> ops;
  std::istringstream in(api::openapi_yaml());
  std::string line, path;
  bool in_paths = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != ' ' && line[0] != '#') in_paths = line == "paths:";
    if (!in_paths) continue;
    if (line.rfind("  /", 0) == 0 && line.back() == ':') {
      path.clear();
      // Parameters: a frame number is 0, any other id a batch-shaped one.
      for (std::size_t i = 2; i + 1 < line.size(); ++i) {
        if (line[i] != '{') {
          path += line[i];
          continue;
        }
        const std::size_t end = line.find('}', i);
        path += line.substr(i, end - i + 1) == "{n}" ? "0" : "b-0123";
        i = end;
      }
      continue;
    }
    for (const char* m : {"get", "post", "put", "patch", "delete"}) {
      if (!path.empty() && line == std::string("    ") + m + ":") {
        std::string method = m;
        for (char& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        ops.emplace_back(method, path);
      }
    }
  }
  return ops;
}

TEST_F(AuthAppTest, EveryRouteButHealthNeedsAToken) {
  const auto ops = documented_operations();
  ASSERT_GE(ops.size(), 14u) << "the OpenAPI file's operations were not found";
  std::set<std::string> open_seen;
  for (const auto& [method, path] : ops) {
    // Health checks and the viewer's page (static files, the same for everyone) are open.
    const bool health = path == "/healthz" || path == "/readyz" || path == "/" ||
                        path == "/viewer" || path.rfind("/viewer/", 0) == 0;
    const bool metrics_route = path == "/metrics";
    for (const char* token : {static_cast<const char*>(nullptr), "wrong-token-0123456789"}) {
      for (const std::string& m : {method, std::string("HEAD"), std::string("OPTIONS")}) {
        if (m == "HEAD" && method != "GET") continue;
        const HttpResponse r = call(m, path, token, "{}");
        if (health) {
          EXPECT_NE(r.status, 401) << m << " " << path;
          open_seen.insert(path);
          continue;
        }
        ASSERT_EQ(r.status, 401) << m << " " << path << ": " << r.body;
        EXPECT_EQ(r.header("Content-Type"), "application/problem+json");
        EXPECT_EQ(r.header("WWW-Authenticate"), www_authenticate(token != nullptr));
        EXPECT_EQ(json::parse(r.body)["status"], 401);
      }
    }
    // The right token passes (whatever the route then says), and only for its routes.
    const HttpResponse ok = call(method, path, metrics_route ? kScraper : kAlice, "{}");
    EXPECT_NE(ok.status, 401) << method << " " << path << ": " << ok.body;
    if (!health) {
      EXPECT_EQ(call(method, path, metrics_route ? kAlice : kScraper, "{}").status, 401)
          << method << " " << path;
    }
  }
  EXPECT_EQ(open_seen,
            (std::set<std::string>{"/healthz", "/readyz", "/", "/viewer", "/viewer/b-0123"}));
  // Paths and methods that are not in the file say nothing about what exists.
  EXPECT_EQ(call("GET", "/v2/nothing", nullptr).status, 401);
  EXPECT_EQ(call("TRACE", "/v1/render", nullptr).status, 401);
  // Another scheme's credentials are no bearer token: no error code (RFC 6750 section 3.1).
  HttpRequest basic;
  basic.method = "GET";
  basic.path = "/v1/info";
  basic.headers["authorization"] = "Basic YWxhZGRpbjpvcGVuc2VzYW1l";
  EXPECT_EQ(app->handle(basic).header("WWW-Authenticate"), www_authenticate(false));
  EXPECT_EQ(renderer.calls, 1);  // only the authenticated render reached the renderer
}

TEST_F(AuthAppTest, OneTokenCannotSeeAnothersScene) {
  const std::string id = upload(kAlice);
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(call("GET", "/v1/scenes/" + id, kAlice).status, 200);
  const HttpResponse bob_get = call("GET", "/v1/scenes/" + id, kBob);
  EXPECT_EQ(bob_get.status, 404);
  // Word for word what an id nobody uploaded gets.
  const std::string other = "sha256:" + std::string(64, '0');
  const auto detail = [](const HttpResponse& r, const std::string& id_text) {
    std::string d = json::parse(r.body)["detail"];
    return d.replace(d.find(id_text), id_text.size(), "ID");
  };
  EXPECT_EQ(detail(bob_get, id), detail(call("GET", "/v1/scenes/" + other, kBob), other));
  const std::string by_id = json{{"scene", {{"id", id}}}}.dump();
  EXPECT_EQ(call("POST", "/v1/render", kBob, by_id).status, 404);
  EXPECT_EQ(call("POST", "/v1/batches", kBob,
                 json{{"scene", {{"id", id}}}, {"frames", {json::object()}}}.dump())
                .status,
            404);
  EXPECT_EQ(call("DELETE", "/v1/scenes/" + id, kBob).status, 404);
  EXPECT_EQ(call("POST", "/v1/render", kAlice, by_id).status, 200);
  // Bob uploads the same bytes: his own (201, created for him), sharing the one copy.
  EXPECT_EQ(upload(kBob), id);
  EXPECT_EQ(scenes.count(), 1u);
  EXPECT_EQ(call("DELETE", "/v1/scenes/" + id, kBob).status, 204);
  EXPECT_EQ(call("GET", "/v1/scenes/" + id, kBob).status, 404);
  EXPECT_EQ(call("GET", "/v1/scenes/" + id, kAlice).status, 200);  // still Alice's
  EXPECT_EQ(call("DELETE", "/v1/scenes/" + id, kAlice).status, 204);
  EXPECT_EQ(scenes.count(), 0u);
}

TEST_F(AuthAppTest, OneTokenCannotSeeAnothersBatch) {
  const std::string id = batch(kAlice);
  ASSERT_FALSE(id.empty());
  const std::string base = "/v1/batches/" + id;
  EXPECT_EQ(call("GET", base, kAlice).status, 200);
  EXPECT_EQ(call("GET", base + "/frames/1", kAlice).status, 200);
  const HttpResponse bob = call("GET", base, kBob);
  EXPECT_EQ(bob.status, 404);
  EXPECT_EQ(json::parse(bob.body)["detail"], "no batch '" + id + "'");
  EXPECT_EQ(call("GET", base + "/frames/0", kBob).status, 404);
  EXPECT_EQ(call("GET", base + "/archive", kBob).status, 404);
  EXPECT_EQ(call("DELETE", base, kBob).status, 404);
  EXPECT_EQ(call("GET", base + "/archive", kAlice).status, 200);  // Bob's DELETE did nothing
  // The owner is kept on disk: a manager started anew on the folder still knows it.
  batches->stop();
  const fs::path dir = fs::path(terrell::testing::output_dir()) / "access" / "data";
  BatchManager again(dir.string(), renderer, scenes);
  ASSERT_TRUE(again.start());
  App restarted(config, renderer, readiness, scenes, &again, metrics, "", nullptr,
                AccessPolicy{&api_tokens, &metrics_tokens});
  HttpRequest r;
  r.method = "GET";
  r.path = base;
  r.headers["authorization"] = std::string("Bearer ") + kBob;
  EXPECT_EQ(restarted.handle(r).status, 404);
  r.headers["authorization"] = std::string("Bearer ") + kAlice;
  EXPECT_EQ(restarted.handle(r).status, 200);
  EXPECT_EQ(again.status(id)->owner, *api_tokens.principal(kAlice));
  again.stop();
}

}  // namespace
}  // namespace terrell::service
