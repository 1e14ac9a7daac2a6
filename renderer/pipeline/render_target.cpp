// Terrell pipeline: render targets (see render_target.h).
#include "renderer/pipeline/render_target.h"

#include <string>

#include "renderer/physics/cube.h"

namespace terrell::pipeline {

namespace {

GLenum pixel_type(GLenum format) {
  return format == GL_SRGB8_ALPHA8 ? GL_UNSIGNED_BYTE
         : format == GL_RGBA16F    ? GL_HALF_FLOAT
                                   : GL_FLOAT;
}

}  // namespace

GLenum gl_format(TargetFormat format) {
  switch (format) {
    case TargetFormat::rgba16f: return GL_RGBA16F;
    case TargetFormat::rgba32f: return GL_RGBA32F;
    case TargetFormat::srgb8: break;
  }
  return GL_SRGB8_ALPHA8;
}

void allocate_texture(const gl::Api& gl, GLenum target, GLuint id, GLenum format, int width,
                      int height) {
  gl.BindTexture(target, id);
  if (target == GL_TEXTURE_CUBE_MAP) {
    for (int f = 0; f < physics::kFaceCount; ++f) {
      gl.TexImage2D(static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), 0,
                    static_cast<GLint>(format), width, height, 0, GL_RGBA, pixel_type(format),
                    nullptr);
    }
  } else {
    gl.TexImage2D(target, 0, static_cast<GLint>(format), width, height, 0, GL_RGBA,
                  pixel_type(format), nullptr);
  }
  gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  // Clamp: a face's edge texels must not blend with the opposite edge (seams).
  gl.TexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (target == GL_TEXTURE_CUBE_MAP) gl.TexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  gl.BindTexture(target, 0);
}

Status make_target(const gl::Api& gl, Target& t, int width, int height, GLenum format,
                   bool renderbuffer) {
  if (t.fbo && t.width == width && t.height == height && t.format == format &&
      t.renderbuffer == renderbuffer) {
    return {};
  }
  t = Target{};
  t.fbo = gl::make_framebuffer(gl);
  t.depth = gl::make_renderbuffer(gl);
  gl.BindRenderbuffer(GL_RENDERBUFFER, t.depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo.id());
  if (renderbuffer) {
    t.color = gl::make_renderbuffer(gl);
    gl.BindRenderbuffer(GL_RENDERBUFFER, t.color.id());
    gl.RenderbufferStorage(GL_RENDERBUFFER, format, width, height);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.color.id());
  } else {
    t.color_texture = gl::make_texture(gl);
    allocate_texture(gl, GL_TEXTURE_2D, t.color_texture.id(), format, width, height);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                            t.color_texture.id(), 0);
  }
  gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth.id());
  const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    t = Target{};
    return make_error(ErrorCode::gl, "render target " + std::to_string(width) + "x" +
                                         std::to_string(height) + " is incomplete");
  }
  t.width = width;
  t.height = height;
  t.format = format;
  t.renderbuffer = renderbuffer;
  return gl::check_errors(gl, "render target allocation");
}

Status attach(const gl::Api& gl, const gl::Framebuffer& fbo, GLenum target, GLuint id,
              const gl::Renderbuffer& depth, const char* what) {
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
  gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, target, id, 0);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth.id());
  if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    return make_error(ErrorCode::gl, std::string(what) + " is incomplete");
  }
  return {};
}

void ensure_depth(const gl::Api& gl, gl::Renderbuffer& depth, int& have_w, int& have_h, int w,
                  int h, bool exact) {
  const bool fits = exact ? (have_w == w && have_h == h) : (have_w >= w && have_h >= h);
  if (depth && fits) return;
  depth = gl::make_renderbuffer(gl);
  gl.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
  gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
  have_w = w;
  have_h = h;
}

}  // namespace terrell::pipeline
