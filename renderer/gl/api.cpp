// Terrell gl: function loading (see api.h).
#include "renderer/gl/api.h"

#include <cstring>

namespace terrell::gl {

Status Api::load(GetProc get_proc, void* user) {
#define TERRELL_GL_LOAD(name)                                                            \
  name = reinterpret_cast<decltype(name)>(get_proc("gl" #name, user));                   \
  if (name == nullptr) {                                                                 \
    return make_error(ErrorCode::gl, "OpenGL entry point gl" #name " is not available"); \
  }
  TERRELL_GL_FUNCTIONS(TERRELL_GL_LOAD)
#undef TERRELL_GL_LOAD
  return {};
}

bool Api::has_extension(const char* name) const {
  GLint n = 0;
  GetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i) {
    const auto* ext =
        reinterpret_cast<const char*>(GetStringi(GL_EXTENSIONS, static_cast<GLuint>(i)));
    if (ext != nullptr && std::strcmp(ext, name) == 0) return true;
  }
  return false;
}

static const char* error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
    case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
    default: return "GL error";
  }
}

std::string error_string(const Api& gl) {
  const GLenum e = gl.GetError();
  return e == GL_NO_ERROR ? std::string() : std::string(error_name(e));
}

Status check_errors(const Api& gl, const char* what) {
  std::string all;
  for (int i = 0; i < 16; ++i) {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) break;
    if (!all.empty()) all += ", ";
    all += error_name(e);
  }
  if (all.empty()) return {};
  return make_error(ErrorCode::gl, std::string(what) + " failed: " + all);
}

}  // namespace terrell::gl
