// Terrell end-to-end: the command line as a new user meets it, run as a child process. A scene
// in a busy folder reads only its own files; the output format follows --out's name; each kind
// of failure has its own exit code; `terrell batch` reports progress.
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "renderer/image/image.h"
#include "tests/e2e/e2e_support.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;    // the exit code
  std::string err;  // stderr
};

// `terrell ARGS` with a time limit (a hang fails instead of blocking the suite).
CliRun terrell(const std::string& args, const std::string& dir) {
  const std::string err_path = dir + "/stderr.txt";
  const std::string cmd = "timeout 120 " + std::string(terrell_binary()) + " " + args + " 2> " +
                          err_path + " > " + dir + "/stdout.txt";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto err = read_file(err_path);
  if (err) r.err.assign(err->begin(), err->end());
  return r;
}

// Skips (or fails with TERRELL_REQUIRE_GL=1) when the CLI cannot make a GL context here.
bool gl_missing(const CliRun& r) { return r.code == 4; }
#define SKIP_WITHOUT_GL(run)                                                                 \
  do {                                                                                       \
    if (gl_missing(run)) {                                                                   \
      const char* req = std::getenv("TERRELL_REQUIRE_GL");                                   \
      if (req != nullptr && std::string(req) == "1") FAIL() << "no GL context: " << run.err; \
      GTEST_SKIP() << "no GL context here (terrell exits 4): " << run.err;                   \
    }                                                                                        \
  } while (0)

TEST(Cli, AGlbInABusyFolderRendersAsItDoesAlone) {
  const std::string alone = fresh_dir("cli", "alone");
  const std::string busy = fresh_dir("cli", "busy");
  for (const std::string& d : {alone, busy}) std::ofstream(d + "/model.glb") << triangle_glb();
  // Beside it: 600 MB of someone's video (sparse), a FIFO nobody writes, a procfs link.
  std::ofstream(busy + "/video.mp4").close();
  fs::resize_file(busy + "/video.mp4", 600u << 20);
  ASSERT_EQ(::mkfifo((busy + "/pipe").c_str(), 0644), 0);
  fs::create_symlink("/proc/kmsg", busy + "/kmsg");
  const std::string view = " --width 64 --height 64 --position 0,0,0 --look-at 0,0,-3";
  const CliRun a = terrell(
      "render --scene " + alone + "/model.glb" + view + " --out " + alone + "/frame.png", alone);
  SKIP_WITHOUT_GL(a);
  ASSERT_EQ(a.code, 0) << a.err;
  const CliRun b = terrell(
      "render --scene " + busy + "/model.glb" + view + " --out " + busy + "/frame.png", busy);
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(read_file(alone + "/frame.png"), read_file(busy + "/frame.png"));
  // And the picture is the triangle straight ahead: lit in the centre, background in a corner.
  auto img = image::read8(busy + "/frame.png");
  ASSERT_TRUE(img.has_value()) << img.error().message;
  const std::uint8_t* centre = img->row(img->height / 2) + img->channels * (img->width / 2);
  const std::uint8_t* corner = img->row(1) + img->channels;
  EXPECT_GT(centre[0], corner[0] + 40) << "no triangle in the middle of the frame";
}

TEST(Cli, AMissingBufferIsNamedAndExits3) {
  const std::string dir = fresh_dir("cli", "missing");
  std::ofstream(dir + "/scene.gltf") << triangle_gltf("Box0.bin").dump();
  const CliRun r = terrell("render --scene " + dir + "/scene.gltf --out " + dir + "/x.png", dir);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("buffers[0].uri 'Box0.bin'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/x.png"));
}

TEST(Cli, TheOutputFormatFollowsTheFileName) {
  const std::string dir = fresh_dir("cli", "format");
  const CliRun exr = terrell("render --width 32 --height 32 --out " + dir + "/frame.exr", dir);
  SKIP_WITHOUT_GL(exr);
  ASSERT_EQ(exr.code, 0) << exr.err;
  const auto bytes = read_file(dir + "/frame.exr");
  ASSERT_TRUE(bytes && bytes->size() > 4);
  EXPECT_EQ(std::string(bytes->begin(), bytes->begin() + 4), "\x76\x2f\x31\x01");  // EXR magic
  const CliRun png = terrell("render --width 32 --height 32 --out " + dir + "/FRAME.PNG", dir);
  ASSERT_EQ(png.code, 0) << png.err;
  const auto png_bytes = read_file(dir + "/FRAME.PNG");
  ASSERT_TRUE(png_bytes && png_bytes->size() > 8);
  EXPECT_EQ(std::string(png_bytes->begin() + 1, png_bytes->begin() + 4), "PNG");
  // A --format that disagrees, or an image format Terrell does not write: exit 2, nothing made.
  for (const std::string& bad : {"--format png --out " + dir + "/a.exr", "--out " + dir + "/a.jpg",
                                 "--format exr --out " + dir + "/a.tif"}) {
    const CliRun r = terrell("render --width 32 --height 32 " + bad, dir);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir + "/a.exr"));
}

TEST(Cli, FilesThatCannotBeWrittenExit5) {
  const std::string dir = fresh_dir("cli", "unwritable");
  std::vector<std::string> outs = {"/nonexistent/x.png", dir, dir + "/"};
  if (fs::exists("/dev/full")) outs.push_back("/dev/full");
  for (const std::string& out : outs) {
    const CliRun r = terrell("render --width 32 --height 32 --format png --out " + out, dir);
    SKIP_WITHOUT_GL(r);
    EXPECT_EQ(r.code, 5) << out << ": " << r.err;
    EXPECT_NE(r.err.find("--out " + out), std::string::npos) << r.err;
  }
  // The batch CLI: a folder that cannot be made is exit 5 too, a missing FILE exit 3.
  std::ofstream(dir + "/plain") << "x";
  std::ofstream(dir + "/b.json") << R"({"frames": [{}]})";
  const CliRun batch = terrell("batch " + dir + "/b.json --out " + dir + "/plain/frames", dir);
  EXPECT_EQ(batch.code, 5) << batch.err;
  const CliRun missing = terrell("batch " + dir + "/none.json --out " + dir + "/frames", dir);
  EXPECT_EQ(missing.code, 3) << missing.err;
}

TEST(Cli, ABatchReportsProgressAndItsRate) {
  const std::string dir = fresh_dir("cli", "batch");
  std::ofstream(dir + "/b.json") << R"({"image": {"width": 32, "height": 32},
    "path": {"frames": 7, "keyframes": [
      {"position": [0, 1.6, 2.5], "look_at": [0, 1.6, -5], "velocity": [0, 0, 0]},
      {"position": [0, 1.6, -3], "look_at": [0, 1.6, -10], "velocity": [0, 0, -0.9]}]}})";
  const CliRun r = terrell("batch " + dir + "/b.json --out " + dir + "/frames", dir);
  SKIP_WITHOUT_GL(r);
  ASSERT_EQ(r.code, 0) << r.err;
  // Not a terminal here: no bar, no carriage returns; the summary says frames and rate.
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("terrell batch: wrote 7 frames to"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames/s)"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace terrell::testing
