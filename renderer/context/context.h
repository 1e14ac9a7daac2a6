// Terrell context: headless OpenGL contexts behind one interface. Each way of making one is
// its own small class (EGL device, EGL surfaceless, OSMesa); create_context() picks.
// A context is current on one thread at a time: give each render worker its own.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "renderer/core/enum_names.h"
#include "renderer/core/result.h"

namespace terrell::gl {
struct Api;  // renderer/gl/api.h: the GL entry points (only GL code includes it)
}

namespace terrell::context {

enum class Backend { egl, osmesa };
inline constexpr std::array<EnumName<Backend>, 2> kBackendNames{{
    {Backend::egl, "egl"},
    {Backend::osmesa, "osmesa"},
}};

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
  std::string mesa;      // the Mesa version in GL_VERSION ("25.0.7-2~bpo12+1"), empty if not Mesa
  int max_texture_size = 0;
  int max_renderbuffer_size = 0;
};

class Context {
 public:
  virtual ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Makes the context current on the calling thread (it must not be current elsewhere).
  virtual Status make_current() = 0;
  virtual void release_current() = 0;

  // The GL entry points of this context (for GL code: renderer/{gl,pipeline}).
  const gl::Api& gl() const;
  const ContextInfo& info() const { return info_; }

 protected:
  Context();
  // How a backend resolves GL entry points (eglGetProcAddress, OSMesaGetProcAddress).
  using GetProc = void* (*)(const char* name, void* user);
  // Called by backends once current: loads the function table, reads the GL strings, checks
  // for the compatibility profile and the features the pipeline needs.
  Status finish_init(GetProc get_proc, void* user);

  std::unique_ptr<gl::Api> gl_;
  ContextInfo info_;
};

// Makes a context with the options and makes it current on the calling thread.
Result<std::unique_ptr<Context>> create_context(const ContextOptions& options = {});

// The EGL devices visible to this process (index: description), for `terrell info`.
std::vector<std::string> list_egl_devices();

// The Mesa release a GL_VERSION string names ("4.5 (Compatibility Profile) Mesa 25.0.7-2~bpo12+1"
// gives "25.0.7-2~bpo12+1"); empty when the driver is not Mesa (NVIDIA's, for one).
std::string mesa_version(const std::string& gl_version);

// Whether this build has the OSMesa backend (a build option; Mesa removed OSMesa in 25.1).
bool osmesa_available_in_build();

}  // namespace terrell::context
