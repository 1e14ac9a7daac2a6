// Terrell service: the commands' shared option helpers (service/options.h) and the serve
// settings built on them (service/config.h): value forms, range checks, error messages, help.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "service/config.h"
#include "service/options.h"

namespace terrell::service {
namespace {

// argv for options::parse: "prog" then args (parse starts at 1).
struct Argv {
  explicit Argv(std::vector<std::string> a) : args(std::move(a)) {
    args.insert(args.begin(), "prog");
    for (auto& s : args) ptrs.push_back(s.data());
  }
  int argc() const { return static_cast<int>(ptrs.size()); }
  char** argv() { return ptrs.data(); }
  std::vector<std::string> args;
  std::vector<char*> ptrs;
};

Result<options::Parsed> parse(CLI::App& app, std::vector<std::string> args) {
  Argv a(std::move(args));
  return options::parse(app, a.argc(), a.argv(), 1);
}

struct Fields {
  int port = 8080;
  std::size_t bytes = 64;
  double exposure = 0.0;
  std::optional<double> fov;
  std::optional<glm::dvec3> position;
  std::optional<glm::dvec4> orientation;
  bool doppler = false;
  std::string host = "0.0.0.0";
  std::optional<std::string> scene;
  std::string file;
  context::ContextOptions context;
};

void declare(CLI::App& app, Fields& f) {
  app.name("prog");
  options::integer(app, "port", f.port, 0, 65535, "TCP port");
  options::integer(app, "bytes", f.bytes, 1024, 1LL << 34, "a byte count");
  options::number(app, "exposure", f.exposure, "EV", "exposure");
  options::number(app, "fov-y", f.fov, "DEG", "field of view");
  options::vec(app, "position", f.position, "X,Y,Z", "where");
  options::vec(app, "orientation", f.orientation, "X,Y,Z,W", "which way");
  options::flag(app, "doppler", f.doppler, "Doppler shift");
  options::text(app, "host", f.host, "H", "address");
  options::text(app, "scene", f.scene, "FILE", "a scene file");
  options::argument(app, "FILE", f.file, "the input");
  options::gl_context(app, f.context);
}

TEST(CliOptions, ValuesInBothFormsAndTheLastOneWins) {
  Fields f;
  CLI::App app;
  declare(app, f);
  auto p = parse(app, {"--port",     "80",           "--bytes=2048",
                       "--exposure", "-3",           "--fov-y=45.5",
                       "--position", "1,2.5,-3",     "--orientation",
                       "0,0,0,1",    "--doppler",    "--host",
                       "h1",         "--host=h2",    "--scene",
                       "s.glb",      "in.json",      "--backend",
                       "osmesa",     "--egl-device", "2"});
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(*p, options::Parsed::run);
  EXPECT_EQ(f.port, 80);
  EXPECT_EQ(f.bytes, 2048u);
  EXPECT_EQ(f.exposure, -3.0);
  EXPECT_EQ(f.fov, 45.5);
  EXPECT_EQ(f.position, glm::dvec3(1, 2.5, -3));
  EXPECT_EQ(f.orientation, glm::dvec4(0, 0, 0, 1));
  EXPECT_TRUE(f.doppler);
  EXPECT_EQ(f.host, "h2");
  EXPECT_EQ(f.scene, "s.glb");
  EXPECT_EQ(f.file, "in.json");
  EXPECT_EQ(f.context.backend, context::Backend::osmesa);
  EXPECT_EQ(f.context.egl_device, 2);
}

TEST(CliOptions, OptionsNotGivenKeepTheirFields) {
  Fields f;
  CLI::App app;
  declare(app, f);
  ASSERT_TRUE(parse(app, {}));
  EXPECT_EQ(f.port, 8080);
  EXPECT_FALSE(f.fov.has_value());
  EXPECT_FALSE(f.position.has_value());
  EXPECT_FALSE(f.scene.has_value());
  EXPECT_FALSE(f.doppler);
  EXPECT_EQ(f.context.egl_device, -1);
}

TEST(CliOptions, AnEmptyValueAfterTheEqualsSignIsEmpty) {
  Fields f;
  CLI::App app;
  declare(app, f);
  ASSERT_TRUE(parse(app, {"--host=", "--scene=", "--port", "1"}));
  EXPECT_EQ(f.host, "");
  EXPECT_EQ(f.scene, "");
  EXPECT_EQ(f.port, 1);
}

Error parse_error(std::vector<std::string> args) {
  Fields f;
  CLI::App app;
  declare(app, f);
  auto p = parse(app, std::move(args));
  EXPECT_FALSE(p) << "parsed";
  return p ? Error{} : p.error();
}

TEST(CliOptions, BadValuesNameTheOptionAndTheRule) {
  Error e = parse_error({"--port", "65536"});
  EXPECT_EQ(e.code, ErrorCode::invalid_argument);
  EXPECT_EQ(e.message, "--port must be an integer in [0, 65535] (got '65536')");
  EXPECT_EQ(e.field, "port");
  EXPECT_EQ(parse_error({"--port=8o"}).message,
            "--port must be an integer in [0, 65535] (got '8o')");
  EXPECT_EQ(parse_error({"--port="}).message, "--port must be an integer in [0, 65535] (got '')");
  EXPECT_EQ(parse_error({"--bytes", "1023"}).message,
            "--bytes must be an integer in [1024, 17179869184] (got '1023')");
  EXPECT_EQ(parse_error({"--position", "1,2"}).message,
            "--position expects 3 comma-separated numbers (got '1,2')");
  EXPECT_EQ(parse_error({"--exposure", "x"}).message,
            "--exposure expects 1 comma-separated numbers (got 'x')");
  EXPECT_EQ(parse_error({"--backend", "vulkan"}).message.rfind("--backend: ", 0), 0u);
  EXPECT_EQ(parse_error({"--backend", "vulkan"}).field, "backend");
  EXPECT_EQ(parse_error({"--egl-device", "-1"}).message,
            "--egl-device must be an integer in [0, 1024] (got '-1')");
}

TEST(CliOptions, SyntaxErrorsAreInvalidArguments) {
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--frobnicate", "1"}, {"--port"}, {"a.json", "b.json"}, {"--doppler=1"}, {"-p", "1"}}) {
    Error e = parse_error(args);
    EXPECT_EQ(e.code, ErrorCode::invalid_argument) << args.front();
    EXPECT_FALSE(e.message.empty()) << args.front();
  }
}

TEST(CliOptions, HelpListsEveryOptionWithItsDescriptionAndDefault) {
  Fields f;
  CLI::App app;
  declare(app, f);
  auto p = parse(app, {"--help"});
  ASSERT_TRUE(p);
  EXPECT_EQ(*p, options::Parsed::help);
  Fields g;
  CLI::App short_help;
  declare(short_help, g);
  auto q = parse(short_help, {"-h"});
  ASSERT_TRUE(q);
  EXPECT_EQ(*q, options::Parsed::help);
  const std::string text = options::help(app);
  for (const char* s : {"--port INT=8080", "TCP port", "--position X,Y,Z", "--doppler",
                        "Doppler shift", "--backend egl|osmesa=egl", "--egl-device INT", "FILE"}) {
    EXPECT_NE(text.find(s), std::string::npos) << s << " in\n" << text;
  }
}

TEST(CliOptions, TheValueRulesAlone) {
  EXPECT_EQ(*options::parse_integer("n", "+12", 0, 100), 12);
  EXPECT_EQ(*options::parse_integer("n", "-5", -10, 10), -5);
  EXPECT_EQ(options::parse_integer("n", "5x", -options::kAnyInt, options::kAnyInt).error().message,
            "--n expects an integer (got '5x')");
  EXPECT_EQ(options::parse_integer("n", "99999999999999999999", 0, 10).error().message,
            "--n must be an integer in [0, 10] (got '99999999999999999999')");
  EXPECT_EQ(*options::parse_numbers("v", "1,2e1,-0.5", 3), (std::vector<double>{1, 20, -0.5}));
  EXPECT_FALSE(options::parse_numbers("v", "1,,3", 3));
  EXPECT_FALSE(options::parse_numbers("v", "1,2,3,4", 3));
}

// Sets an environment variable for the test's life.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnv() { ::unsetenv(name_); }
  const char* name_;
};

Result<ServiceConfig> serve_args(std::vector<std::string> args) {
  args.insert(args.begin(), "serve");
  Argv a(std::move(args));
  return parse_serve_args(a.argc(), a.argv(), 2);
}

TEST(ServeConfig, DefaultsFlagsAndTheEnvironment) {
  auto c = serve_args({"--workers", "3"});
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->host, "0.0.0.0");
  EXPECT_EQ(c->port, 8080);
  EXPECT_EQ(c->workers, 3);
  EXPECT_EQ(c->queue_capacity, 12u);  // 0: 4 x workers
  EXPECT_EQ(c->data_dir, "terrell-data");
  EXPECT_GT(c->memory_budget_bytes, 0u);
  ScopedEnv port("TERRELL_PORT", "9000");
  ScopedEnv dir("TERRELL_DATA_DIR", "/tmp/d");
  ScopedEnv empty("TERRELL_HOST", "");  // empty: not set
  auto e = serve_args({"--workers=2", "--max-requests-per-client", "0"});
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_EQ(e->port, 9000);
  EXPECT_EQ(e->data_dir, "/tmp/d");
  EXPECT_EQ(e->host, "0.0.0.0");
  EXPECT_EQ(e->max_requests_per_client, 0);
  auto flags_win = serve_args({"--port", "0", "--workers", "2", "--workers", "1"});
  ASSERT_TRUE(flags_win);
  EXPECT_EQ(flags_win->port, 0);
  EXPECT_EQ(flags_win->workers, 1);  // the last one given (the e2e tests append theirs)
}

TEST(ServeConfig, BadSettingsAreErrors) {
  EXPECT_EQ(serve_args({"--timeout-ms", "99"}).error().message,
            "--timeout-ms must be an integer in [100, 3600000] (got '99')");
  EXPECT_EQ(serve_args({"--max-body-bytes", "1023"}).error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(serve_args({"--frobnicate", "1"}));
  EXPECT_FALSE(serve_args({"extra"}));
  EXPECT_FALSE(serve_args({"--port"}));
  ScopedEnv bad("TERRELL_QUEUE", "many");
  EXPECT_EQ(serve_args({}).error().message,
            "--queue must be an integer in [0, 100000] (got 'many')");
}

TEST(ServeConfig, HelpListsTheSettingsWithTheirVariables) {
  std::vector<std::string> args = {"terrell", "serve", "--help"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  EXPECT_TRUE(serve_help_asked(3, argv.data(), 2));
  EXPECT_FALSE(serve_help_asked(2, argv.data(), 2));
  const std::string text = serve_help();
  for (const char* s : {"Usage: terrell serve", "--port INT=8080 (Env:TERRELL_PORT)",
                        "--max-concurrent-loads INT=2 (Env:TERRELL_MAX_CONCURRENT_LOADS)",
                        "--data-dir DIR=terrell-data (Env:TERRELL_DATA_DIR)", "SIGHUP"}) {
    EXPECT_NE(text.find(s), std::string::npos) << s << " in\n" << text;
  }
}

}  // namespace
}  // namespace terrell::service
