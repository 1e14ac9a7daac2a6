// Terrell benchmark: the paper's Table 1 for the box room (frames per second at 512^2 and
// 1024^2, and the time portions normal rendering / frame -> texture / rest), for beta in
// {0, 0.5, 0.9, 0.99} looking forward, sideways and backward while moving along -Z toward the
// far wall; methods sphere (the paper's uniform faces with 32 x 32 cells and its GL 1.1 path,
// and the defaults), cubemap, exact, polygon and plain; each method's error against a
// high-resolution supersampled exact reference (section "methods"); ablations of each optimisation;
// scenes seen from outside with and without the scene footprint (section "footprint"); scaling
// against output size, face size and scene size; the relativistic overhead against plain.
// Medians over repeated frames after warm-up. Prints markdown and writes CSV; `--markdown FILE`
// also writes the whole run as a document (docs/benchmarks.md is one, markdown_report.h), and
// `--baseline OLD_BENCH` runs an older terrell_bench alternately with this one and adds the
// rows side by side (side_by_side.h). Not a test (ctest does not run it).
//
//   build-perf/tests/terrell_bench --quick            # ~5 minutes on 2 cores, llvmpipe
//   build-perf/tests/terrell_bench --frames 15 --csv table1.csv --scenes ../shared/scenes
//   build/tests/terrell_bench --quick --markdown docs/benchmarks.md
//   build/tests/terrell_bench --only table1,footprint --baseline /tmp/old/terrell_bench
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "renderer/context/context.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"
#include "tests/bench/http_bench.h"
#include "tests/bench/markdown_report.h"
#include "tests/bench/median.h"
#include "tests/bench/sequence_bench.h"
#include "tests/bench/side_by_side.h"

namespace {

using namespace terrell;
using bench::median;

const char* const kSections[] = {"table1",  "methods",   "ablation", "footprint",
                                 "scaling", "sequences", "http",     "moving"};

struct Options {
  int frames = 9;
  int warmup = 2;
  bool quick = false;
  std::string csv = "terrell_bench.csv";
  std::string scenes_dir;         // corpus scenes for the scene-size rows (optional)
  std::vector<std::string> only;  // run only these sections (kSections; empty: all)
  bool sphere_only = false;       // table1: method sphere (paper and default) and plain only
  std::string markdown;           // --markdown: the document to write
  std::string baseline;           // --baseline: the older terrell_bench to run side by side
  std::string baseline_env;       // --baseline-env: KEY=VALUE lines the baseline runs with
  std::vector<std::string> baseline_vars;  // ... as read
  int rounds = 3;                          // side by side: rounds of each binary, alternating
  std::vector<std::string> forwarded;      // the options the baseline runs with too
  std::string terrell = TERRELL_BINARY;    // --terrell: the service the http section runs
};

struct Config {
  std::string name;
  pipeline::RenderSettings settings;
  bool paper_faces = false;  // face_size = output size (the paper's uniform faces)
};

pipeline::RenderSettings paper_settings() {
  pipeline::RenderSettings s;
  s.tessellation = 32;
  s.footprint = false;
  s.transfer = pipeline::FaceTransfer::copy;
  s.sphere_arrays = pipeline::SphereArrays::client;
  return s;
}

struct Row {
  std::string section, scene, config, look;
  int size = 0;
  double beta = 0.0;
  int face_size = 0;  // largest face edge
  int faces = 0;      // faces rendered
  int tiles = 0;      // layout atlas: tiles rendered (0: one texture per face)
  double mtexels = 0.0;
  long long triangles = 0;
  double faces_render = 0, faces_transfer = 0, sphere = 0, readback = 0, encode = 0;
  double render = 0;  // median of per-frame (faces_render + faces_transfer + sphere + readback)
  double total = 0;   // median of per-frame render + encode
  // Section "methods": against the exact reference (high-resolution faces, supersampled).
  bool has_error = false;
  double psnr_db = 0.0;
  int max_diff = 0;
};

glm::dquat look_orientation(const std::string& look) {
  // Motion is fixed along -Z; the camera turns about +Y: sideways looks along -X.
  const double angle = look == "forward" ? 0.0 : look == "sideways" ? 90.0 : 180.0;
  return glm::angleAxis(glm::radians(angle), glm::dvec3(0, 1, 0));
}

// The console output; the tables are also kept, with a line saying what their numbers are, for
// the markdown document.
class Output {
 public:
  explicit Output(bench::MarkdownReport& report) : report_(report) {}

  void heading(const std::string& title, const std::string& note) {
    std::printf("\n### %s\n\n", title.c_str());
    report_.section(title, note);
  }
  [[gnu::format(printf, 2, 3)]] void header(const char* format, ...) {
    va_list args;
    va_start(args, format);
    const std::string text = vformat(format, args);
    va_end(args);
    std::fputs(text.c_str(), stdout);
    report_.header_lines(text);
  }
  [[gnu::format(printf, 2, 3)]] void row(const char* format, ...) {
    va_list args;
    va_start(args, format);
    const std::string text = vformat(format, args);
    va_end(args);
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
    report_.row(text);
  }

 private:
  static std::string vformat(const char* format, va_list args) {
    va_list copy;
    va_copy(copy, args);
    const int n = std::vsnprintf(nullptr, 0, format, copy);
    va_end(copy);
    std::string s(static_cast<std::size_t>(std::max(0, n)) + 1, '\0');
    std::vsnprintf(s.data(), s.size(), format, args);
    s.resize(static_cast<std::size_t>(std::max(0, n)));
    return s;
  }
  bench::MarkdownReport& report_;
};

class Bench {
 public:
  Bench(const Options& o, pipeline::Renderer& r, Output& out) : o_(o), r_(r), out_(out) {}

  // The view of a run: the box room's eye, or outside a corpus scene's bounds on +Z.
  static pipeline::View view_for(const std::string& scene_name,
                                 const pipeline::UploadedScene& uploaded, int size, double beta,
                                 const std::string& look) {
    pipeline::View v;
    v.position = glm::dvec3(scene::kBoxRoomEyeX, scene::kBoxRoomEyeY, scene::kBoxRoomEyeZ);
    if (scene_name.rfind("box_room", 0) != 0) {
      // Corpus scenes: from +Z outside the bounds, framing the bounding sphere.
      const auto& b = uploaded.scene().bounds;
      v.position = glm::dvec3(b.center()) +
                   glm::dvec3(0.0, 0.0, 1.6 * static_cast<double>(std::max(0.01f, b.radius())));
    }
    v.orientation = look_orientation(look);
    v.velocity = glm::dvec3(0, 0, -beta);
    v.width = v.height = size;
    return v;
  }

  // Measures one configuration; with `reference`, also its error against it.
  bool run(const std::string& section, const std::string& scene_name,
           const pipeline::UploadedScene& uploaded, const Config& c, int size, double beta,
           const std::string& look, const image::Image8* reference = nullptr) {
    const pipeline::View v = view_for(scene_name, uploaded, size, beta, look);
    pipeline::RenderSettings s = c.settings;
    if (c.paper_faces) s.face_size = size;
    std::vector<double> fr, ft, sp, rb, en, rend, tot;
    pipeline::Frame last;
    for (int i = 0; i < o_.warmup + o_.frames; ++i) {
      auto frame = r_.render(uploaded.gpu(), v, s);
      if (!frame) {
        std::cerr << "terrell_bench: " << frame.error().message << "\n";
        return false;
      }
      const auto t0 = std::chrono::steady_clock::now();
      auto png = image::encode_png(frame->srgb);
      const double encode =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (!png) return false;
      if (i < o_.warmup) continue;
      const auto& t = frame->timings;
      fr.push_back(t.faces_render);
      ft.push_back(t.faces_transfer);
      sp.push_back(t.sphere);
      rb.push_back(t.readback);
      en.push_back(encode);
      const double render = t.faces_render + t.faces_transfer + t.sphere + t.readback;
      rend.push_back(render);
      tot.push_back(render + encode);
      last = std::move(*frame);
    }
    Row row;
    row.section = section;
    row.scene = scene_name;
    row.config = c.name;
    row.look = look;
    row.size = size;
    row.beta = beta;
    row.face_size = last.face_size;
    row.faces = last.faces_rendered;
    row.tiles = last.tiles_rendered;
    row.mtexels = static_cast<double>(last.texels_rendered) * 1e-6;
    row.triangles = static_cast<long long>(uploaded.scene().stats.triangles);
    row.faces_render = median(fr);
    row.faces_transfer = median(ft);
    row.sphere = median(sp);
    row.readback = median(rb);
    row.encode = median(en);
    row.render = median(rend);
    row.total = median(tot);
    if (reference != nullptr) {
      const image::Comparison cmp = image::compare(last.srgb, *reference);
      row.has_error = true;
      row.psnr_db = cmp.psnr_db;
      row.max_diff = cmp.max_abs_diff;
    }
    rows_.push_back(row);
    if (reference != nullptr) {
      print_error(row);
    } else {
      print(row);
    }
    return true;
  }

  void error_header(const std::string& title, const std::string& note) {
    out_.heading(title, note);
    out_.header(
        "| scene | method | output | beta | PSNR vs exact reference (dB) | max pixel error (of "
        "255) | render ms | fps (render) |\n|---|---|---|---|---|---|---|---|\n");
  }

  void print_error(const Row& r) {
    out_.row("| %s | %s | %d² | %s | %.2f | %d | %.1f | %.1f |\n", r.scene.c_str(),
             r.config.c_str(), r.size, fmt(r.beta).c_str(), r.psnr_db, r.max_diff, r.render,
             1000.0 / r.render);
  }

  void header(const std::string& title, const std::string& note) {
    out_.heading(title, note);
    out_.header(
        "| scene | config | output | beta | look | faces (tiles) | largest face | Mtexels | "
        "faces_render | "
        "faces_transfer | rest (sphere+readback+encode) | sphere | readback | encode | render "
        "ms | fps (render) | fps (with encode) |\n");
    out_.header("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  }

  void print(const Row& r) {
    const bool plain = r.config == "plain";
    auto pct = [&](double x) { return r.total > 0 ? 100.0 * x / r.total : 0.0; };
    const double rest = r.sphere + r.readback + r.encode;
    out_.row(
        "| %s | %s | %d² | %s | %s | %s | %s | %s | %.1f (%.0f%%) | %.1f (%.0f%%) | %.1f (%.0f%%) "
        "| "
        "%.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n",
        r.scene.c_str(), r.config.c_str(), r.size, plain ? "-" : fmt(r.beta).c_str(),
        r.look.c_str(),
        plain         ? "-"
        : r.tiles > 0 ? (std::to_string(r.faces) + " (" + std::to_string(r.tiles) + ")").c_str()
                      : std::to_string(r.faces).c_str(),
        plain ? "-" : std::to_string(r.face_size).c_str(), plain ? "-" : fmt(r.mtexels).c_str(),
        r.faces_render, pct(r.faces_render), r.faces_transfer, pct(r.faces_transfer), rest,
        pct(rest), r.sphere, r.readback, r.encode, r.render, 1000.0 / r.render, 1000.0 / r.total);
  }

  const Row* find(const std::string& section, const std::string& config, int size, double beta,
                  const std::string& look, const std::string& scene_name = "box_room") const {
    for (const Row& r : rows_) {
      if (r.section == section && r.config == config && r.size == size && r.look == look &&
          r.scene == scene_name && (config == "plain" || r.beta == beta)) {
        return &r;
      }
    }
    return nullptr;
  }

  // The rows so far as CSV: the file --csv writes, and what the side-by-side table reads.
  std::string csv_text() const {
    std::ostringstream f;
    f << "section,scene,config,output,beta,look,faces,tiles,largest_face,mtexels,triangles,faces_"
         "render_"
         "ms,"
         "faces_transfer_ms,sphere_ms,readback_ms,encode_ms,render_ms,total_ms,fps_render,fps_"
         "total,psnr_db,max_diff\n";
    for (const Row& r : rows_) {
      f << r.section << ',' << csv_field(r.scene) << ',' << csv_field(r.config) << ',' << r.size
        << ',' << r.beta << ',' << r.look << ',' << r.faces << ',' << r.tiles << ',' << r.face_size
        << ',' << r.mtexels << ',' << r.triangles << ',' << r.faces_render << ','
        << r.faces_transfer << ',' << r.sphere << ',' << r.readback << ',' << r.encode << ','
        << r.render << ',' << r.total << ',' << 1000.0 / r.render << ',' << 1000.0 / r.total << ','
        << (r.has_error ? std::to_string(r.psnr_db) : "") << ','
        << (r.has_error ? std::to_string(r.max_diff) : "") << '\n';
    }
    return f.str();
  }

  bool write_csv() const {
    std::ofstream f(o_.csv);
    f << csv_text();
    return static_cast<bool>(f);
  }

  // Forgets the rows (each round of a side-by-side run has its own).
  void clear_rows() { rows_.clear(); }

 private:
  // A CSV field, quoted when it holds a comma or a quote (RFC 4180): config names have commas.
  static std::string csv_field(const std::string& v) {
    if (v.find_first_of(",\"") == std::string::npos) return v;
    std::string q = "\"";
    for (char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  }
  static std::string fmt(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
  }
  const Options& o_;
  pipeline::Renderer& r_;
  Output& out_;
  std::vector<Row> rows_;
};

// The box room with k nested copies of every instance, scaled about the eye (k x the
// triangles; the depth test rejects the hidden copies' fragments).
scene::Scene nested_box_room(int k) {
  scene::Scene s = scene::make_box_room();
  const std::size_t n = s.instances.size();
  const glm::vec3 eye(scene::kBoxRoomEyeX, scene::kBoxRoomEyeY, scene::kBoxRoomEyeZ);
  for (int c = 1; c < k; ++c) {
    const float scale = 1.0f + 0.01f * static_cast<float>(c);
    const glm::mat4 m = glm::translate(glm::mat4(1.0f), eye) *
                        glm::scale(glm::mat4(1.0f), glm::vec3(scale)) *
                        glm::translate(glm::mat4(1.0f), -eye);
    for (std::size_t i = 0; i < n; ++i) {
      scene::Instance inst = s.instances[i];
      inst.world = m * inst.world;
      s.instances.push_back(inst);
    }
  }
  s.bounds = scene::compute_bounds(s);
  scene::compute_stats(s);
  return s;
}

bool load_corpus(const std::string& dir, const std::string& name, scene::Scene& out) {
  namespace fs = std::filesystem;
  scene::FileSet files;
  std::string main;
  const fs::path root = fs::path(dir) / name;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string key = fs::relative(it->path(), root).generic_string();
    std::ifstream f(it->path(), std::ios::binary);
    auto& bytes = files[key];
    bytes.resize(static_cast<std::size_t>(fs::file_size(it->path())));
    f.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    const std::string ext = it->path().extension().string();
    if ((ext == ".gltf" || ext == ".glb") && (main.empty() || key.size() < main.size())) main = key;
  }
  if (main.empty()) return false;
  scene::LoadOptions lo;
  lo.main_file = main;
  auto s = scene::load_gltf(files, lo);
  if (!s) return false;
  out = std::move(*s);
  return true;
}

int usage() {
  std::cerr
      << "usage: terrell_bench [--quick] [--frames N] [--warmup N] [--csv FILE] [--scenes DIR]"
         " [--only table1|methods|ablation|footprint|scaling|sequences|http|moving[,...]] "
         "[--sphere-only]"
         " [--markdown FILE] [--baseline OLD_BENCH] [--baseline-env FILE] [--rounds N (at least "
         "3)] [--terrell BIN]\n"
         "  --markdown FILE with --only: the sections that ran replace theirs in FILE, the\n"
         "  others are kept (each section says when and how it ran)\n"
         "  --baseline-env FILE: the baseline (this binary when --baseline is not given) runs\n"
         "  with FILE's KEY=VALUE lines set, e.g. another Mesa (tests/tools/mesa-folder.sh)\n";
  return 2;
}

bool known_section(const std::string& s) {
  for (const char* k : kSections) {
    if (s == k) return true;
  }
  return false;
}

// False on a bad command line (the caller prints the usage).
bool parse_options(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--sphere-only") {
      o.sphere_only = true;
      o.forwarded.push_back(a);
    } else if (a == "--quick") {
      o.quick = true;
      o.frames = 5;
      o.warmup = 2;
      o.forwarded.push_back(a);
    } else if (a == "--frames" || a == "--warmup" || a == "--csv" || a == "--scenes" ||
               a == "--only" || a == "--markdown" || a == "--baseline" || a == "--rounds" ||
               a == "--baseline-env" || a == "--terrell") {
      const char* v = next();
      if (!v) return false;
      if (a == "--frames") o.frames = std::max(1, std::atoi(v));
      if (a == "--warmup") o.warmup = std::max(0, std::atoi(v));
      if (a == "--csv") o.csv = v;
      if (a == "--scenes") o.scenes_dir = v;
      if (a == "--markdown") o.markdown = v;
      if (a == "--baseline") o.baseline = v;
      if (a == "--baseline-env") o.baseline_env = v;
      if (a == "--terrell") o.terrell = v;
      if (a == "--rounds") o.rounds = std::atoi(v);
      if (a == "--only") {
        std::stringstream list(v);
        for (std::string s; std::getline(list, s, ',');) {
          if (!known_section(s)) return false;
          o.only.push_back(s);
        }
      }
      if (a == "--frames" || a == "--warmup" || a == "--scenes") {
        o.forwarded.insert(o.forwarded.end(), {a, v});
      }
    } else {
      return false;
    }
  }
  if (!o.baseline_env.empty()) {
    std::string error;
    if (!bench::read_env_file(o.baseline_env, o.baseline_vars, error)) {
      std::cerr << "terrell_bench: " << error << "\n";
      return false;
    }
    if (o.baseline.empty()) o.baseline = std::filesystem::read_symlink("/proc/self/exe").string();
  }
  return o.rounds >= 3;
}

std::string plural(int n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

// The line under each table saying what its numbers are.
std::string medians_note(const Options& o) {
  return "Medians per row over " + plural(o.frames, "frame") + " after " +
         plural(o.warmup, "warm-up frame") +
         "; times in ms (percentages of render + PNG encode), fps = 1000 / median ms.";
}

const char* const kLegend =
    "Box room unless a row names a scene: eye at the room camera, motion along −Z toward the far "
    "wall, the camera turned about +Y (sideways looks along −X); PNG level 1 encode measured in "
    "the same loop. \"paper\" = six N² faces (N = output size), 32² cells, `glCopyTexSubImage2D`, "
    "client arrays, all faces whole; \"default\" = the face atlas (tiles sized by the 1/D rule, "
    "unseen tiles skipped, rendered straight into the atlas), adaptive sphere in buffer objects. "
    "\"faces (tiles)\" = faces with a tile rendered (tiles rendered). Measured by other tools: "
    "the sphere's tessellation error in [design/tessellation.md](design/tessellation.md); the "
    "pyrender peer, the service under load and HTTP against the CLI in "
    "[measurements-service.md](measurements-service.md).\n";

// The configurations every section draws from.
struct Configs {
  Config paper{"sphere, paper (N² faces, 32² cells, copy, client arrays)", paper_settings(), true};
  Config deflt{"sphere, default", pipeline::RenderSettings{}, false};
  Config plain{"plain", pipeline::RenderSettings{}, false};
  std::vector<Config> others;  // the other methods, at their defaults

  Configs() {
    plain.settings.method = pipeline::Method::plain;
    for (pipeline::Method m :
         {pipeline::Method::cubemap, pipeline::Method::exact, pipeline::Method::polygon}) {
      Config c{pipeline::to_string(m), pipeline::RenderSettings{}, false};
      c.settings.method = m;
      others.push_back(c);
    }
  }
};

// One run of the sections asked for; `ok` turns false at the first row that fails, and the
// rows after it are skipped.
struct Suite {
  const Options& o;
  const context::Context& ctx;
  pipeline::Renderer& renderer;
  Bench& bench;
  const pipeline::UploadedScene& room;
  const Configs& c;
  bool ok = true;
  const std::vector<double> betas = {0.0, 0.5, 0.9, 0.99};
  const std::vector<std::string> looks = {"forward", "sideways", "backward"};

  bool want(const char* s) const {
    return o.only.empty() || std::find(o.only.begin(), o.only.end(), s) != o.only.end();
  }
};

// Corpus scenes by name from --scenes, after `first` (those not found are left out).
std::vector<std::pair<std::string, scene::Scene>> corpus_scenes(
    const Options& o, std::vector<std::pair<std::string, scene::Scene>> first,
    std::initializer_list<const char*> names) {
  if (!o.scenes_dir.empty()) {
    for (const char* name : names) {
      scene::Scene sc;
      if (load_corpus(o.scenes_dir, name, sc)) first.emplace_back(name, std::move(sc));
    }
  }
  return first;
}

void run_table1(Suite& s) {
  s.bench.header("Table 1: box room, motion along -Z", medians_note(s.o));
  for (int size : {512, 1024}) {
    for (const auto& look : s.looks) {
      for (double beta : s.betas) {
        s.ok = s.ok && s.bench.run("table1", "box_room", s.room, s.c.paper, size, beta, look);
        s.ok = s.ok && s.bench.run("table1", "box_room", s.room, s.c.deflt, size, beta, look);
        for (const Config& c : s.c.others) {
          if (s.o.sphere_only) break;
          s.ok = s.ok && s.bench.run("table1", "box_room", s.room, c, size, beta, look);
        }
      }
      s.ok = s.ok && s.bench.run("table1", "box_room", s.room, s.c.plain, size, 0.0, look);
    }
  }
}

// False when a scene or the reference cannot be rendered at all.
bool run_methods(Suite& s) {
  s.bench.error_header(
      "Methods against the exact reference (method exact, 2 face texels per output pixel, "
      "rendered at 2x and box-filtered), moving toward the scene",
      "PSNR and largest pixel error of each method's last frame against the reference; render "
      "ms: " +
          medians_note(s.o));
  std::vector<std::pair<std::string, scene::Scene>> first;
  first.emplace_back("box_room", scene::make_box_room());
  auto scenes =
      corpus_scenes(s.o, std::move(first), {"MetalRoughSpheresNoTextures", "OrientationTest"});
  std::vector<Config> methods = {s.c.deflt, s.c.paper};
  methods.insert(methods.end(), s.c.others.begin(), s.c.others.end());
  Config subdivided{"polygon, subdivided x64", pipeline::RenderSettings{}, false};
  subdivided.settings.method = pipeline::Method::polygon;
  subdivided.settings.polygon_subdivision = 3;
  methods.push_back(subdivided);
  const int size = 512;
  for (auto& [name, sc] : scenes) {
    auto g = pipeline::UploadedScene::upload(s.ctx, sc);
    if (!g) return false;
    for (double beta : {0.5, 0.9, 0.99}) {
      pipeline::RenderSettings ref_settings;
      ref_settings.method = pipeline::Method::exact;
      ref_settings.face_texels_per_pixel = 2.0;
      auto ref = s.renderer.render(g->gpu(), Bench::view_for(name, *g, 2 * size, beta, "forward"),
                                   ref_settings);
      if (!ref) {
        std::cerr << "terrell_bench: reference: " << ref.error().message << "\n";
        return false;
      }
      const image::Image8 reference = image::downsample(ref->srgb, 2);
      for (const Config& c : methods) {
        s.ok = s.ok && s.bench.run("methods", name, *g, c, size, beta, "forward", &reference);
      }
    }
  }
  return true;
}

void run_ablation(Suite& s) {
  s.bench.header(
      "Ablation: beta = 0.9 forward, one optimisation off (or changed) at a time (and the "
      "tiles' split at beta = 0.99)",
      medians_note(s.o));
  std::vector<Config> configs;
  configs.push_back(s.c.deflt);
  Config c = s.c.deflt;
  c.name = "default, faces layout (one texture per face)";
  c.settings.layout = pipeline::FaceLayout::faces;
  configs.push_back(c);
  c = s.c.deflt;
  c.name = "default, footprint off";
  c.settings.footprint = false;
  configs.push_back(c);
  c = s.c.deflt;
  c.name = "default, uniform tiles (T x T per face)";
  c.settings.atlas_split = pipeline::AtlasSplit::uniform;
  configs.push_back(c);
  const Config uniform_tiles = c;
  c = s.c.deflt;
  c.name = "default, atlas drawn as the sphere's triangles (adaptive cells)";
  c.settings.atlas_lookup = pipeline::AtlasLookup::triangles;
  configs.push_back(c);
  c.name = "default, atlas drawn as the sphere's triangles, client arrays";
  c.settings.sphere_arrays = pipeline::SphereArrays::client;
  configs.push_back(c);
  c = s.c.deflt;
  c.name = "default, copy transfer (the paper's glCopyTexSubImage2D)";
  c.settings.transfer = pipeline::FaceTransfer::copy;
  configs.push_back(c);
  c = s.c.deflt;
  c.name = "default, 0.5 texels/px";
  c.settings.face_texels_per_pixel = 0.5;
  configs.push_back(c);
  c = s.c.paper;
  c.name = "paper + footprint";
  c.settings.footprint = true;
  configs.push_back(c);
  c = s.c.paper;
  c.name = "paper + footprint + buffers + direct";
  c.settings.footprint = true;
  c.settings.sphere_arrays = pipeline::SphereArrays::buffers;
  c.settings.transfer = pipeline::FaceTransfer::direct;
  configs.push_back(c);
  configs.push_back(s.c.paper);
  for (int size : {512, 1024}) {
    for (const Config& k : configs)
      s.ok = s.ok && s.bench.run("ablation", "box_room", s.room, k, size, 0.9, "forward");
  }
  // Where the tiles' split matters most: the magnified rear of the sky at beta = 0.99.
  for (int size : {512, 1024}) {
    for (const Config* k : {&s.c.deflt, &uniform_tiles})
      s.ok = s.ok && s.bench.run("ablation", "box_room", s.room, *k, size, 0.99, "forward");
  }
}

// False when a scene cannot be uploaded.
bool run_footprint(Suite& s) {
  s.bench.header(
      "Scene footprint: scenes seen from outside their box, moving toward them (forward), "
      "with RenderSettings::scene_footprint (default) and without",
      medians_note(s.o));
  std::vector<std::pair<std::string, scene::Scene>> first;
  first.emplace_back("room_outside", scene::make_box_room());  // framed from outside
  auto scenes = corpus_scenes(s.o, std::move(first),
                              {"BoxTextured", "AlphaBlendModeTest", "MetalRoughSpheresNoTextures"});
  Config off = s.c.deflt;
  off.name = "default, scene footprint off";
  off.settings.scene_footprint = false;
  for (auto& [name, sc] : scenes) {
    auto g = pipeline::UploadedScene::upload(s.ctx, sc);
    if (!g) return false;
    for (int size : {512, 1024}) {
      for (double beta : s.betas) {
        s.ok = s.ok && s.bench.run("footprint", name, *g, s.c.deflt, size, beta, "forward");
        s.ok = s.ok && s.bench.run("footprint", name, *g, off, size, beta, "forward");
      }
    }
  }
  return true;
}

// False when a scene cannot be uploaded.
bool run_scaling(Suite& s) {
  s.bench.header("Scaling: output size (beta = 0.9 forward)", medians_note(s.o));
  const std::vector<int> sizes = s.o.quick ? std::vector<int>{256, 512, 1024, 2048}
                                           : std::vector<int>{256, 512, 768, 1024, 1536, 2048};
  for (int size : sizes) {
    s.ok = s.ok && s.bench.run("scale_output", "box_room", s.room, s.c.deflt, size, 0.9, "forward");
    s.ok = s.ok && s.bench.run("scale_output", "box_room", s.room, s.c.plain, size, 0.0, "forward");
  }
  s.bench.header("Scaling: face size (uniform faces, 32² cells, 512² output, beta = 0.9 forward)",
                 medians_note(s.o));
  for (int face : {128, 256, 512, 1024, 2048}) {
    Config c = s.c.paper;
    c.paper_faces = false;
    c.settings.face_size = face;
    c.name = "paper faces " + std::to_string(face) + "²";
    s.ok = s.ok && s.bench.run("scale_face", "box_room", s.room, c, 512, 0.9, "forward");
    c.settings.footprint = true;
    c.name = "paper faces " + std::to_string(face) + "² + footprint";
    s.ok = s.ok && s.bench.run("scale_face", "box_room", s.room, c, 512, 0.9, "forward");
  }
  s.bench.header("Scaling: scene size (512², beta = 0.9 forward; box room with k nested copies)",
                 medians_note(s.o));
  std::vector<std::pair<std::string, scene::Scene>> first;
  for (int k : {1, 4, 16}) first.emplace_back("box_room x" + std::to_string(k), nested_box_room(k));
  auto scenes =
      corpus_scenes(s.o, std::move(first),
                    {"MetalRoughSpheresNoTextures", "AlphaBlendModeTest", "OrientationTest"});
  for (auto& [name, sc] : scenes) {
    auto g = pipeline::UploadedScene::upload(s.ctx, sc);
    if (!g) return false;
    s.ok = s.ok && s.bench.run("scale_scene", name, *g, s.c.deflt, 512, 0.9, "forward");
    s.ok = s.ok && s.bench.run("scale_scene", name, *g, s.c.plain, 512, 0.0, "forward");
  }
  return true;
}

// Side by side, same run: relativistic frame vs Terrell's own plain frame.
void print_ratios(Suite& s, Output& out) {
  out.heading("Ratios (same run)",
              "Table 1's relativistic rows over its plain frame, medians of this run (ms).");
  out.header("| what | relativistic ms | plain ms | ratio |\n|---|---|---|---|\n");
  for (int size : {512, 1024}) {
    for (const Config* cfg : {&s.c.deflt, &s.c.paper}) {
      const Row* rel = s.bench.find("table1", cfg->name, size, 0.9, "forward");
      const Row* pl = s.bench.find("table1", "plain", size, 0.0, "forward");
      if (rel && pl) {
        out.row("| %s, %d², β = 0.9 forward, to readback | %.1f | %.1f | %.2f |\n",
                cfg->name.c_str(), size, rel->render, pl->render, rel->render / pl->render);
        out.row("| %s, %d², β = 0.9 forward, with PNG encode | %.1f | %.1f | %.2f |\n",
                cfg->name.c_str(), size, rel->total, pl->total, rel->total / pl->total);
      }
    }
  }
}

// Sequences at one place with the sky cache and without (sequence_bench.h); false when a scene
// cannot be uploaded or a frame fails.
bool run_sequences(Suite& s, Output& out) {
  const int rounds = s.o.quick ? 2 : 3;
  out.heading("Sequences at one place: with the sky cache (render.sky_reuse) and without",
              "Per frame: the render call's wall time to readback (planning included, PNG "
              "encoding not), medians over frames 2..N of each run, then the median over " +
                  plural(rounds, "round") +
                  " alternating fresh, cached (a cold cache each run) and plain runs in one "
                  "process; sky cache budget " +
                  std::to_string(s.renderer.sky_cache_stats().budget >> 20) +
                  " MiB (the default). Lookup + readback: the cached frames' own lookup and "
                  "readback stages alone. Plain: method plain (no relativity) of the same "
                  "views.");
  out.header(
      "| scene | sequence | output | frames (through the cache) | fresh ms | cached ms | "
      "speed-up | cached first frame ms | lookup + readback ms | cached / (lookup + readback) | "
      "plain ms | tiles rendered / reused per frame |\n"
      "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
  std::vector<std::pair<std::string, scene::Scene>> first;
  first.emplace_back("box_room", scene::make_box_room());
  auto scenes =
      corpus_scenes(s.o, std::move(first), {"MetalRoughSpheresNoTextures", "OrientationTest"});
  for (auto& [name, sc] : scenes) {
    auto g = pipeline::UploadedScene::upload(s.ctx, sc);
    if (!g) return false;
    const std::string scene_name = name;
    const pipeline::UploadedScene& uploaded = *g;
    const bench::ViewOf view_of = [&](const bench::SequenceStep& st, int size) {
      pipeline::View v = Bench::view_for(scene_name, uploaded, size, st.beta, "forward");
      v.orientation = glm::angleAxis(glm::radians(st.yaw_deg), glm::dvec3(0, 1, 0));
      return v;
    };
    for (const bench::Sequence& seq : bench::standard_sequences()) {
      for (int size : {512, 1024}) {
        bench::SequenceRow r;
        std::string error;
        if (!bench::measure_sequence(s.renderer, uploaded, name, view_of, seq, size, rounds, r,
                                     error)) {
          std::cerr << "terrell_bench: sequences: " << error << "\n";
          return false;
        }
        const double fresh = median(r.fresh), reuse = median(r.reuse);
        const double lookup = median(r.lookup);
        out.row(
            "| %s | %s | %d² | %d (%d) | %.1f | %.1f | %.2f× | %.1f | %.1f | %.2f | %.1f | "
            "%.0f / %.0f |\n",
            name.c_str(), seq.name.c_str(), size, r.frames, r.frames_cached, fresh, reuse,
            fresh / reuse, median(r.reuse_first), lookup, reuse / lookup, median(r.plain),
            r.tiles_rendered, r.tiles_reused);
      }
    }
  }
  return true;
}

// What moving bodies cost: the box room with its boxes moving (scene::Node names "box-...") at
// u = 0.9 across the view, seen at t = 11 m, against the room at rest, frames alternating in one
// process.
bool run_moving(Suite& s, Output& out) {
  const int rounds = s.o.quick ? 2 : 3;
  const int frames = std::max(3, s.o.frames);
  out.heading("Moving bodies: what they cost",
              "The box room at 512², eye at its camera looking along −Z; its red box, or all five "
              "boxes, moving at u = 0.9 along +X (seen at t = 11 m: light-travel delay and "
              "contraction per vertex, their own Doppler factor in alpha) against the room at "
              "rest. Per frame: the render call's wall time to readback, median over " +
                  std::to_string(frames) + " frames a configuration, then over " +
                  plural(rounds, "round") + " alternating the configurations in one process.");
  out.header(
      "| observer β | configuration | scene triangles | frame ms | vs at rest |\n"
      "|---:|---|---:|---:|---:|\n");
  const scene::Scene& room = s.room.scene();
  struct MovingConfig {
    std::string name;
    pipeline::SceneMotion motion;
    int subdivision = 0;
  };
  auto moving = [&](bool all) {
    pipeline::SceneMotion m;
    m.time = 11.0;
    m.instances.resize(room.instances.size());
    for (std::size_t k = 0; k < room.instances.size(); ++k) {
      const int n = room.instances[k].node;
      const scene::Node& node = room.nodes[static_cast<std::size_t>(n)];
      if (node.name == "box-red" || (all && node.name.rfind("box-", 0) == 0)) {
        m.instances[k] = {glm::dvec3(0.9, 0.0, 0.0), glm::dvec3(node.origin)};
      }
    }
    return m;
  };
  const std::vector<MovingConfig> configs = {
      {"at rest", {}, 0},
      {"red box at u = 0.9", moving(false), 0},
      {"five boxes at u = 0.9", moving(true), 0},
      {"five boxes, render.polygon_subdivision 2", moving(true), 2}};
  for (double beta : {0.0, 0.9}) {
    pipeline::View v = Bench::view_for("box_room", s.room, 512, beta, "forward");
    std::vector<std::vector<double>> ms(configs.size());
    for (int r = -1; r < rounds; ++r) {  // round -1 warms up
      for (std::size_t c = 0; c < configs.size(); ++c) {
        pipeline::RenderSettings settings;
        settings.motion = configs[c].motion;
        settings.polygon_subdivision = configs[c].subdivision;
        std::vector<double> times;
        for (int f = 0; f < frames; ++f) {
          auto frame = s.renderer.render(s.room.gpu(), v, settings);
          if (!frame) {
            std::cerr << "terrell_bench: moving: " << frame.error().message << "\n";
            return false;
          }
          times.push_back(frame->timings.total);
        }
        if (r >= 0) ms[c].push_back(median(times));
      }
    }
    const double rest = median(ms[0]);
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const long long tris = static_cast<long long>(room.stats.triangles);
      long long drawn = tris;
      if (configs[c].subdivision > 0) {
        long long moving_tris = 0;
        for (std::size_t k = 0; k < room.instances.size(); ++k) {
          if (configs[c].motion.instances.empty() ||
              configs[c].motion.instances[k].velocity == glm::dvec3(0.0)) {
            continue;
          }
          for (const auto& p :
               room.meshes[static_cast<std::size_t>(room.instances[k].mesh)].primitives) {
            moving_tris += static_cast<long long>(p.indices.size() / 3);
          }
        }
        drawn = tris + moving_tris * ((1LL << (2 * configs[c].subdivision)) - 1);
      }
      out.row("| %.1f | %s | %lld | %.1f | %.2f× |\n", beta, configs[c].name.c_str(), drawn,
              median(ms[c]), median(ms[c]) / rest);
    }
  }
  return true;
}

// The service's throughput through HTTP (http_bench.h); false when it cannot be measured.
bool run_http(Suite& s, Output& out) {
  const int rounds = 3;
  std::string error;
  bench::DragRow drag;
  const auto rows = bench::measure_http(s.o.terrell, rounds, drag, error);
  if (rows.empty()) {
    std::cerr << "terrell_bench: http: " << error << "\n";
    return false;
  }
  out.heading("HTTP: requests per second, one kept-alive connection against a connection each",
              "`terrell serve` of this build (`--terrell` names another), default settings "
              "but no access log, on 127.0.0.1; one client, requests one "
              "after another; kept alive: one connection, renewed when the per-connection "
              "cap (100) closes it; a connection each: `Connection: close`. The two "
              "alternate for " +
                  plural(rounds, "round") + "; medians over the rounds.");
  out.header(
      "| request | per round | kept alive, req/s | a connection each, req/s | ratio |\n"
      "|---|---:|---:|---:|---:|\n");
  for (const bench::HttpRow& r : rows) {
    const double kept = median(r.kept), fresh = median(r.fresh);
    out.row("| %s | %d | %.0f | %.0f | %.2f× |\n", r.what.c_str(), r.requests, kept, fresh,
            kept / fresh);
  }
  out.heading("HTTP: one client dragging β, with the sky cache and without",
              "POST /v1/render, the box room at 512², β 0.50 to 0.99 in steps of 0.01 (" +
                  std::to_string(drag.frames) +
                  " requests, one after another) over one kept-alive connection, "
                  "render.sky_reuse true against false, alternating for " +
                  plural(rounds, "round") + "; medians over the rounds.");
  out.header(
      "| frames per drag | with the cache, frames/s | without, frames/s | ratio |\n"
      "|---:|---:|---:|---:|\n");
  const double with = median(drag.reuse), without = median(drag.fresh);
  out.row("| %d | %.1f | %.1f | %.2f× |\n", drag.frames, with, without, with / without);
  return true;
}

// Every section asked for, then the ratios; false on a failure that ends the run (exit 4).
bool run_round(Suite& s, Output& out) {
  if (s.want("table1")) run_table1(s);
  if (s.want("methods") && !run_methods(s)) return false;
  if (s.want("ablation")) run_ablation(s);
  if (s.want("footprint") && !run_footprint(s)) return false;
  if (s.want("scaling") && !run_scaling(s)) return false;
  if (s.want("sequences") && !run_sequences(s, out)) return false;
  if (s.want("http") && !run_http(s, out)) return false;
  if (s.want("moving") && !run_moving(s, out)) return false;
  print_ratios(s, out);
  return true;
}

// One run of the baseline: once per section asked for (an older binary takes one --only
// section), each with its own CSV in `dir`; their rows go to `runs`.
// `gl` gets the GL line the baseline printed (renderer, version: which Mesa it ran on).
bool run_baseline(const Options& o, const std::string& dir, int round,
                  std::vector<bench::RunTimes>& runs, std::string& gl) {
  bench::RunTimes run;
  std::vector<std::string> sections = o.only;
  // The http section measures the service, not the binary run side by side.
  sections.erase(std::remove(sections.begin(), sections.end(), "http"), sections.end());
  if (sections.empty() && !o.only.empty()) {
    runs.emplace_back();
    return true;
  }
  if (sections.empty()) sections.emplace_back();
  for (std::size_t k = 0; k < sections.size(); ++k) {
    const std::string stem = dir + "/baseline-" + std::to_string(round) + "-" + std::to_string(k);
    std::vector<std::string> argv = {o.baseline};
    argv.insert(argv.end(), o.forwarded.begin(), o.forwarded.end());
    if (!sections[k].empty()) argv.insert(argv.end(), {"--only", sections[k]});
    argv.insert(argv.end(), {"--csv", stem + ".csv"});
    std::printf("\nRound %d of %d: baseline %s%s%s\n", round + 1, o.rounds, o.baseline.c_str(),
                sections[k].empty() ? "" : " --only ", sections[k].c_str());
    std::fflush(stdout);
    std::string error;
    std::ifstream csv;
    if (bench::run_child(argv, stem + ".log", error, o.baseline_vars)) csv.open(stem + ".csv");
    std::ifstream log(stem + ".log");
    for (std::string line; gl.empty() && std::getline(log, line);) {
      if (line.find("LP_NUM_THREADS=") != std::string::npos) gl = line.substr(0, line.find(';'));
    }
    std::stringstream text;
    text << csv.rdbuf();
    if (error.empty() && !bench::parse_run_csv(text.str(), run, error))
      error += " in " + stem + ".csv";
    if (!error.empty()) {
      std::cerr << "terrell_bench: baseline: " << error << " (its output: " << stem << ".log)\n";
      return false;
    }
  }
  runs.push_back(std::move(run));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse_options(argc, argv, o)) return usage();
  bench::DocumentHeader doc;
  doc.command = bench::regenerate_command(argc, argv);
  doc.legend = kLegend;
  doc.load_at_start = bench::load_average();
  doc.keep_other_sections = !o.only.empty();
  auto ctx = context::create_context({});
  if (!ctx) {
    std::cerr << "terrell_bench: " << ctx.error().message << "\n";
    return 4;
  }
  const auto& info = (*ctx)->info();
  doc.gl = info;
  const char* threads = std::getenv("LP_NUM_THREADS");
  std::printf(
      "# terrell_bench\n\n%s, %s, %s (%s); LP_NUM_THREADS=%s; %d warm-up + %d measured frames "
      "per row, medians, ms\n",
      info.renderer.c_str(), info.version.c_str(), info.backend.c_str(), info.device.c_str(),
      threads ? threads : "(unset)", o.warmup, o.frames);
  auto renderer = pipeline::Renderer::create(**ctx);
  if (!renderer) return 4;
  bench::MarkdownReport report;
  Output out(report);
  Bench runner(o, *renderer, out);

  const scene::Scene room = scene::make_box_room();
  auto uploaded_room = pipeline::UploadedScene::upload(**ctx, room);
  if (!uploaded_room) return 4;
  const Configs configs;
  Suite suite{o, **ctx, *renderer, runner, *uploaded_room, configs};

  // Side by side: the baseline and this binary alternately, each round a fresh baseline process.
  std::string dir;
  if (!o.baseline.empty()) {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "terrell_bench.XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      std::cerr << "terrell_bench: cannot create a folder in " << pattern << "\n";
      return 1;
    }
    dir = pattern;
  }
  std::vector<bench::RunTimes> old_runs, new_runs;
  std::string baseline_gl;
  const int rounds = o.baseline.empty() ? 1 : o.rounds;
  for (int r = 0; r < rounds; ++r) {
    if (!o.baseline.empty()) {
      if (!run_baseline(o, dir, r, old_runs, baseline_gl)) return 1;
      std::printf("\nRound %d of %d: this binary\n", r + 1, rounds);
      report.clear();
      runner.clear_rows();
    }
    if (!run_round(suite, out)) return 4;
    if (!o.baseline.empty()) {
      std::string error;
      new_runs.emplace_back();
      if (!bench::parse_run_csv(runner.csv_text(), new_runs.back(), error)) {
        std::cerr << "terrell_bench: " << error << "\n";
        return 1;
      }
    }
  }
  if (!o.baseline.empty()) {
    const bench::SideBySideTable t = bench::side_by_side_table(old_runs, new_runs);
    const std::string old_name =
        "`" + o.baseline + "`" +
        (o.baseline_env.empty() ? "" : " with the variables of `" + o.baseline_env + "`") + " (" +
        baseline_gl + ")";
    const std::string new_name = "`" + std::string(argv[0]) + "` (" + info.renderer + ", " +
                                 info.version + ", " + info.backend + ")";
    out.heading("Side by side with the baseline",
                old_name + " (old) against " + new_name + " (new), run alternately, " +
                    plural(rounds, "round") +
                    " each: per row the median of each binary's per-round medians of render ms "
                    "(to readback; " +
                    plural(o.frames, "frame") + " after " + plural(o.warmup, "warm-up frame") +
                    "); new / old under 1: the new binary is faster.");
    out.header("%s", t.header.c_str());
    for (const std::string& line : t.rows) out.row("%s", line.c_str());
    std::filesystem::remove_all(dir);
  }
  if (!runner.write_csv()) {
    std::cerr << "terrell_bench: cannot write " << o.csv << "\n";
    return 1;
  }
  std::printf("\nCSV: %s\n", o.csv.c_str());
  if (!o.markdown.empty()) {
    if (!report.write(o.markdown, doc)) {
      std::cerr << "terrell_bench: cannot write " << o.markdown << "\n";
      return 1;
    }
    std::printf("Markdown: %s\n", o.markdown.c_str());
  }
  return suite.ok ? 0 : 1;
}
