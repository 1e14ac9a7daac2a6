// Terrell context: headless OpenGL contexts behind one interface. Each way of making one is
// its own small class (EGL device, EGL surfaceless, OSMesa); create_context() picks.
// A context is current on one thread at a time: give each render worker its own.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/gl/api.h"

namespace terrell::context {

enum class Backend { egl, osmesa };

Result<Backend> parse_backend(const std::string& name);  // "egl" | "osmesa"
const char* to_string(Backend backend);

struct ContextOptions {
  Backend backend = Backend::egl;
  // EGL device index from eglQueryDevicesEXT; -1 = TERRELL_EGL_DEVICE from the environment,
  // else device 0, else the surfaceless platform.
  int egl_device = -1;
};

struct ContextInfo {
  std::string backend;   // "egl-device", "egl-surfaceless" or "osmesa"
  std::string device;    // which EGL device ("#0 EGL_MESA_device_software"), empty otherwise
  std::string vendor;    // GL_VENDOR
  std::string renderer;  // GL_RENDERER
  std::string version;   // GL_VERSION
  std::string glsl;      // GL_SHADING_LANGUAGE_VERSION
  int max_texture_size = 0;
  int max_renderbuffer_size = 0;
};

class Context {
 public:
  virtual ~Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Makes the context current on the calling thread (it must not be current elsewhere).
  virtual Status make_current() = 0;
  virtual void release_current() = 0;

  const gl::Api& gl() const { return gl_; }
  const ContextInfo& info() const { return info_; }

 protected:
  Context() = default;
  // Called by backends once current: loads the function table, reads the GL strings, checks
  // for the compatibility profile and the features the pipeline needs.
  Status finish_init(gl::Api::GetProc get_proc, void* user);

  gl::Api gl_;
  ContextInfo info_;
};

// Makes a context with the options and makes it current on the calling thread.
Result<std::unique_ptr<Context>> create_context(const ContextOptions& options = {});

// The EGL devices visible to this process (index: description), for `terrell info`.
std::vector<std::string> list_egl_devices();

// Whether this build has the OSMesa backend (a build option; Mesa removed OSMesa in 25.1).
bool osmesa_available_in_build();

}  // namespace terrell::context
