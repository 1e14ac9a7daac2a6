// Terrell service: `terrell batch`, a batch rendered locally in shards (see batch_cli.h).
#include "service/batch_cli.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/batch_request_json.h"
#include "api/timings_json.h"
#include "renderer/context/context.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"
#include "service/exit_codes.h"
#include "service/file_io.h"
#include "service/options.h"
#include "service/progress.h"
#include "service/render_job.h"
#include "service/scene_files.h"

namespace terrell::service {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

const char* const kBatchNotes =
    R"(FILE is a batch as POST /v1/batches takes it (JSON). Frames k with k % n == i are rendered
(default --shard 0/1: all), in order, to DIR/frame_000000.png (or .exr); frames already in DIR
are skipped, so a restarted job resumes. --scene renders the frames in a .gltf/.glb from disk
instead of the file's scene. Per-frame timings: DIR/timings_shard_<i>_of_<n>.json.
Progress goes to stderr: a bar on a terminal, else a line every 5 s.
)";

// The largest batch FILE read: a scene inlined as base64 may be 256 MiB decoded.
constexpr std::uint64_t kMaxBatchFileBytes = 512u << 20;

int fail(int code, const std::string& message) {
  std::cerr << "terrell batch: error: " << message << "\n";
  return code;
}

std::string describe(const Error& e) {
  if (e.field.empty() || e.message.find(e.field) != std::string::npos) return e.message;
  return e.message + " (at " + e.field + ")";
}

struct Options {
  std::string file;
  std::string out;
  Shard shard;
  std::optional<std::string> scene;
  context::ContextOptions context;
  bool help = false;
};

// The options of `terrell batch`, bound to o's fields; each may be given once.
void declare_options(CLI::App& app, Options& o) {
  app.name("terrell batch");
  app.description("A batch rendered locally in shards, without the HTTP service.");
  app.footer(std::string(kBatchNotes) + exit_codes_help() + "\n");
  options::argument(app, "FILE", o.file, "the batch (JSON, a POST /v1/batches body)");
  options::value(app, "out", "DIR", "folder of the frames (required)",
                 [&o](const std::string& v) -> Status {
                   if (v.empty()) {
                     return make_error(ErrorCode::invalid_argument, "--out needs a folder", "out");
                   }
                   o.out = v;
                   return {};
                 });
  options::value(app, "shard", "i/n", "render the frames k with k % n == i",
                 [&o](const std::string& v) -> Status {
                   auto s = parse_shard(v);
                   if (!s) return s.error();
                   o.shard = *s;
                   return {};
                 })
      ->default_str("0/1");
  options::text(app, "scene", o.scene, "SCENE_FILE", "a .gltf/.glb instead of the file's scene");
  options::gl_context(app, o.context);
  for (CLI::Option* opt : app.get_options()) {
    if (opt != app.get_help_ptr()) opt->multi_option_policy(CLI::MultiOptionPolicy::Throw);
  }
}

Result<Options> parse_args(int argc, char** argv, int first) {
  Options o;
  CLI::App app;
  declare_options(app, o);
  auto parsed = options::parse(app, argc, argv, first);
  if (!parsed) return parsed.error();
  if (*parsed == options::Parsed::help) {
    o.help = true;
    return o;
  }
  if (app.count("FILE") == 0) {
    return make_error(ErrorCode::invalid_argument, "the batch FILE is missing", "FILE");
  }
  if (o.out.empty()) return make_error(ErrorCode::invalid_argument, "--out DIR is required", "out");
  return o;
}

// A whole file the user named (read_regular_file: never blocks, bounded).
Result<std::string> read_text(const fs::path& path) {
  auto bytes = read_regular_file(path, kMaxBatchFileBytes);
  if (!bytes) return bytes.error();
  return std::string(bytes->begin(), bytes->end());
}

std::string frame_file(std::size_t n, api::ImageFormat format) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.%s", n, api::to_string(format));
  return buf;
}

struct FrameTimings {
  pipeline::StageTimings timings;
  double wall_ms = 0.0;  // render_to_image as this process saw it
};

// The shard's timings file: every frame of this shard that has them (a restarted shard keeps
// those of the frames it rendered before) with the observer's world time (and a timed path's
// proper time), plus totals.
Status write_timings(const fs::path& path, const Shard& shard, const api::BatchBody& body,
                     const std::map<std::size_t, FrameTimings>& timings) {
  const std::size_t frames_total = body.frames.size();
  ojson frames = ojson::array();
  pipeline::StageTimings sum;
  for (const auto& [n, t] : timings) {
    ojson f;
    f["frame"] = n;
    if (n < frames_total) {
      const api::ObserverRequest& observer = body.frames[n].observer;
      f["time"] = observer.time;
      if (observer.proper_time) f["proper_time"] = *observer.proper_time;
    }
    f["wall_ms"] = t.wall_ms;
    f["timings"] = api::timings_to_json(t.timings);
    frames.push_back(std::move(f));
    sum += t.timings;
  }
  ojson j;
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  j["frames_total"] = frames_total;
  j["frames"] = std::move(frames);
  j["totals"] = api::timings_to_json(sum);
  const std::string text = j.dump(2) + "\n";
  return write_file_atomic(path, text, true);
}

// Timings of an earlier run of this shard, for frames whose images are present.
std::map<std::size_t, FrameTimings> read_timings(const fs::path& path) {
  std::map<std::size_t, FrameTimings> out;
  const auto text = read_text(path);
  if (!text) return out;  // none yet, or unreadable: start the timings afresh
  try {
    const auto j = nlohmann::json::parse(*text);
    for (const auto& f : j.at("frames")) {
      FrameTimings t;
      t.timings = api::timings_from_json(f.at("timings"));
      t.wall_ms = f.value("wall_ms", 0.0);
      out[f.at("frame").get<std::size_t>()] = t;
    }
  } catch (const std::exception&) {
    out.clear();  // unreadable: start the timings afresh (the frames stay)
  }
  return out;
}

// The scene of the batch: --scene's file, the FILE's own, or the box room. On failure, the
// exit code (the error is printed).
std::optional<int> load_batch_scene(const Options& o, const api::BatchBody& body,
                                    scene::Scene& scene) {
  if (o.scene) {
    auto files = read_scene_files(*o.scene);
    if (!files) return fail(exit_code_for(files.error()), "--scene: " + describe(files.error()));
    scene::LoadOptions lo;
    lo.main_file = files->main_file;
    auto loaded = scene::load_gltf(files->files, lo);
    if (!loaded) return fail(kExitInput, "--scene " + *o.scene + ": " + describe(loaded.error()));
    scene = std::move(*loaded);
  } else if (body.scene.kind == api::SceneSpec::Kind::files) {
    scene::LoadOptions lo;
    lo.main_file = body.scene.main_file;
    auto loaded = scene::load_gltf(body.scene.files, lo);
    if (!loaded) return fail(kExitInput, o.file + ": scene: " + describe(loaded.error()));
    scene = std::move(*loaded);
  } else {
    scene = scene::make_box_room();
  }
  for (const auto& w : scene.warnings) std::cerr << "terrell batch: warning: " << w << "\n";
  return std::nullopt;
}

// Renders the frames `todo` of the shard into --out, with progress on stderr; the exit code.
int render_shard(const Options& o, const api::BatchBody& body, const scene::Scene& scene,
                 const std::vector<std::size_t>& todo, const fs::path& timings_path,
                 std::map<std::size_t, FrameTimings>& timings) {
  // GL: one context, one upload, one renderer for the whole shard.
  auto ctx = context::create_context(o.context);
  if (!ctx) return fail(kExitGl, "cannot create a GL context: " + describe(ctx.error()));
  auto gpu = pipeline::UploadedScene::upload(**ctx, scene);
  if (!gpu) return fail(exit_code_for(gpu.error()), "scene upload: " + describe(gpu.error()));
  auto renderer = pipeline::Renderer::create(**ctx);
  if (!renderer) return fail(kExitGl, describe(renderer.error()));

  const fs::path out_dir(o.out);
  const auto start = std::chrono::steady_clock::now();
  Progress progress(std::cerr, stderr_is_terminal(), "terrell batch", todo.size(), start);
  auto last_write = start;
  for (std::size_t i = 0; i < todo.size(); ++i) {
    const std::size_t n = todo[i];
    const auto& request = body.frames[n];
    const auto t0 = std::chrono::steady_clock::now();
    auto image = render_to_image(*renderer, *gpu, request);
    if (!image) {
      progress.finish();
      return fail(exit_code_for(image.error()),
                  "frame " + std::to_string(n) + ": " + describe(image.error()));
    }
    const auto t1 = std::chrono::steady_clock::now();
    const fs::path path = out_dir / frame_file(n, request.image.format);
    if (auto st = write_file_atomic(path, image->bytes.data(), image->bytes.size(), true); !st) {
      progress.finish();
      return fail(kExitIo, "--out: " + path.string() + ": " + st.error().message);
    }
    timings[n] =
        FrameTimings{image->timings, std::chrono::duration<double, std::milli>(t1 - t0).count()};
    // The timings file is rewritten at most once a second (and at the end): cheap on long runs.
    const bool last = i + 1 == todo.size();
    if (last || std::chrono::steady_clock::now() - last_write > std::chrono::seconds(1)) {
      if (auto st = write_timings(timings_path, o.shard, body, timings); !st) {
        progress.finish();
        return fail(kExitIo, "--out: " + st.error().message);
      }
      last_write = std::chrono::steady_clock::now();
    }
    progress.update(i + 1);
  }
  progress.finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char rate[64];
  std::snprintf(rate, sizeof rate, " in %.1f s (%.2f frames/s)", seconds,
                static_cast<double>(todo.size()) / std::max(seconds, 1e-9));
  std::cerr << "terrell batch: wrote " << todo.size() << " frames to " << o.out << rate << "\n";
  return 0;
}

}  // namespace

std::string batch_usage() {
  Options o;
  CLI::App app;
  declare_options(app, o);
  return options::help(app);
}

int run_batch_cli(int argc, char** argv, int first_arg) {
  auto parsed = parse_args(argc, argv, first_arg);
  if (!parsed) return fail(kExitArgs, describe(parsed.error()) + " (see terrell batch --help)");
  const Options& o = *parsed;
  if (o.help) {
    std::cout << batch_usage();
    return 0;
  }

  // The batch.
  const auto text = read_text(o.file);
  if (!text) {
    return fail(exit_code_for(text.error()),
                "the batch FILE '" + o.file + "' " + text.error().message);
  }
  bool malformed = false;
  auto body = api::parse_batch_json(*text, api::JsonLimits{}, &malformed);
  if (!body) return fail(kExitInput, o.file + ": " + describe(body.error()));
  if (body->frames.empty()) return fail(kExitInput, o.file + ": the batch has no frames");
  for (std::size_t n = 0; n < body->frames.size(); ++n) {
    if (auto st = api::validate(body->frames[n]); !st) {
      return fail(kExitInput,
                  o.file + ": frames[" + std::to_string(n) + "]: " + describe(st.error()));
    }
  }

  if (!o.scene && body->scene.kind == api::SceneSpec::Kind::id) {
    return fail(kExitInput, o.file + ": the scene is a stored id ('" + body->scene.id +
                                "'), which only the service knows: give the file with --scene");
  }

  // The output folder, and what is already there.
  const fs::path out_dir(o.out);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir, ec)) {
    return fail(kExitIo, "--out: cannot create the folder '" + o.out + "'" +
                             (ec ? ": " + ec.message() : std::string()));
  }
  std::vector<std::size_t> todo;
  std::size_t shard_frames = 0;
  for (std::size_t n = 0; n < body->frames.size(); ++n) {
    if (!in_shard(n, o.shard)) continue;
    ++shard_frames;
    if (!fs::exists(out_dir / frame_file(n, body->frames[n].image.format), ec)) todo.push_back(n);
  }
  const fs::path timings_path = out_dir / ("timings_shard_" + std::to_string(o.shard.index) +
                                           "_of_" + std::to_string(o.shard.count) + ".json");
  std::map<std::size_t, FrameTimings> timings = read_timings(timings_path);
  for (auto it = timings.begin(); it != timings.end();) {
    const std::size_t n = it->first;
    const bool keep = n < body->frames.size() && in_shard(n, o.shard) &&
                      fs::exists(out_dir / frame_file(n, body->frames[n].image.format), ec);
    it = keep ? std::next(it) : timings.erase(it);
  }
  std::cerr << "terrell batch: shard " << o.shard.index << "/" << o.shard.count << ": "
            << shard_frames << " of " << body->frames.size() << " frames, "
            << shard_frames - todo.size() << " already in " << o.out << "\n";
  if (todo.empty()) {
    if (auto st = write_timings(timings_path, o.shard, *body, timings); !st) {
      return fail(kExitIo, "--out: " + st.error().message);
    }
    return 0;
  }

  scene::Scene scene;
  if (auto code = load_batch_scene(o, *body, scene)) return *code;
  return render_shard(o, *body, scene, todo, timings_path, timings);
}

}  // namespace terrell::service
