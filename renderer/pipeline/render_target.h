// Terrell pipeline: render targets and texture storage. A Target is a colour + depth
// framebuffer of one size and format, reallocated only when either changes.
#pragma once

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/pipeline/frame_plan.h"

namespace terrell::pipeline {

// The colour is a texture (so later passes can sample it) unless `renderbuffer` (the paper's
// back buffer for the face copies).
struct Target {
  gl::Framebuffer fbo;
  gl::Texture color_texture;
  gl::Renderbuffer color, depth;
  int width = 0, height = 0;
  GLenum format = 0;
  bool renderbuffer = false;
};

GLenum gl_format(TargetFormat format);  // GL_SRGB8_ALPHA8, GL_RGBA16F, GL_RGBA32F

// Allocates level 0 of a 2D texture or of every cube face, linear filtering, clamped to edge.
void allocate_texture(const gl::Api& gl, GLenum target, GLuint id, GLenum format, int width,
                      int height);

// Makes `t` a complete target of this size and format (kept as it is when it already is one).
Status make_target(const gl::Api& gl, Target& t, int width, int height, GLenum format,
                   bool renderbuffer = false);

// A framebuffer's colour attachment `id` (level 0 of `target`) and depth renderbuffer `depth`,
// bound to GL_FRAMEBUFFER; an error naming `what` when incomplete (then nothing stays bound).
Status attach(const gl::Api& gl, const gl::Framebuffer& fbo, GLenum target, GLuint id,
              const gl::Renderbuffer& depth, const char* what);

// A depth renderbuffer of at least w x h (exactly, when `exact`), reallocated when it is not.
void ensure_depth(const gl::Api& gl, gl::Renderbuffer& depth, int& have_w, int& have_h, int w,
                  int h, bool exact);

}  // namespace terrell::pipeline
