// Driver quirks: which GL_RENDERER strings get which workaround, and the fence budget's
// fences (against a fake gl::Api; no context needed).
#include <vector>

#include <gtest/gtest.h>

#include "renderer/pipeline/fence_budget.h"

namespace terrell::testing {
namespace {

using pipeline::FenceBudget;
using pipeline::primitive_count;
using pipeline::quirks_for;

// A fake GL: fences are numbered 1, 2, ...; what was waited for and deleted is recorded.
std::vector<long> g_waited, g_deleted;
long g_fences = 0;
GLsync fake_fence(GLenum, GLbitfield) { return reinterpret_cast<GLsync>(++g_fences); }
GLenum fake_wait(GLsync s, GLbitfield, GLuint64) {
  g_waited.push_back(reinterpret_cast<long>(s));
  return GL_CONDITION_SATISFIED;
}
void fake_delete(GLsync s) { g_deleted.push_back(reinterpret_cast<long>(s)); }

TEST(DriverQuirks, LlvmpipeFencesLargeDrawsOthersDoNot) {
  EXPECT_EQ(quirks_for("llvmpipe (LLVM 15.0.6, 256 bits)").fence_every_triangles,
            pipeline::kLlvmpipeFenceEveryTriangles);
  EXPECT_EQ(quirks_for("NVIDIA H100 80GB HBM3/PCIe/SSE2").fence_every_triangles, 0);
  EXPECT_EQ(quirks_for("softpipe").fence_every_triangles, 0);
  EXPECT_EQ(quirks_for("").fence_every_triangles, 0);
}

TEST(DriverQuirks, PrimitivesPerMode) {
  EXPECT_EQ(primitive_count(GL_TRIANGLES, 30), 10);
  EXPECT_EQ(primitive_count(GL_TRIANGLE_STRIP, 12), 10);
  EXPECT_EQ(primitive_count(GL_TRIANGLE_FAN, 2), 0);
  EXPECT_EQ(primitive_count(GL_LINES, 8), 4);
  EXPECT_EQ(primitive_count(GL_LINE_STRIP, 5), 4);
  EXPECT_EQ(primitive_count(GL_LINE_LOOP, 5), 5);
  EXPECT_EQ(primitive_count(GL_POINTS, 7), 7);
}

// Each time the budget fills, a fence is placed and the one before it waited for and deleted:
// at most two chunks of draws are ever in flight; end() deletes the last fence unwaited.
TEST(DriverQuirks, BudgetFencesEachChunkAndWaitsForTheOneBefore) {
  gl::Api gl;
  gl.FenceSync = &fake_fence;
  gl.ClientWaitSync = &fake_wait;
  gl.DeleteSync = &fake_delete;
  FenceBudget b;
  b.begin(gl, 100);
  for (int i = 0; i < 10; ++i) b.submitted(gl, 45);  // 450 primitives: full at 135, 270, 405
  EXPECT_EQ(b.fences(), 3);
  EXPECT_EQ(b.pending(), 45);
  EXPECT_EQ(g_fences, 3);
  EXPECT_EQ(g_waited, (std::vector<long>{1, 2}));
  EXPECT_EQ(g_deleted, (std::vector<long>{1, 2}));
  b.end(gl);
  EXPECT_EQ(g_deleted, (std::vector<long>{1, 2, 3}));
  EXPECT_EQ(g_waited.size(), 2u);
  b.begin(gl, 0);  // 0: never fences, whatever is drawn
  b.submitted(gl, 1L << 40);
  EXPECT_EQ(b.fences(), 0);
  EXPECT_EQ(g_fences, 3);
}

}  // namespace
}  // namespace terrell::testing
