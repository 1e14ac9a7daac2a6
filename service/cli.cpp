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
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "api/timings_json.h"
#include "renderer/context/context.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"
#include "service/batch_cli.h"
#include "service/config.h"
#include "service/exit_codes.h"
#include "service/file_io.h"
#include "service/options.h"
#include "service/output_file.h"
#include "service/render_job.h"
#include "service/render_sequence.h"
#include "service/scene_files.h"
#include "service/serve.h"

namespace terrell::service {

namespace {

using options::kAnyInt;

const char* const kIntro =
    R"(Terrell: special-relativistic rendering, from the command line or as an HTTP service.
Usage: terrell [COMMAND] [OPTIONS]     (no command: render with the defaults)
Commands: render, info, serve, batch, compare, healthcheck; terrell COMMAND --help shows one.
)";

const char* const kRenderNotes =
    R"(With no --scene, the built-in box room is rendered; with no --velocity too, it is seen at
beta = 0.9 toward its far wall (velocity 0,0,-0.9). Output defaults to frame.png / frame.exr.
The format follows --out's extension (.png or .exr, as oiiotool and ImageMagick do); --format
that disagrees with it is refused, and --format alone picks it for other names.
A --scene's files are exactly those its URIs name, beside it (nothing else there is read).
--timings prints the per-stage times (ms) as one JSON object on stdout; with --repeat N the
frame is rendered N times and the times are the medians over frames 2..N (the first frame
compiles shaders). --doppler-channel adds the Doppler factor D as a fifth EXR channel.
An equirect image without --height is 2:1 (--width 1024 by default).
--velocity-sweep B0:B1 and --pan DEG make --repeat N a sequence at one place (frame_000.png,
...; with --timings a JSON line per frame, with its tiles rendered and reused): its frames
reuse the rest-frame sky (--no-sky-reuse: each fresh); --sky-reuse does so for --repeat too.
)";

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
  return exit_code_for(e);
}

// Parses a command's options into what `declare` bound them to: nullopt to go on, else the
// exit code (0 once the help is printed).
std::optional<int> parse_command(CLI::App& app, int argc, char** argv, int first) {
  auto parsed = options::parse(app, argc, argv, first);
  if (!parsed) return fail(parsed.error());
  if (*parsed == options::Parsed::help) {
    std::cout << options::help(app);
    return 0;
  }
  return std::nullopt;
}

// The help of a command whose options `declare` binds to an Args.
template <class Args>
std::string help_of(void (*declare)(CLI::App&, Args&)) {
  Args args;
  CLI::App app;
  declare(app, args);
  return options::help(app);
}

struct CompareArgs {
  std::string actual;
  std::string golden;
  image::GoldenTolerance tolerance;
  std::string out = "compare";
};

void declare_compare(CLI::App& app, CompareArgs& a) {
  app.name("terrell compare");
  app.description(
      "Checks ACTUAL against GOLDEN (the goldens' rule): exit 0 on a match, else 1 and "
      "PREFIX.*.png.");
  options::argument(app, "ACTUAL", a.actual, "the image to check");
  options::argument(app, "GOLDEN", a.golden, "the golden image");
  options::integer(app, "tolerance", a.tolerance.tolerance, -kAnyInt, kAnyInt,
                   "largest per-channel difference (of 255) that is not counted");
  options::number(app, "max-fraction", a.tolerance.max_fraction, "F",
                  "fraction of pixels allowed over the tolerance");
  options::number(app, "min-psnr", a.tolerance.min_psnr_db, "DB", "lowest PSNR allowed (dB)");
  options::text(app, "out", a.out, "PREFIX", "where a mismatch writes its images")
      ->default_str(a.out);
}

int cmd_compare(int argc, char** argv) {
  CompareArgs a;
  CLI::App app;
  declare_compare(app, a);
  if (auto done = parse_command(app, argc, argv, 2)) return *done;
  if (app.count("ACTUAL") == 0 || app.count("GOLDEN") == 0)
    return fail(make_error(ErrorCode::invalid_argument, "compare needs ACTUAL and GOLDEN images"));
  auto actual = image::read8(a.actual);
  if (!actual) return fail(actual.error());
  auto st = image::check_golden(*actual, a.golden, a.out, a.tolerance);
  if (!st) {
    std::cerr << "terrell compare: " << st.error().message << "\n";
    return 1;
  }
  auto golden = image::read8(a.golden);
  if (golden) {
    const image::Comparison c = image::compare(*actual, *golden, a.tolerance.tolerance);
    std::cerr << "terrell compare: " << a.actual << " matches " << a.golden << " (PSNR "
              << c.psnr_db << " dB, max diff " << c.max_abs_diff << ", " << 100.0 * c.fraction_over
              << " % of pixels over " << a.tolerance.tolerance << ")\n";
  }
  return 0;
}

struct HealthcheckArgs {
  int port = 8080;
  std::string path = "/healthz";
};

void declare_healthcheck(CLI::App& app, HealthcheckArgs& a) {
  app.name("terrell healthcheck");
  app.description(
      "GET PATH on 127.0.0.1:PORT, exit 0 on 200: the container's HEALTHCHECK (it has no curl).");
  options::integer(app, "port", a.port, -kAnyInt, kAnyInt,
                   "the service's port (default TERRELL_PORT, else 8080)")
      ->default_str("");
  options::text(app, "path", a.path, "PATH", "what to GET")->default_str(a.path);
}

int cmd_healthcheck(int argc, char** argv) {
  HealthcheckArgs a;
  if (const char* env = std::getenv("TERRELL_PORT"); env != nullptr && *env != '\0')
    a.port = std::atoi(env);
  CLI::App app;
  declare_healthcheck(app, a);
  if (auto done = parse_command(app, argc, argv, 2)) return *done;
  const int status = http_get_status(a.port, a.path, 5000);
  if (status != 200) {
    std::cerr << "terrell healthcheck: GET " << a.path << " on port " << a.port << " answered "
              << status << "\n";
    return 1;
  }
  return 0;
}

void declare_info(CLI::App& app, context::ContextOptions& c) {
  app.name("terrell info");
  app.description("Lists the EGL devices and the GL context that the backend gives.");
  options::gl_context(app, c);
}

int cmd_info(int argc, char** argv) {
  context::ContextOptions copts;
  CLI::App app;
  declare_info(app, copts);
  if (auto done = parse_command(app, argc, argv, 2)) return *done;
  auto ctx = context::create_context(copts);
  std::cout << "terrell " << TERRELL_VERSION << "\nEGL devices:\n";
  for (const auto& d : context::list_egl_devices()) std::cout << "  " << d << "\n";
  std::cout << "OSMesa backend in this build: "
            << (context::osmesa_available_in_build() ? "yes" : "no") << "\n";
  if (!ctx) return fail(ctx.error());
  const auto& i = (*ctx)->info();
  std::cout << "backend:  " << i.backend << (i.device.empty() ? "" : " " + i.device) << "\n"
            << "vendor:   " << i.vendor << "\n"
            << "renderer: " << i.renderer << "\n"
            << "version:  " << i.version << "\n"
            << "Mesa:     " << (i.mesa.empty() ? "(not Mesa)" : i.mesa) << "\n"
            << "GLSL:     " << i.glsl << "\n"
            << "max texture size: " << i.max_texture_size << "\n";
  return 0;
}

int cmd_serve(int argc, char** argv) {
  // The help is answered here; run_serve (serve.cpp) starts the service on what parses.
  if (serve_help_asked(argc, argv, 2)) {
    std::cout << serve_help();
    return 0;
  }
  return run_serve(argc, argv, 2);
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
    auto v = options::parse_numbers("background", text.substr(6), 3);
    if (!v) return bad("colour needs three numbers");
    bg.kind = Kind::color;
    bg.color = glm::dvec3((*v)[0], (*v)[1], (*v)[2]);
    return bg;
  }
  if (text.rfind("env:", 0) == 0) {
    const std::string path = text.substr(4);
    // The CLI's user names the file; the service never reads paths from requests.
    auto bytes = read_regular_file(path, scene::LoadLimits{}.max_total_bytes);
    if (!bytes) {
      return make_error(bytes.error().code,
                        "--background env:" + path + ": " + bytes.error().message, "background");
    }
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

// --motion NODE=UX,UY,UZ: a node's name (or index, all digits) and its velocity.
Result<api::MotionRequest> parse_motion(const std::string& text) {
  const auto eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0) {
    return make_error(ErrorCode::invalid_argument,
                      "--motion: expected NODE=UX,UY,UZ (got '" + text + "')", "motion");
  }
  auto u = options::parse_numbers("motion", text.substr(eq + 1), 3);
  if (!u) return u.error();
  api::MotionRequest m;
  const std::string node = text.substr(0, eq);
  if (node.find_first_not_of("0123456789") == std::string::npos && node.size() < 10) {
    m.node_index = std::stoi(node);
  } else {
    m.node = node;
  }
  m.velocity = glm::dvec3((*u)[0], (*u)[1], (*u)[2]);
  return m;
}

// What `terrell render` was asked for: the request and what the CLI does around it.
struct RenderArgs {
  api::RenderRequest req;
  std::optional<glm::dvec3> velocity;  // none: 0,0,-0.9 in the box room, else at rest
  std::optional<std::string> scene;    // none: the built-in box room
  int gltf_scene = -1;                 // scene::LoadOptions::scene
  context::ContextOptions context;
  std::optional<std::string> out;  // none: frame.png / frame.exr
  bool timings = false;
  int repeat = 1;
  SequenceOptions sequence;  // --velocity-sweep, --pan (with --repeat's frame count)
  bool sky_reuse = false, no_sky_reuse = false;
};

// The image and render options of `terrell render`, bound to a.req.
void declare_render_request(CLI::App& app, RenderArgs& a) {
  using options::integer;
  using options::number;
  using options::vec;
  api::ImageRequest& image = a.req.image;
  api::RenderOptions& render = a.req.render;
  vec(app, "position", a.req.observer.position, "X,Y,Z", "observer position (m)");
  vec(app, "orientation", a.req.observer.orientation, "X,Y,Z,W",
      "observer orientation, a unit quaternion, camera -> world");
  vec(app, "look-at", a.req.observer.look_at, "X,Y,Z", "point looked at (not with orientation)");
  vec(app, "up", a.req.observer.up, "X,Y,Z", "up direction with --look-at (default +Y)");
  vec(app, "velocity", a.velocity, "BX,BY,BZ", "observer velocity / c (default: see below)");
  number(app, "time", a.req.observer.time, "T",
         "observer's world time, metres of light travel (moving bodies)");
  options::values(app, "motion", "NODE=UX,UY,UZ",
                  "node NODE (name or index) moves with velocity u / c (repeatable)",
                  [&a](const std::string& v) -> Status {
                    auto m = parse_motion(v);
                    if (!m) return m.error();
                    a.req.motions.push_back(std::move(*m));
                    return {};
                  });
  integer(app, "width", image.width, -kAnyInt, kAnyInt, "image width (pixels)");
  integer(app, "height", image.height, -kAnyInt, kAnyInt, "image height (pixels)");
  number(app, "fov-y", image.fov_y, "DEG",
         "vertical field of view (default: scene camera's, or 90)");
  options::choice(app, "format", image.format, api::parse_format, "png|exr",
                  "output format (default: --out's extension, else png)");
  options::choice(app, "method", render.method, pipeline::parse_method,
                  "sphere|cubemap|exact|polygon|plain", "how the relativistic view is made");
  integer(app, "face-size", render.face_size, -kAnyInt, kAnyInt, "cube face size (0: automatic)");
  integer(app, "tessellation", render.tessellation, -kAnyInt, kAnyInt,
          "sphere tessellation (0: default)");
  integer(app, "polygon-subdivision", render.polygon_subdivision, -kAnyInt, kAnyInt,
          "method polygon: triangles split into 4^N, N in [0, 4]");
  options::flag(app, "doppler", render.effects.doppler, "Doppler colour shift");
  options::flag(app, "searchlight", render.effects.searchlight, "searchlight (brightness) effect");
  number(app, "illuminant-k", render.illuminant_k, "K", "colour temperature of the lights (K)");
  options::choice(app, "projection", image.projection, physics::parse_projection,
                  "perspective|equirect|fisheye", "image projection");
  number(app, "exposure", image.exposure, "EV", "exposure (PNG)");
  options::choice(app, "tonemap", image.tonemap, pipeline::parse_tonemap, "clamp|reinhard|aces",
                  "tone mapping (PNG)");
  options::flag(app, "doppler-channel", image.doppler_channel, "EXR: a fifth channel, D");
  options::value(app, "png-level", "0-9", "PNG zlib level (1: fast, 9: smallest)",
                 [&image](const std::string& v) -> Status {
                   auto n = options::parse_numbers("png-level", v, 1);
                   if (!n) return n.error();
                   const double level = (*n)[0];
                   if (level != std::floor(level) || level < 0 || level > 9) {
                     return Error{ErrorCode::invalid_argument,
                                  "--png-level: must be an integer in [0, 9]", "png-level"};
                   }
                   image.png_level = static_cast<int>(level);
                   return {};
                 })
      ->default_str(std::to_string(image.png_level));
  options::text(app, "exr-compression", image.exr_compression,
                "none|rle|zip|zips|piz|pxr24|b44|b44a|dwaa|dwab", "EXR compression")
      ->default_str(image.exr_compression);
  options::value(app, "background", "SPEC",
                 "color:r,g,b | stars[:count[:seed[:brightness]]] | env:FILE",
                 [&a](const std::string& v) -> Status {
                   auto bg = parse_background(v);
                   if (!bg) return bg.error();
                   a.req.background = std::move(*bg);
                   return {};
                 });
}

void declare_render(CLI::App& app, RenderArgs& a) {
  app.name("terrell render");
  app.description("Renders one frame to a file (the default command).");
  app.footer(std::string(kRenderNotes) + exit_codes_help() + "\n");
  options::text(app, "scene", a.scene, "FILE", ".gltf (data: URIs or files beside it) or .glb");
  options::integer(app, "gltf-scene", a.gltf_scene, -kAnyInt, kAnyInt,
                   "which glTF scene (default: the file's)")
      ->default_str("");
  declare_render_request(app, a);
  options::gl_context(app, a.context);
  options::text(app, "out", a.out, "FILE", "output file (default frame.png / frame.exr)");
  options::flag(app, "timings", a.timings, "per-stage times (ms) as JSON on stdout");
  options::integer(app, "repeat", a.repeat, 1, 100000, "render N times (timings: medians)");
  options::value(app, "velocity-sweep", "B0:B1",
                 "with --repeat N: N frames, speed B0 to B1 (by rapidity) along --velocity",
                 [&a](const std::string& v) -> Status {
                   auto sweep = parse_sweep(v);
                   if (!sweep) return sweep.error();
                   a.sequence.beta0 = sweep->first;
                   a.sequence.beta1 = sweep->second;
                   return {};
                 });
  options::number(app, "pan", a.sequence.pan_deg, "DEG",
                  "with --repeat N: N frames, the view turned DEG about +Y in all");
  options::flag(app, "sky-reuse", a.sky_reuse,
                "keep the rest-frame sky between --repeat frames (the default for sequences)");
  options::flag(app, "no-sky-reuse", a.no_sky_reuse, "render every frame fresh (no sky cache)");
}

// The defaults that depend on other options, then the request's validation, naming options.
Status complete_request(const CLI::App& app, RenderArgs& a) {
  api::RenderRequest& req = a.req;
  if (req.image.projection == physics::Projection::equirect && app.count("--height") == 0) {
    if (app.count("--width") == 0) req.image.width = 1024;
    req.image.height = std::max(1, req.image.width / 2);
  }
  if (a.out) {
    const std::optional<api::ImageFormat> given =
        app.count("--format") ? std::optional(req.image.format) : std::nullopt;
    auto format = output_format(*a.out, given);
    if (!format) return format.error();
    req.image.format = *format;
  }
  if (a.sky_reuse && a.no_sky_reuse) {
    return make_error(ErrorCode::invalid_argument, "--sky-reuse and --no-sky-reuse disagree",
                      "sky-reuse");
  }
  req.render.sky_reuse = a.sky_reuse || (a.sequence.active() && !a.no_sky_reuse);
  // The demo default: the box room at beta = 0.9 toward its far wall.
  req.observer.velocity =
      a.velocity.value_or(a.scene ? glm::dvec3(0.0) : glm::dvec3(0.0, 0.0, -0.9));
  if (auto st = api::validate(req); !st) {
    Error e = st.error();
    // Name the CLI option rather than the API field.
    static const std::map<std::string, std::string> kOption = {
        {"observer.velocity", "--velocity"},
        {"observer.time", "--time"},
        {"scene.motions", "--motion"},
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
    if (auto it = kOption.find(e.field); it != kOption.end()) {
      e.message = it->second + ": " + e.message;
    } else if (e.field.rfind("scene.motions", 0) == 0) {
      e.message = "--motion: " + e.message;
    }
    return e;
  }
  return {};
}

// --scene's file (and the files it names), else the box room.
Result<scene::Scene> load_scene(const RenderArgs& a) {
  if (!a.scene) return scene::make_box_room();
  auto files = read_scene_files(*a.scene);
  if (!files) return Error{files.error().code, "--scene: " + files.error().message, "scene"};
  scene::LoadOptions lo;
  lo.main_file = files->main_file;
  lo.scene = a.gltf_scene;
  auto loaded = scene::load_gltf(files->files, lo);
  if (!loaded) {
    Error e = loaded.error();
    e.message =
        "--scene " + *a.scene + ": " + e.message + (e.field.empty() ? "" : " (at " + e.field + ")");
    return e;
  }
  for (const auto& w : loaded->warnings) std::cerr << "terrell: warning: " << w << "\n";
  return std::move(*loaded);
}

// --out's name for frame k of a sequence: "frame.png" -> "frame_007.png".
std::string sequence_path(const std::string& path, int k) {
  char n[16];
  std::snprintf(n, sizeof n, "_%03d", k);
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + n;
  return path.substr(0, dot) + n + path.substr(dot);
}

// A sequence (--velocity-sweep, --pan): --repeat frames, each written to its own file; with
// --timings, a JSON line per frame (its speed, turn, stage times and tiles).
int render_sequence(const RenderArgs& a, const scene::Scene& scene, pipeline::Renderer& renderer,
                    const pipeline::UploadedScene& gpu, const std::string& path) {
  auto resolved = api::resolve_view(a.req, scene);
  if (!resolved) return fail(resolved.error());
  SequenceOptions seq = a.sequence;
  seq.frames = a.repeat;
  for (int k = 0; k < a.repeat; ++k) {
    const api::RenderRequest req = sequence_frame(a.req, *resolved, seq, k);
    auto out = render_to_image(renderer, gpu, req);
    if (!out) return fail(out.error());
    const std::string file = sequence_path(path, k);
    if (auto st = write_file(file, out->bytes.data(), out->bytes.size(), false); !st) {
      return fail(make_error(st.error().code, "--out " + file + ": " + st.error().message, "out"));
    }
    if (a.timings) {
      nlohmann::ordered_json j;
      j["frame"] = k;
      j["beta"] = glm::length(req.observer.velocity);
      j["pan_deg"] = seq.pan_deg * k / a.repeat;
      j["timings"] = api::timings_to_json(out->timings);
      j["tiles"] = api::tiles_to_json(out->tiles);
      std::cout << j.dump() << std::endl;
    }
  }
  if (!a.timings) {
    std::cerr << "terrell: wrote " << a.repeat << " frames, " << sequence_path(path, 0) << " to "
              << sequence_path(path, a.repeat - 1) << "\n";
  }
  return 0;
}

// Renders the frame --repeat times and writes it (and the timings) out.
int render_and_write(const RenderArgs& a, const scene::Scene& scene) {
  const std::string path =
      a.out.value_or(std::string("frame.") + api::to_string(a.req.image.format));
  if (auto st = check_output_path(path); !st) return fail(st.error());
  auto ctx = context::create_context(a.context);
  if (!ctx) return fail(ctx.error());
  auto gpu = pipeline::UploadedScene::upload(**ctx, scene);
  if (!gpu) return fail(gpu.error());
  auto renderer = pipeline::Renderer::create(**ctx);
  if (!renderer) return fail(renderer.error());
  if (a.sequence.active()) return render_sequence(a, scene, *renderer, *gpu, path);
  auto out = render_to_image(*renderer, *gpu, a.req);
  if (!out) return fail(out.error());
  std::vector<pipeline::StageTimings> runs;
  for (int i = 1; i < a.repeat; ++i) {
    auto again = render_to_image(*renderer, *gpu, a.req);
    if (!again) return fail(again.error());
    runs.push_back(again->timings);
    out->tiles = again->tiles;
  }
  if (!runs.empty()) out->timings = median_timings(runs);
  if (auto st = write_file(path, out->bytes.data(), out->bytes.size(), false); !st) {
    return fail(make_error(st.error().code, "--out " + path + ": " + st.error().message, "out"));
  }
  if (a.timings) {
    nlohmann::ordered_json j = api::timings_to_json(out->timings);
    j["tiles"] = api::tiles_to_json(out->tiles);  // of the last frame
    std::cout << j.dump() << std::endl;
  } else {
    std::cerr << "terrell: wrote " << path << " (" << out->view.width << "x" << out->view.height
              << ", " << out->bytes.size() << " bytes)\n";
  }
  return 0;
}

int cmd_render(int argc, char** argv, int first) {
  RenderArgs a;
  CLI::App app;
  declare_render(app, a);
  if (auto done = parse_command(app, argc, argv, first)) return *done;
  if (auto st = complete_request(app, a); !st) return fail(st.error());
  auto scene = load_scene(a);
  if (!scene) return fail(scene.error());
  return render_and_write(a, *scene);
}

int cmd_batch(int argc, char** argv) { return run_batch_cli(argc, argv, 2); }

// The commands, in the order `terrell --help` shows them.
struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  std::string (*help)();
};

const Command kCommands[] = {
    {"render", [](int argc, char** argv) { return cmd_render(argc, argv, 2); },
     [] { return help_of(declare_render); }},
    {"info", cmd_info, [] { return help_of(declare_info); }},
    {"serve", cmd_serve, serve_help},
    {"batch", cmd_batch, batch_usage},
    {"compare", cmd_compare, [] { return help_of(declare_compare); }},
    {"healthcheck", cmd_healthcheck, [] { return help_of(declare_healthcheck); }},
};

std::string cli_help() {
  std::string text = kIntro;
  for (const Command& c : kCommands) {
    std::string help = c.help();
    while (!help.empty() && help.back() == '\n') help.pop_back();
    text += "\n" + help + "\n";
  }
  return text;
}

}  // namespace

int run_cli(int argc, char** argv) {
  if (argc < 2) return cmd_render(argc, argv, 1);
  const std::string cmd = argv[1];
  for (const Command& c : kCommands) {
    if (cmd == c.name) return c.run(argc, argv);
  }
  // For the crash-report test only (tests/e2e/reliability_test.cpp): dies of SIGSEGV.
  if (cmd == "crash-report-test") {
    std::raise(SIGSEGV);
    return 70;
  }
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << cli_help();
    return 0;
  }
  std::cerr << "terrell: unknown command '" << cmd << "'\n" << kIntro;
  return 2;
}

}  // namespace terrell::service
