// Terrell benchmark: the paper's Table 1 for the box room (frames per second at 512^2 and
// 1024^2, and the time portions normal rendering / frame -> texture / rest), for beta in
// {0, 0.5, 0.9, 0.99} looking forward, sideways and backward while moving along -Z toward the
// far wall; methods sphere (the paper's uniform faces with 32 x 32 cells and its GL 1.1 path,
// and the defaults), cubemap, exact, polygon and plain; each method's error against a
// high-resolution supersampled exact reference (section "methods"); ablations of each optimisation;
// scenes seen from outside with and without the scene footprint (section "footprint"); scaling
// against output size, face size and scene size; the relativistic overhead against plain.
// Medians over repeated frames after warm-up. Prints markdown and writes CSV. Not a test (ctest
// does not run it).
//
//   build-perf/tests/terrell_bench --quick            # ~5 minutes on 2 cores, llvmpipe
//   build-perf/tests/terrell_bench --frames 15 --csv table1.csv --scenes ../shared/scenes
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "renderer/context/context.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"

namespace {

using namespace terrell;

struct Options {
  int frames = 9;
  int warmup = 2;
  bool quick = false;
  std::string csv = "terrell_bench.csv";
  std::string scenes_dir;  // corpus scenes for the scene-size rows (optional)
  std::string only;        // run only this section (table1, methods, ablation, footprint, scaling)
  bool sphere_only = false;  // table1: method sphere (paper and default) and plain only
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

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

glm::dquat look_orientation(const std::string& look) {
  // Motion is fixed along -Z; the camera turns about +Y: sideways looks along -X.
  const double angle = look == "forward" ? 0.0 : look == "sideways" ? 90.0 : 180.0;
  return glm::angleAxis(glm::radians(angle), glm::dvec3(0, 1, 0));
}

class Bench {
 public:
  Bench(Options o, pipeline::Renderer& r) : o_(std::move(o)), r_(r) {}

  // The view of a run: the box room's eye, or outside a corpus scene's bounds on +Z.
  static pipeline::View view_for(const std::string& scene_name, const pipeline::GpuScene& gpu,
                                 int size, double beta, const std::string& look) {
    pipeline::View v;
    v.position = glm::dvec3(scene::kBoxRoomEyeX, scene::kBoxRoomEyeY, scene::kBoxRoomEyeZ);
    if (scene_name.rfind("box_room", 0) != 0) {
      // Corpus scenes: from +Z outside the bounds, framing the bounding sphere.
      const auto& b = gpu.scene->bounds;
      v.position = glm::dvec3(b.center()) +
                   glm::dvec3(0.0, 0.0, 1.6 * static_cast<double>(std::max(0.01f, b.radius())));
    }
    v.orientation = look_orientation(look);
    v.velocity = glm::dvec3(0, 0, -beta);
    v.width = v.height = size;
    return v;
  }

  // Measures one configuration; with `reference`, also its error against it.
  bool run(const std::string& section, const std::string& scene_name, const pipeline::GpuScene& gpu,
           const Config& c, int size, double beta, const std::string& look,
           const image::Image8* reference = nullptr) {
    const pipeline::View v = view_for(scene_name, gpu, size, beta, look);
    pipeline::RenderSettings s = c.settings;
    if (c.paper_faces) s.face_size = size;
    std::vector<double> fr, ft, sp, rb, en, rend, tot;
    pipeline::Frame last;
    for (int i = 0; i < o_.warmup + o_.frames; ++i) {
      auto frame = r_.render(gpu, v, s);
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
    row.triangles = static_cast<long long>(gpu.scene->stats.triangles);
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

  void error_header(const std::string& title) {
    std::printf("\n### %s\n\n", title.c_str());
    std::printf(
        "| scene | method | output | beta | PSNR vs exact reference (dB) | max pixel error (of "
        "255) | render ms | fps (render) |\n|---|---|---|---|---|---|---|---|\n");
  }

  void print_error(const Row& r) {
    std::printf("| %s | %s | %d² | %s | %.2f | %d | %.1f | %.1f |\n", r.scene.c_str(),
                r.config.c_str(), r.size, fmt(r.beta).c_str(), r.psnr_db, r.max_diff, r.render,
                1000.0 / r.render);
    std::fflush(stdout);
  }

  void header(const std::string& title) {
    std::printf("\n### %s\n\n", title.c_str());
    std::printf(
        "| scene | config | output | beta | look | faces (tiles) | largest face | Mtexels | "
        "faces_render | "
        "faces_transfer | rest (sphere+readback+encode) | sphere | readback | encode | render "
        "ms | fps (render) | fps (with encode) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  }

  void print(const Row& r) {
    const bool plain = r.config == "plain";
    auto pct = [&](double x) { return r.total > 0 ? 100.0 * x / r.total : 0.0; };
    const double rest = r.sphere + r.readback + r.encode;
    std::printf(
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
    std::fflush(stdout);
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

  bool write_csv() const {
    std::ofstream f(o_.csv);
    if (!f) return false;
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
    return static_cast<bool>(f);
  }

  const Options& options() const { return o_; }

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
  Options o_;
  pipeline::Renderer& r_;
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
         " [--only table1|methods|ablation|footprint|scaling] [--sphere-only]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--sphere-only") {
      o.sphere_only = true;
    } else if (a == "--quick") {
      o.quick = true;
      o.frames = 5;
      o.warmup = 2;
    } else if (a == "--frames" || a == "--warmup" || a == "--csv" || a == "--scenes" ||
               a == "--only") {
      const char* v = next();
      if (!v) return usage();
      if (a == "--frames") o.frames = std::max(1, std::atoi(v));
      if (a == "--warmup") o.warmup = std::max(0, std::atoi(v));
      if (a == "--csv") o.csv = v;
      if (a == "--scenes") o.scenes_dir = v;
      if (a == "--only") o.only = v;
    } else {
      return usage();
    }
  }
  auto ctx = context::create_context({});
  if (!ctx) {
    std::cerr << "terrell_bench: " << ctx.error().message << "\n";
    return 4;
  }
  const auto& info = (*ctx)->info();
  const char* threads = std::getenv("LP_NUM_THREADS");
  std::printf(
      "# terrell_bench\n\n%s, %s, %s (%s); LP_NUM_THREADS=%s; %d warm-up + %d measured frames "
      "per row, medians, ms\n",
      info.renderer.c_str(), info.version.c_str(), info.backend.c_str(), info.device.c_str(),
      threads ? threads : "(unset)", o.warmup, o.frames);
  auto renderer = pipeline::Renderer::create(**ctx);
  if (!renderer) return 4;
  Bench bench(o, *renderer);

  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::upload_scene((*ctx)->gl(), room);
  if (!gpu) return 4;

  Config paper{"sphere, paper (N² faces, 32² cells, copy, client arrays)", paper_settings(), true};
  Config deflt{"sphere, default", pipeline::RenderSettings{}, false};
  Config plain{"plain", pipeline::RenderSettings{}, false};
  plain.settings.method = pipeline::Method::plain;
  std::vector<Config> others;  // issue 5's methods, at their defaults
  for (pipeline::Method m :
       {pipeline::Method::cubemap, pipeline::Method::exact, pipeline::Method::polygon}) {
    Config c{pipeline::to_string(m), pipeline::RenderSettings{}, false};
    c.settings.method = m;
    others.push_back(c);
  }
  const std::vector<double> betas = {0.0, 0.5, 0.9, 0.99};
  const std::vector<std::string> looks = {"forward", "sideways", "backward"};
  bool ok = true;
  auto want = [&](const char* s) { return o.only.empty() || o.only == s; };

  if (want("table1")) {
    bench.header("Table 1: box room, motion along -Z");
    for (int size : {512, 1024}) {
      for (const auto& look : looks) {
        for (double beta : betas) {
          ok = ok && bench.run("table1", "box_room", *gpu, paper, size, beta, look);
          ok = ok && bench.run("table1", "box_room", *gpu, deflt, size, beta, look);
          for (const Config& c : others) {
            if (o.sphere_only) break;
            ok = ok && bench.run("table1", "box_room", *gpu, c, size, beta, look);
          }
        }
        ok = ok && bench.run("table1", "box_room", *gpu, plain, size, 0.0, look);
      }
    }
  }

  if (want("methods")) {
    bench.error_header(
        "Methods against the exact reference (method exact, 2 face texels per output pixel, "
        "rendered at 2x and box-filtered), moving toward the scene");
    std::vector<std::pair<std::string, scene::Scene>> scenes;
    scenes.emplace_back("box_room", scene::make_box_room());
    if (!o.scenes_dir.empty()) {
      for (const char* name : {"MetalRoughSpheresNoTextures", "OrientationTest"}) {
        scene::Scene sc;
        if (load_corpus(o.scenes_dir, name, sc)) scenes.emplace_back(name, std::move(sc));
      }
    }
    std::vector<Config> methods = {deflt, paper};
    methods.insert(methods.end(), others.begin(), others.end());
    Config subdivided{"polygon, subdivided x64", pipeline::RenderSettings{}, false};
    subdivided.settings.method = pipeline::Method::polygon;
    subdivided.settings.polygon_subdivision = 3;
    methods.push_back(subdivided);
    const int size = 512;
    for (auto& [name, sc] : scenes) {
      auto g = pipeline::upload_scene((*ctx)->gl(), sc);
      if (!g) return 4;
      for (double beta : {0.5, 0.9, 0.99}) {
        pipeline::RenderSettings ref_settings;
        ref_settings.method = pipeline::Method::exact;
        ref_settings.face_texels_per_pixel = 2.0;
        auto ref = renderer->render(*g, Bench::view_for(name, *g, 2 * size, beta, "forward"),
                                    ref_settings);
        if (!ref) {
          std::cerr << "terrell_bench: reference: " << ref.error().message << "\n";
          return 4;
        }
        const image::Image8 reference = image::downsample(ref->srgb, 2);
        for (const Config& c : methods) {
          ok = ok && bench.run("methods", name, *g, c, size, beta, "forward", &reference);
        }
      }
    }
  }

  if (want("ablation")) {
    bench.header("Ablation: beta = 0.9 forward, one optimisation off (or changed) at a time");
    std::vector<Config> configs;
    configs.push_back(deflt);
    Config c = deflt;
    c.name = "default, faces layout (one texture per face)";
    c.settings.layout = pipeline::FaceLayout::faces;
    configs.push_back(c);
    c = deflt;
    c.name = "default, footprint off";
    c.settings.footprint = false;
    configs.push_back(c);
    c = deflt;
    c.name = "default, atlas drawn as the sphere's triangles (adaptive cells)";
    c.settings.atlas_lookup = pipeline::AtlasLookup::triangles;
    configs.push_back(c);
    c.name = "default, atlas drawn as the sphere's triangles, client arrays";
    c.settings.sphere_arrays = pipeline::SphereArrays::client;
    configs.push_back(c);
    c = deflt;
    c.name = "default, copy transfer (the paper's glCopyTexSubImage2D)";
    c.settings.transfer = pipeline::FaceTransfer::copy;
    configs.push_back(c);
    c = deflt;
    c.name = "default, 0.5 texels/px";
    c.settings.face_texels_per_pixel = 0.5;
    configs.push_back(c);
    c = paper;
    c.name = "paper + footprint";
    c.settings.footprint = true;
    configs.push_back(c);
    c = paper;
    c.name = "paper + footprint + buffers + direct";
    c.settings.footprint = true;
    c.settings.sphere_arrays = pipeline::SphereArrays::buffers;
    c.settings.transfer = pipeline::FaceTransfer::direct;
    configs.push_back(c);
    configs.push_back(paper);
    for (int size : {512, 1024}) {
      for (const Config& k : configs)
        ok = ok && bench.run("ablation", "box_room", *gpu, k, size, 0.9, "forward");
    }
  }

  if (want("footprint")) {
    bench.header(
        "Scene footprint: scenes seen from outside their box, moving toward them (forward), "
        "with RenderSettings::scene_footprint (default) and without");
    std::vector<std::pair<std::string, scene::Scene>> scenes;
    scenes.emplace_back("room_outside", scene::make_box_room());  // framed from outside
    if (!o.scenes_dir.empty()) {
      for (const char* name :
           {"BoxTextured", "AlphaBlendModeTest", "MetalRoughSpheresNoTextures"}) {
        scene::Scene sc;
        if (load_corpus(o.scenes_dir, name, sc)) scenes.emplace_back(name, std::move(sc));
      }
    }
    Config off = deflt;
    off.name = "default, scene footprint off";
    off.settings.scene_footprint = false;
    for (auto& [name, sc] : scenes) {
      auto g = pipeline::upload_scene((*ctx)->gl(), sc);
      if (!g) return 4;
      for (int size : {512, 1024}) {
        for (double beta : betas) {
          ok = ok && bench.run("footprint", name, *g, deflt, size, beta, "forward");
          ok = ok && bench.run("footprint", name, *g, off, size, beta, "forward");
        }
      }
    }
  }

  if (want("scaling")) {
    bench.header("Scaling: output size (beta = 0.9 forward)");
    const std::vector<int> sizes = o.quick ? std::vector<int>{256, 512, 1024, 2048}
                                           : std::vector<int>{256, 512, 768, 1024, 1536, 2048};
    for (int size : sizes) {
      ok = ok && bench.run("scale_output", "box_room", *gpu, deflt, size, 0.9, "forward");
      ok = ok && bench.run("scale_output", "box_room", *gpu, plain, size, 0.0, "forward");
    }
    bench.header("Scaling: face size (uniform faces, 32² cells, 512² output, beta = 0.9 forward)");
    for (int face : {128, 256, 512, 1024, 2048}) {
      Config c = paper;
      c.paper_faces = false;
      c.settings.face_size = face;
      c.name = "paper faces " + std::to_string(face) + "²";
      ok = ok && bench.run("scale_face", "box_room", *gpu, c, 512, 0.9, "forward");
      c.settings.footprint = true;
      c.name = "paper faces " + std::to_string(face) + "² + footprint";
      ok = ok && bench.run("scale_face", "box_room", *gpu, c, 512, 0.9, "forward");
    }
    bench.header("Scaling: scene size (512², beta = 0.9 forward; box room with k nested copies)");
    std::vector<std::pair<std::string, scene::Scene>> scenes;
    for (int k : {1, 4, 16})
      scenes.emplace_back("box_room x" + std::to_string(k), nested_box_room(k));
    if (!o.scenes_dir.empty()) {
      for (const char* name :
           {"MetalRoughSpheresNoTextures", "AlphaBlendModeTest", "OrientationTest"}) {
        scene::Scene s;
        if (load_corpus(o.scenes_dir, name, s)) scenes.emplace_back(name, std::move(s));
      }
    }
    for (auto& [name, sc] : scenes) {
      auto g = pipeline::upload_scene((*ctx)->gl(), sc);
      if (!g) return 4;
      ok = ok && bench.run("scale_scene", name, *g, deflt, 512, 0.9, "forward");
      ok = ok && bench.run("scale_scene", name, *g, plain, 512, 0.0, "forward");
    }
  }

  // Side by side, same run: relativistic frame vs Terrell's own plain frame.
  std::printf(
      "\n### Ratios (same run)\n\n| what | relativistic ms | plain ms | ratio "
      "|\n|---|---|---|---|\n");
  for (int size : {512, 1024}) {
    for (const char* cfg :
         {"sphere, default", "sphere, paper (N² faces, 32² cells, copy, client arrays)"}) {
      const Row* rel = bench.find("table1", cfg, size, 0.9, "forward");
      const Row* pl = bench.find("table1", "plain", size, 0.0, "forward");
      if (rel && pl) {
        std::printf("| %s, %d², β = 0.9 forward, to readback | %.1f | %.1f | %.2f |\n", cfg, size,
                    rel->render, pl->render, rel->render / pl->render);
        std::printf("| %s, %d², β = 0.9 forward, with PNG encode | %.1f | %.1f | %.2f |\n", cfg,
                    size, rel->total, pl->total, rel->total / pl->total);
      }
    }
  }
  if (!bench.write_csv()) {
    std::cerr << "terrell_bench: cannot write " << o.csv << "\n";
    return 1;
  }
  std::printf("\nCSV: %s\n", o.csv.c_str());
  return ok ? 0 : 1;
}
