// Terrell context: backend choice and the checks every context passes (see context.h).
#include "renderer/context/context.h"

#include <cstdlib>
#include <memory>
#include <string>

#include "renderer/context/egl_context.h"
#include "renderer/context/osmesa_context.h"
#include "renderer/gl/api.h"

namespace terrell::context {

Result<Backend> parse_backend(const std::string& name) {
  return parse_enum(kBackendNames, name, "backend", "backend");
}

const char* to_string(Backend backend) { return enum_name(kBackendNames, backend); }

static std::string gl_string(const gl::Api& gl, GLenum name) {
  const auto* s = reinterpret_cast<const char*>(gl.GetString(name));
  return s != nullptr ? std::string(s) : std::string();
}

std::string mesa_version(const std::string& gl_version) {
  static const std::string kMesa = "Mesa ";
  const std::size_t at = gl_version.find(kMesa);
  if (at == std::string::npos) return {};
  const std::size_t from = at + kMesa.size();
  return gl_version.substr(from, gl_version.find(' ', from) - from);
}

Context::Context() : gl_(std::make_unique<gl::Api>()) {}
Context::~Context() = default;
const gl::Api& Context::gl() const { return *gl_; }

Status Context::finish_init(GetProc get_proc, void* user) {
  gl::Api& gl = *gl_;
  if (auto st = gl.load(get_proc, user); !st) return st;
  info_.vendor = gl_string(gl, GL_VENDOR);
  info_.renderer = gl_string(gl, GL_RENDERER);
  info_.version = gl_string(gl, GL_VERSION);
  info_.glsl = gl_string(gl, GL_SHADING_LANGUAGE_VERSION);
  info_.mesa = mesa_version(info_.version);
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &info_.max_texture_size);
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &info_.max_renderbuffer_size);
  GLint major = 0, minor = 0;
  gl.GetIntegerv(GL_MAJOR_VERSION, &major);
  gl.GetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    return make_error(ErrorCode::gl,
                      "OpenGL 3.3 or newer is required (context has '" + info_.version + "')");
  }
  // The relativistic stage uses fixed-function calls: a core profile would reject them.
  GLint mask = 0;
  if (major * 10 + minor >= 32) gl.GetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
  if ((mask & GL_CONTEXT_CORE_PROFILE_BIT) != 0 &&
      (mask & GL_CONTEXT_COMPATIBILITY_PROFILE_BIT) == 0) {
    return make_error(ErrorCode::gl,
                      "a compatibility-profile context is required (got a core "
                      "profile: '" +
                          info_.version + "')");
  }
  return gl::check_errors(gl, "context initialisation");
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
