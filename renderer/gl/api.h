// Terrell gl: the OpenGL entry points Terrell uses, loaded per context through the context's
// get-proc-address (eglGetProcAddress, OSMesaGetProcAddress). Nothing links libGL: a process
// can hold EGL and OSMesa contexts side by side. Call as gl.Clear(...), gl.BindTexture(...).
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1  // prototypes only feed decltype below; nothing is linked
#endif
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>

#include "renderer/core/result.h"

namespace terrell::gl {

// X(name): glName is loaded into Api::name.
#define TERRELL_GL_FUNCTIONS(X)                                                                    \
  /* OpenGL 1.1, fixed function included (compatibility profile) */                                \
  X(Enable)                                                                                        \
  X(Disable) X(Viewport) X(Scissor) X(Clear) X(ClearColor) X(ClearDepth) X(DepthFunc) X(DepthMask) \
      X(ColorMask) X(CullFace) X(FrontFace) X(BlendFunc) X(PixelStorei) X(ReadPixels)              \
          X(ReadBuffer) X(DrawBuffer) X(GetIntegerv) X(GetFloatv) X(GetString) X(GetError)         \
              X(Finish) X(Flush) X(GenTextures) X(DeleteTextures) X(BindTexture) X(TexImage2D)     \
                  X(TexSubImage2D) X(TexParameteri) X(TexParameterf) X(CopyTexImage2D)             \
                      X(CopyTexSubImage2D) X(DrawArrays) X(DrawElements) X(PointSize) X(LineWidth) \
                          X(PolygonOffset) X(MatrixMode) X(LoadMatrixd) X(LoadIdentity)            \
                              X(EnableClientState) X(DisableClientState) X(VertexPointer)          \
                                  X(TexCoordPointer) X(ColorPointer) X(TexEnvi) X(Color4f)         \
                                      X(ShadeModel) X(IsEnabled) /* OpenGL 1.3 - 4.x */            \
      X(ActiveTexture) X(ClientActiveTexture) X(GenerateMipmap) X(GenFramebuffers) X(              \
          DeleteFramebuffers) X(BindFramebuffer) X(FramebufferTexture2D)                           \
          X(FramebufferRenderbuffer) X(CheckFramebufferStatus) X(GenRenderbuffers) X(              \
              DeleteRenderbuffers) X(BindRenderbuffer) X(RenderbufferStorage) X(BlitFramebuffer)   \
              X(DrawBuffers) X(GenBuffers) X(DeleteBuffers) X(BindBuffer) X(BufferData)            \
                  X(BufferSubData) X(GenVertexArrays) X(DeleteVertexArrays) X(BindVertexArray) X(  \
                      VertexAttribPointer) X(EnableVertexAttribArray) X(DisableVertexAttribArray)  \
                      X(VertexAttrib4f) X(CreateShader) X(ShaderSource) X(CompileShader)           \
                          X(GetShaderiv) X(GetShaderInfoLog) X(DeleteShader) X(CreateProgram)      \
                              X(AttachShader) X(LinkProgram) X(GetProgramiv) X(GetProgramInfoLog)  \
                                  X(DeleteProgram) X(UseProgram) X(GetUniformLocation)             \
                                      X(BindAttribLocation) X(Uniform1i) X(Uniform1f) X(Uniform2f) \
                                          X(Uniform2fv) X(Uniform3f) X(Uniform4f) X(Uniform3fv)    \
                                              X(Uniform4fv) X(Uniform1fv) X(Uniform1iv)            \
                                                  X(UniformMatrix3fv) X(UniformMatrix4fv)          \
                                                      X(BlendFuncSeparate) X(FenceSync)            \
                                                          X(ClientWaitSync) X(DeleteSync)          \
                                                              X(GenQueries) X(DeleteQueries)       \
                                                                  X(BeginQuery) X(EndQuery)        \
                                                                      X(GetQueryObjectui64v)       \
                                                                          X(GetStringi)

// A context's function table. Copyable plain data; load() fills every pointer or fails.
struct Api {
#define TERRELL_GL_DECLARE(name) decltype(&::gl##name) name = nullptr;
  TERRELL_GL_FUNCTIONS(TERRELL_GL_DECLARE)
#undef TERRELL_GL_DECLARE

  using GetProc = void* (*)(const char* name, void* user);
  // Loads every entry point; fails naming the first one missing.
  Status load(GetProc get_proc, void* user);
  // True when the context advertises the extension (glGetStringi).
  bool has_extension(const char* name) const;
};

// The last GL error as text ("GL_INVALID_OPERATION"), or empty when there is none.
std::string error_string(const Api& gl);

// Drains glGetError; returns an ErrorCode::gl error naming `what` when any error was set.
Status check_errors(const Api& gl, const char* what);

}  // namespace terrell::gl
