// Terrell context: backend choice and the checks every context passes (see context.h).
#include "renderer/context/context.h"

#include <cstdlib>
#include <string>

#include "renderer/context/egl_context.h"
#include "renderer/context/osmesa_context.h"

namespace terrell::context {

Result<Backend> parse_backend(const std::string& name) {
  if (name == "egl") return Backend::egl;
  if (name == "osmesa") return Backend::osmesa;
  return make_error(ErrorCode::invalid_argument,
                    "backend must be 'egl' or 'osmesa' (got '" + name + "')", "backend");
}

const char* to_string(Backend backend) { return backend == Backend::egl ? "egl" : "osmesa"; }

static std::string gl_string(const gl::Api& gl, GLenum name) {
  const auto* s = reinterpret_cast<const char*>(gl.GetString(name));
  return s != nullptr ? std::string(s) : std::string();
}

Status Context::finish_init(gl::Api::GetProc get_proc, void* user) {
  if (auto st = gl_.load(get_proc, user); !st) return st;
  info_.vendor = gl_string(gl_, GL_VENDOR);
  info_.renderer = gl_string(gl_, GL_RENDERER);
  info_.version = gl_string(gl_, GL_VERSION);
  info_.glsl = gl_string(gl_, GL_SHADING_LANGUAGE_VERSION);
  gl_.GetIntegerv(GL_MAX_TEXTURE_SIZE, &info_.max_texture_size);
  gl_.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &info_.max_renderbuffer_size);
  GLint major = 0, minor = 0;
  gl_.GetIntegerv(GL_MAJOR_VERSION, &major);
  gl_.GetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    return make_error(ErrorCode::gl,
                      "OpenGL 3.3 or newer is required (context has '" + info_.version + "')");
  }
  // The relativistic stage uses fixed-function calls: a core profile would reject them.
  GLint mask = 0;
  if (major * 10 + minor >= 32) gl_.GetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
  if ((mask & GL_CONTEXT_CORE_PROFILE_BIT) != 0 &&
      (mask & GL_CONTEXT_COMPATIBILITY_PROFILE_BIT) == 0) {
    return make_error(ErrorCode::gl,
                      "a compatibility-profile context is required (got a core "
                      "profile: '" +
                          info_.version + "')");
  }
  return gl::check_errors(gl_, "context initialisation");
}

Result<std::unique_ptr<Context>> create_context(const ContextOptions& options) {
  if (options.backend == Backend::osmesa) return create_osmesa_context();
  int device = options.egl_device;
  bool explicit_device = device >= 0;
  if (device < 0) {
    if (const char* env = std::getenv("TERRELL_EGL_DEVICE"); env != nullptr && *env != '\0') {
      char* end = nullptr;
      const long v = std::strtol(env, &end, 10);
      if (end == env || *end != '\0' || v < 0 || v > 1024) {
        return make_error(
            ErrorCode::invalid_argument,
            std::string("TERRELL_EGL_DEVICE must be a device index (got '") + env + "')",
            "egl_device");
      }
      device = static_cast<int>(v);
      explicit_device = true;
    }
  }
  return create_egl_context(explicit_device ? device : 0, explicit_device);
}

}  // namespace terrell::context
