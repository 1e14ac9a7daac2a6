// Drives llvmpipe where Mesa 22.3.6 races: a context asks whether a resource is still used by
// its queued scenes (lp_setup_is_resource_referenced, walking each scene's resource lists) while
// a rasteriser thread releases a scene it has just finished. Every worker thread has its own
// context and loops, for a bounded time, over fresh render targets and textures: textured draws
// from a vertex buffer into the target, a flush that hands the scene to the rasteriser, then at
// once updates of the texture and the buffer those draws read (each update makes llvmpipe walk
// the active scenes) and now and then a read-back. Each run is a child process, so a crash ends
// only that run; the parent counts the runs a signal ended. Not a test: the measurement behind
// docs/known-problems.md (tests/tools/crash_repro.py runs the service's load tests instead).
//
//   build/tests/terrell_llvmpipe_race [--runs N] [--seconds S] [--threads T]
//   env $(cat /tmp/mesa-22/env) build/tests/terrell_llvmpipe_race ... (tests/tools/mesa-folder.sh)
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "renderer/context/context.h"
#include "renderer/gl/api.h"

namespace {

using Clock = std::chrono::steady_clock;
using terrell::gl::Api;

struct Options {
  int runs = 20;
  double seconds = 10.0;
  int threads = 4;
};

// One worker: its own context, fresh targets and textures until `stop_at`; returns the
// iterations done (0 when no context could be made).
long worker(unsigned seed, Clock::time_point stop_at, bool report) {
  auto ctx = terrell::context::create_context({});
  if (!ctx) {
    std::fprintf(stderr, "llvmpipe_race: %s\n", ctx.error().message.c_str());
    return 0;
  }
  if (!(*ctx)->make_current()) return 0;
  if (report) std::printf("  %s\n", (*ctx)->info().version.c_str());
  const Api& gl = (*ctx)->gl();
  std::mt19937 rng(seed);
  std::vector<float> quads;  // x, y, s, t per vertex, 64 quads of 6 vertices
  for (int q = 0; q < 64; ++q) {
    const float x = -1.0f + 0.03f * static_cast<float>(q),
                y = -1.0f + 0.02f * static_cast<float>(q);
    const float v[6][4] = {{x, y, 0, 0}, {x + 1, y, 1, 0},     {x + 1, y + 1, 1, 1},
                           {x, y, 0, 0}, {x + 1, y + 1, 1, 1}, {x, y + 1, 0, 1}};
    for (const auto& p : v) quads.insert(quads.end(), p, p + 4);
  }
  std::vector<std::uint8_t> texels(128 * 128 * 4);
  std::vector<std::uint8_t> readback(256 * 256 * 4);
  long iterations = 0;
  while (Clock::now() < stop_at) {
    const int side = 16 << (rng() % 5);  // 16 .. 256: a fresh target of a new size
    const int tex_side = 8 << (rng() % 5);
    for (auto& b : texels) b = static_cast<std::uint8_t>(rng());
    GLuint target = 0, fbo = 0, tex = 0, vbo = 0;
    gl.GenTextures(1, &target);
    gl.BindTexture(GL_TEXTURE_2D, target);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, side, side, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    gl.GenFramebuffers(1, &fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    gl.GenTextures(1, &tex);
    gl.BindTexture(GL_TEXTURE_2D, tex);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, tex_side, tex_side, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                  texels.data());
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(quads.size() * sizeof(float)),
                  quads.data(), GL_DYNAMIC_DRAW);
    gl.Viewport(0, 0, side, side);
    gl.Enable(GL_TEXTURE_2D);
    gl.EnableClientState(GL_VERTEX_ARRAY);
    gl.EnableClientState(GL_TEXTURE_COORD_ARRAY);
    gl.VertexPointer(2, GL_FLOAT, 4 * sizeof(float), nullptr);
    gl.TexCoordPointer(2, GL_FLOAT, 4 * sizeof(float),
                       reinterpret_cast<const void*>(2 * sizeof(float)));
    gl.ClearColor(0.1f, 0.2f, 0.3f, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    for (int round = 0; round < 8; ++round) {
      for (int q = 0; q < 64; q += 4) gl.DrawArrays(GL_TRIANGLES, q * 6, 24);
      gl.Flush();  // the scene goes to the rasteriser threads
      // Touch what the queued scene reads: each makes llvmpipe ask which scenes reference it.
      gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, tex_side / 2, tex_side / 2, GL_RGBA,
                       GL_UNSIGNED_BYTE, texels.data());
      gl.BufferSubData(GL_ARRAY_BUFFER, 0, 24 * sizeof(float), quads.data());
    }
    if (rng() % 4 == 0) {
      gl.ReadPixels(0, 0, std::min(side, 256), std::min(side, 256), GL_RGBA, GL_UNSIGNED_BYTE,
                    readback.data());
    }
    gl.DisableClientState(GL_VERTEX_ARRAY);
    gl.DisableClientState(GL_TEXTURE_COORD_ARRAY);
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.DeleteBuffers(1, &vbo);
    gl.DeleteTextures(1, &tex);
    gl.DeleteFramebuffers(1, &fbo);
    gl.DeleteTextures(1, &target);
    ++iterations;
  }
  gl.Finish();
  return iterations;
}

// One run in a child process: `threads` workers until `seconds` have passed.
int child_run(const Options& o, unsigned seed) {
  const auto stop_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(o.seconds));
  std::vector<std::thread> threads;
  std::atomic<long> total{0};
  for (int t = 0; t < o.threads; ++t) {
    threads.emplace_back(
        [&, t] { total += worker(seed * 131u + static_cast<unsigned>(t), stop_at, t == 0); });
  }
  for (auto& t : threads) t.join();
  std::printf("  %ld iterations\n", total.load());
  return total.load() > 0 ? 0 : 3;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--runs")
      o.runs = std::atoi(argv[i + 1]);
    else if (a == "--seconds")
      o.seconds = std::atof(argv[i + 1]);
    else if (a == "--threads")
      o.threads = std::atoi(argv[i + 1]);
    else
      return false;
  }
  return argc % 2 == 1 && o.runs > 0 && o.seconds > 0 && o.threads > 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr, "usage: terrell_llvmpipe_race [--runs N] [--seconds S] [--threads T]\n");
    return 2;
  }
  int crashes = 0, failures = 0;
  for (int run = 0; run < o.runs; ++run) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) {
      const int rc = child_run(o, static_cast<unsigned>(run));
      std::fflush(stdout);
      _exit(rc);
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
    }
    if (WIFSIGNALED(status)) {
      ++crashes;
      std::printf("run %d: crashed (signal %d, %s)\n", run + 1, WTERMSIG(status),
                  strsignal(WTERMSIG(status)));
    } else if (WEXITSTATUS(status) != 0) {
      ++failures;
      std::printf("run %d: failed (exit %d)\n", run + 1, WEXITSTATUS(status));
    } else {
      std::printf("run %d: ok\n", run + 1);
    }
  }
  const double bound = 100.0 * (1.0 - std::pow(0.05, 1.0 / o.runs));
  std::printf("llvmpipe_race: %d of %d runs crashed", crashes, o.runs);
  if (crashes == 0) std::printf(" (95 %% upper bound on the rate: %.1f %%)", bound);
  if (failures > 0) std::printf("; %d failed otherwise", failures);
  std::printf("\n");
  return crashes > 0 ? 1 : 0;
}
