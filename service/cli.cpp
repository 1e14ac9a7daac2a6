// Terrell service: command line (see cli.h).
#include "service/cli.h"

#include <csignal>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "api/render_job.h"
#include "renderer/context/context.h"
#include "renderer/image/image.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"
#include "service/batch_cli.h"
#include "service/scene_files.h"
#include "service/serve.h"

namespace terrell::service {

namespace {

const char* const kUsage = R"(usage:
  terrell render [--scene FILE [--gltf-scene N]] [--position x,y,z] [--orientation x,y,z,w | --look-at x,y,z [--up x,y,z]]
                 [--velocity bx,by,bz] [--width W] [--height H] [--fov-y DEG] [--format png|exr]
                 [--method sphere|cubemap|exact|polygon|plain] [--face-size N] [--tessellation N]
                 [--polygon-subdivision N]
                 [--doppler] [--searchlight] [--illuminant-k K] [--projection perspective|equirect|fisheye]
                 [--exposure EV] [--tonemap clamp|reinhard|aces] [--doppler-channel]
                 [--png-level 0-9] [--exr-compression none|rle|zip|zips|piz|pxr24|b44|b44a|dwaa|dwab]
                 [--background color:r,g,b | stars[:count[:seed[:brightness]]] | env:FILE]
                 [--backend egl|osmesa] [--egl-device N] [--out FILE] [--timings] [--repeat N]
  terrell info [--backend egl|osmesa] [--egl-device N]
  terrell serve [--port P] [--host H] [--workers N] [--data-dir DIR] [--backend egl|osmesa]
                [--egl-device N] [--queue N] [--timeout-ms MS] [--max-body-bytes B]
                [--scene-cache-bytes B] [--http-threads N] [--max-image-pixels N] [--max-frames N]
                [--max-batches N] [--header-timeout-ms MS] [--max-requests-per-client N]
                [--drain-timeout-ms MS] [--memory-budget-bytes B] [--gpu-cache-bytes B]
                [--max-concurrent-loads N] [--batch-ttl-s S] [--max-disk-bytes B]
                [--min-free-bytes B]   (each also as TERRELL_PORT, TERRELL_HOST, ...)
                SIGTERM/SIGINT drain and exit 0; SIGHUP is logged and ignored (nothing to reload)
  terrell compare ACTUAL GOLDEN [--tolerance 5] [--max-fraction 0.001] [--min-psnr 40] [--out PREFIX]
                (exit 0 when they match: the goldens' rule; else writes PREFIX.actual/.diff.png)
  terrell healthcheck [--port P] [--path /healthz]   (exit 0 when 127.0.0.1:P answers 200; for HEALTHCHECK)
  terrell batch FILE --out DIR [--shard i/n] [--scene FILE] [--backend egl|osmesa] [--egl-device N]

With no --scene, the built-in box room is rendered; with no --velocity too, it is seen at
beta = 0.9 toward its far wall (velocity 0,0,-0.9). Output defaults to frame.png / frame.exr.
--timings prints the per-stage times (ms) as one JSON object on stdout; with --repeat N the
frame is rendered N times and the times are the medians over frames 2..N (the first frame
compiles shaders). --doppler-channel adds the Doppler factor D as a fifth EXR channel.
An equirect image without --height is 2:1 (--width 1024 by default).
)";

struct CliError {
  std::string option;
  std::string message;
};

Result<std::vector<double>> parse_numbers(const std::string& option, const std::string& text,
                                          std::size_t n) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0') {
      return make_error(ErrorCode::invalid_argument,
                        "--" + option + " expects " + std::to_string(n) +
                            " comma-separated numbers (got '" + text + "')",
                        option);
    }
    out.push_back(v);
  }
  if (out.size() != n) {
    return make_error(ErrorCode::invalid_argument,
                      "--" + option + " expects " + std::to_string(n) +
                          " comma-separated numbers (got '" + text + "')",
                      option);
  }
  return out;
}

Result<int> parse_int(const std::string& option, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || v < -1000000000L || v > 1000000000L) {
    return make_error(ErrorCode::invalid_argument,
                      "--" + option + " expects an integer (got '" + text + "')", option);
  }
  return static_cast<int>(v);
}

pipeline::StageTimings median_timings(std::vector<pipeline::StageTimings> runs) {
  auto median = [&](double pipeline::StageTimings::*field) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.*field);
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  pipeline::StageTimings m;
  m.faces_render = median(&pipeline::StageTimings::faces_render);
  m.faces_transfer = median(&pipeline::StageTimings::faces_transfer);
  m.sphere = median(&pipeline::StageTimings::sphere);
  m.readback = median(&pipeline::StageTimings::readback);
  m.encode = median(&pipeline::StageTimings::encode);
  m.total = median(&pipeline::StageTimings::total);
  return m;
}

// Status code of GET path on 127.0.0.1:port, or 0 when there is no answer within timeout_ms.
int http_get_status(int port, const std::string& path, int timeout_ms) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  timeval tv{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int status = 0;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string req =
        "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
      char buf[64] = {};
      const ssize_t n = ::recv(fd, buf, sizeof buf - 1, 0);
      if (n > 12 && std::strncmp(buf, "HTTP/1.", 7) == 0) status = std::atoi(buf + 9);
    }
  }
  ::close(fd);
  return status;
}

int fail(const Error& e) {
  std::cerr << "terrell: error: " << e.message;
  if (!e.field.empty() && e.message.find(e.field) == std::string::npos)
    std::cerr << " (" << e.field << ")";
  std::cerr << "\n";
  switch (e.code) {
    case ErrorCode::invalid_argument: return 2;
    case ErrorCode::gl: return 4;
    default: return 3;
  }
}

// Parses "--name value" and "--name=value" pairs; flags listed in `flags` take no value.
Result<std::map<std::string, std::string>> parse_options(int argc, char** argv, int first,
                                                         const std::vector<std::string>& known,
                                                         const std::vector<std::string>& flags) {
  std::map<std::string, std::string> opts;
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) {
      return make_error(ErrorCode::invalid_argument, "unexpected argument '" + a + "'");
    }
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    const bool has_eq = eq != std::string::npos;
    if (has_eq) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const bool is_flag = std::find(flags.begin(), flags.end(), name) != flags.end();
    if (!is_flag && std::find(known.begin(), known.end(), name) == known.end()) {
      return make_error(ErrorCode::invalid_argument, "unknown option --" + name, name);
    }
    if (is_flag) {
      if (has_eq)
        return make_error(ErrorCode::invalid_argument, "--" + name + " takes no value", name);
      opts[name] = "1";
      continue;
    }
    if (!has_eq) {
      if (i + 1 >= argc)
        return make_error(ErrorCode::invalid_argument, "--" + name + " needs a value", name);
      value = argv[++i];
    }
    opts[name] = value;
  }
  return opts;
}

Result<std::unique_ptr<context::Context>> make_context(
    const std::map<std::string, std::string>& o) {
  context::ContextOptions copts;
  if (auto it = o.find("backend"); it != o.end()) {
    auto b = context::parse_backend(it->second);
    if (!b) return Error{b.error().code, "--backend: " + b.error().message, "backend"};
    copts.backend = *b;
  }
  if (auto it = o.find("egl-device"); it != o.end()) {
    auto d = parse_int("egl-device", it->second);
    if (!d) return d.error();
    if (*d < 0)
      return make_error(ErrorCode::invalid_argument, "--egl-device must be >= 0", "egl-device");
    copts.egl_device = *d;
  }
  return context::create_context(copts);
}

int cmd_compare(int argc, char** argv) {
  if (argc < 4)
    return fail(make_error(ErrorCode::invalid_argument, "compare needs ACTUAL and GOLDEN images"));
  auto o = parse_options(argc, argv, 4, {"tolerance", "max-fraction", "min-psnr", "out"}, {});
  if (!o) return fail(o.error());
  image::GoldenTolerance tol;
  if (auto it = o->find("tolerance"); it != o->end()) {
    auto v = parse_int("tolerance", it->second);
    if (!v) return fail(v.error());
    tol.tolerance = *v;
  }
  for (const auto& [name, dst] :
       {std::pair<const char*, double*>{"max-fraction", &tol.max_fraction},
        std::pair<const char*, double*>{"min-psnr", &tol.min_psnr_db}}) {
    if (auto it = o->find(name); it != o->end()) {
      auto v = parse_numbers(name, it->second, 1);
      if (!v) return fail(v.error());
      *dst = (*v)[0];
    }
  }
  auto actual = image::read8(argv[2]);
  if (!actual) return fail(actual.error());
  const std::string prefix = o->count("out") ? o->at("out") : std::string("compare");
  auto st = image::check_golden(*actual, argv[3], prefix, tol);
  if (!st) {
    std::cerr << "terrell compare: " << st.error().message << "\n";
    return 1;
  }
  auto golden = image::read8(argv[3]);
  if (golden) {
    const image::Comparison c = image::compare(*actual, *golden, tol.tolerance);
    std::cerr << "terrell compare: " << argv[2] << " matches " << argv[3] << " (PSNR " << c.psnr_db
              << " dB, max diff " << c.max_abs_diff << ", " << 100.0 * c.fraction_over
              << " % of pixels over " << tol.tolerance << ")\n";
  }
  return 0;
}

// GET http://127.0.0.1:PORT/healthz with a plain socket: the container image has no curl.
int cmd_healthcheck(int argc, char** argv) {
  auto o = parse_options(argc, argv, 2, {"port", "path"}, {});
  if (!o) return fail(o.error());
  int port = 8080;
  if (const char* env = std::getenv("TERRELL_PORT"); env != nullptr && *env != '\0')
    port = std::atoi(env);
  if (auto it = o->find("port"); it != o->end()) {
    auto p = parse_int("port", it->second);
    if (!p) return fail(p.error());
    port = *p;
  }
  const std::string path = o->count("path") ? o->at("path") : std::string("/healthz");
  const int status = http_get_status(port, path, 5000);
  if (status != 200) {
    std::cerr << "terrell healthcheck: GET " << path << " on port " << port << " answered "
              << status << "\n";
    return 1;
  }
  return 0;
}

int cmd_info(int argc, char** argv) {
  auto o = parse_options(argc, argv, 2, {"backend", "egl-device"}, {});
  if (!o) return fail(o.error());
  auto ctx = make_context(*o);
  std::cout << "EGL devices:\n";
  for (const auto& d : context::list_egl_devices()) std::cout << "  " << d << "\n";
  std::cout << "OSMesa backend in this build: "
            << (context::osmesa_available_in_build() ? "yes" : "no") << "\n";
  if (!ctx) return fail(ctx.error());
  const auto& i = (*ctx)->info();
  std::cout << "backend:  " << i.backend << (i.device.empty() ? "" : " " + i.device) << "\n"
            << "vendor:   " << i.vendor << "\n"
            << "renderer: " << i.renderer << "\n"
            << "version:  " << i.version << "\n"
            << "GLSL:     " << i.glsl << "\n"
            << "max texture size: " << i.max_texture_size << "\n";
  return 0;
}

// A whole local file (the CLI's user names it; the service never reads paths from requests).
Result<std::vector<std::uint8_t>> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io, std::strerror(errno));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) return make_error(ErrorCode::io, "read error");
  return bytes;
}

// --background color:r,g,b | stars[:count[:seed[:brightness]]] | env:FILE
Result<api::BackgroundRequest> parse_background(const std::string& text) {
  api::BackgroundRequest bg;
  using Kind = pipeline::Background::Kind;
  auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::invalid_argument,
                      "--background: " + why +
                          " (expected color:r,g,b | stars[:count[:seed[:brightness]]] | env:FILE)",
                      "background");
  };
  if (text.rfind("color:", 0) == 0) {
    auto v = parse_numbers("background", text.substr(6), 3);
    if (!v) return bad("colour needs three numbers");
    bg.kind = Kind::color;
    bg.color = glm::dvec3((*v)[0], (*v)[1], (*v)[2]);
    return bg;
  }
  if (text.rfind("env:", 0) == 0) {
    const std::string path = text.substr(4);
    auto bytes = read_file_bytes(path);
    if (!bytes) return bad("cannot read '" + path + "': " + bytes.error().message);
    bg.kind = Kind::environment;
    bg.environment_file = path;
    bg.environment = std::make_shared<const std::vector<std::uint8_t>>(std::move(*bytes));
    return bg;
  }
  if (text == "stars" || text.rfind("stars:", 0) == 0) {
    bg.kind = Kind::stars;
    std::stringstream ss(text.size() > 6 ? text.substr(6) : "");
    std::string item;
    for (int i = 0; std::getline(ss, item, ':'); ++i) {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (item.empty() || *end != '\0' || !std::isfinite(v))
        return bad("'" + item + "' is not a number");
      if (i == 0) bg.star_count = static_cast<int>(std::clamp(v, -1.0, 2e9));
      if (i == 1) {
        if (v < 0.0 || v != std::floor(v)) return bad("the seed must be a non-negative integer");
        bg.star_seed = static_cast<std::uint64_t>(v);
      }
      if (i == 2) bg.star_brightness = v;
      if (i > 2) return bad("too many star parameters");
    }
    return bg;
  }
  return bad("unknown background '" + text + "'");
}

int cmd_render(int argc, char** argv, int first) {
  auto parsed = parse_options(
      argc, argv, first, {"scene",        "position",       "orientation",  "look-at",
                          "up",           "velocity",       "width",        "height",
                          "fov-y",        "format",         "method",       "face-size",
                          "tessellation", "backend",        "egl-device",   "out",
                          "repeat",       "gltf-scene",     "illuminant-k", "projection",
                          "exposure",     "tonemap",        "background",   "polygon-subdivision",
                          "png-level",    "exr-compression"},
      {"timings", "doppler", "searchlight", "doppler-channel"});
  if (!parsed) return fail(parsed.error());
  const auto& o = *parsed;
  api::RenderRequest req;
  auto vec3 = [&](const char* name, std::optional<glm::dvec3>& dst) -> Status {
    if (auto it = o.find(name); it != o.end()) {
      auto v = parse_numbers(name, it->second, 3);
      if (!v) return v.error();
      dst = glm::dvec3((*v)[0], (*v)[1], (*v)[2]);
    }
    return {};
  };
  auto integer = [&](const char* name, int& dst) -> Status {
    if (auto it = o.find(name); it != o.end()) {
      auto v = parse_int(name, it->second);
      if (!v) return v.error();
      dst = *v;
    }
    return {};
  };
  std::optional<glm::dvec3> velocity;
  for (auto st :
       {vec3("position", req.observer.position), vec3("look-at", req.observer.look_at),
        vec3("up", req.observer.up), vec3("velocity", velocity), integer("width", req.image.width),
        integer("height", req.image.height), integer("face-size", req.render.face_size),
        integer("tessellation", req.render.tessellation),
        integer("polygon-subdivision", req.render.polygon_subdivision)}) {
    if (!st) return fail(st.error());
  }
  if (auto it = o.find("orientation"); it != o.end()) {
    auto v = parse_numbers("orientation", it->second, 4);
    if (!v) return fail(v.error());
    req.observer.orientation = glm::dvec4((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
  }
  if (auto it = o.find("fov-y"); it != o.end()) {
    auto v = parse_numbers("fov-y", it->second, 1);
    if (!v) return fail(v.error());
    req.image.fov_y = (*v)[0];
  }
  if (auto it = o.find("format"); it != o.end()) {
    auto f = api::parse_format(it->second);
    if (!f) return fail(Error{f.error().code, "--format: " + f.error().message, "format"});
    req.image.format = *f;
  }
  if (auto it = o.find("method"); it != o.end()) {
    auto m = pipeline::parse_method(it->second);
    if (!m) return fail(Error{m.error().code, "--method: " + m.error().message, "method"});
    req.render.method = *m;
  }
  auto number = [&](const char* name, double& dst) -> Status {
    if (auto it = o.find(name); it != o.end()) {
      auto v = parse_numbers(name, it->second, 1);
      if (!v) return v.error();
      dst = (*v)[0];
    }
    return {};
  };
  for (auto st :
       {number("illuminant-k", req.render.illuminant_k), number("exposure", req.image.exposure)}) {
    if (!st) return fail(st.error());
  }
  req.render.effects.doppler = o.count("doppler") != 0;
  req.render.effects.searchlight = o.count("searchlight") != 0;
  req.image.doppler_channel = o.count("doppler-channel") != 0;
  if (auto it = o.find("png-level"); it != o.end()) {
    auto v = parse_numbers("png-level", it->second, 1);
    if (!v) return fail(v.error());
    const double level = (*v)[0];
    if (level != std::floor(level) || level < 0 || level > 9) {
      return fail(Error{ErrorCode::invalid_argument, "--png-level: must be an integer in [0, 9]",
                        "png-level"});
    }
    req.image.png_level = static_cast<int>(level);
  }
  if (auto it = o.find("exr-compression"); it != o.end()) req.image.exr_compression = it->second;
  if (auto it = o.find("projection"); it != o.end()) {
    auto p = physics::parse_projection(it->second);
    if (!p) return fail(Error{p.error().code, "--projection: " + p.error().message, "projection"});
    req.image.projection = *p;
    if (*p == physics::Projection::equirect && !o.count("height")) {
      if (!o.count("width")) req.image.width = 1024;
      req.image.height = std::max(1, req.image.width / 2);
    }
  }
  if (auto it = o.find("tonemap"); it != o.end()) {
    auto t = pipeline::parse_tonemap(it->second);
    if (!t) return fail(Error{t.error().code, "--tonemap: " + t.error().message, "tonemap"});
    req.image.tonemap = *t;
  }
  if (auto it = o.find("background"); it != o.end()) {
    auto bg = parse_background(it->second);
    if (!bg) return fail(bg.error());
    req.background = std::move(*bg);
  }
  const bool builtin = o.find("scene") == o.end();
  // The demo default: the box room at beta = 0.9 toward its far wall.
  req.observer.velocity = velocity.value_or(builtin ? glm::dvec3(0.0, 0.0, -0.9) : glm::dvec3(0.0));
  if (auto st = api::validate(req); !st) {
    Error e = st.error();
    // Name the CLI option rather than the API field.
    static const std::map<std::string, std::string> kOption = {
        {"observer.velocity", "--velocity"},
        {"observer.position", "--position"},
        {"observer.orientation", "--orientation"},
        {"observer.look_at", "--look-at"},
        {"observer.up", "--up"},
        {"image.width", "--width"},
        {"image.height", "--height"},
        {"image.fov_y", "--fov-y"},
        {"render.face_size", "--face-size"},
        {"render.tessellation", "--tessellation"},
        {"render.illuminant_k", "--illuminant-k"},
        {"render.polygon_subdivision", "--polygon-subdivision"},
        {"render.effects", "--doppler/--searchlight"},
        {"image.exposure", "--exposure"},
        {"image.doppler_channel", "--doppler-channel"},
        {"image.png_level", "--png-level"},
        {"image.exr_compression", "--exr-compression"},
        {"scene.background.color", "--background"},
        {"scene.background.stars.count", "--background"},
        {"scene.background.stars.brightness", "--background"},
        {"scene.background.environment", "--background"}};
    if (auto it = kOption.find(e.field); it != kOption.end())
      e.message = it->second + ": " + e.message;
    return fail(e);
  }

  scene::Scene scene;
  if (builtin) {
    scene = scene::make_box_room();
  } else {
    auto files = read_scene_files(o.at("scene"));
    if (!files)
      return fail(Error{files.error().code, "--scene: " + files.error().message, "scene"});
    scene::LoadOptions lo;
    lo.main_file = files->main_file;
    if (auto st = integer("gltf-scene", lo.scene); !st) return fail(st.error());
    auto loaded = scene::load_gltf(files->files, lo);
    if (!loaded) {
      Error e = loaded.error();
      e.message = "--scene " + o.at("scene") + ": " + e.message +
                  (e.field.empty() ? "" : " (at " + e.field + ")");
      return fail(e);
    }
    scene = std::move(*loaded);
    for (const auto& w : scene.warnings) std::cerr << "terrell: warning: " << w << "\n";
  }

  auto ctx = make_context(o);
  if (!ctx) return fail(ctx.error());
  auto gpu = pipeline::upload_scene((*ctx)->gl(), scene);
  if (!gpu) return fail(gpu.error());
  auto renderer = pipeline::Renderer::create(**ctx);
  if (!renderer) return fail(renderer.error());
  int repeat = 1;
  if (auto st = integer("repeat", repeat); !st) return fail(st.error());
  if (repeat < 1 || repeat > 100000) {
    return fail(
        make_error(ErrorCode::invalid_argument, "--repeat must be in [1, 100000]", "repeat"));
  }
  auto out = api::render_to_image(*renderer, *gpu, req);
  if (!out) return fail(out.error());
  std::vector<pipeline::StageTimings> runs;
  for (int i = 1; i < repeat; ++i) {
    auto again = api::render_to_image(*renderer, *gpu, req);
    if (!again) return fail(again.error());
    runs.push_back(again->timings);
  }
  if (!runs.empty()) out->timings = median_timings(runs);
  const std::string path =
      o.count("out") ? o.at("out") : std::string("frame.") + api::to_string(req.image.format);
  if (auto st = image::write_file(path, out->bytes); !st) return fail(st.error());
  if (o.count("timings")) {
    std::cout << api::timings_json(out->timings) << std::endl;
  } else {
    std::cerr << "terrell: wrote " << path << " (" << out->view.width << "x" << out->view.height
              << ", " << out->bytes.size() << " bytes)\n";
  }
  return 0;
}

}  // namespace

int run_cli(int argc, char** argv) {
  if (argc < 2) return cmd_render(argc, argv, 1);
  const std::string cmd = argv[1];
  if (cmd == "render") return cmd_render(argc, argv, 2);
  if (cmd == "info") return cmd_info(argc, argv);
  if (cmd == "serve") return run_serve(argc, argv, 2);
  if (cmd == "healthcheck") return cmd_healthcheck(argc, argv);
  if (cmd == "compare") return cmd_compare(argc, argv);
  if (cmd == "batch") return run_batch_cli(argc, argv, 2);
  // For the crash-report test only (tests/e2e/reliability_test.cpp): dies of SIGSEGV.
  if (cmd == "crash-report-test") {
    std::raise(SIGSEGV);
    return 70;
  }
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << kUsage;
    return 0;
  }
  std::cerr << "terrell: unknown command '" << cmd << "'\n" << kUsage;
  return 2;
}

}  // namespace terrell::service
