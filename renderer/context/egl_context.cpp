// Terrell context: EGL device / surfaceless contexts (see egl_context.h).
#include "renderer/context/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace terrell::context {

namespace {

struct EglExt {
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
};

const EglExt& ext() {
  static const EglExt e = [] {
    EglExt x;
    x.query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    x.query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    x.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    return x;
  }();
  return e;
}

bool client_has(const char* name) {
  const char* exts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (exts == nullptr) return false;
  const std::string_view all(exts), want(name);
  for (std::size_t at = 0; at < all.size();) {  // space-separated names
    const std::size_t end = std::min(all.find(' ', at), all.size());
    if (all.substr(at, end - at) == want) return true;
    at = end + 1;
  }
  return false;
}

std::string egl_error() {
  const EGLint e = eglGetError();
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(e));
  return buf;
}

// EGL displays are process-wide and eglTerminate kills every context on one, so displays are
// initialised once and reference-counted by the contexts using them.
std::mutex g_display_mutex;
std::map<EGLDisplay, int> g_display_refs;

Status acquire_display(EGLDisplay dpy) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  int& refs = g_display_refs[dpy];
  if (refs == 0) {
    EGLint major = 0, minor = 0;
    if (eglInitialize(dpy, &major, &minor) != EGL_TRUE) {
      g_display_refs.erase(dpy);
      return make_error(ErrorCode::gl, "eglInitialize failed: " + egl_error());
    }
  }
  ++refs;
  return {};
}

void release_display(EGLDisplay dpy) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  auto it = g_display_refs.find(dpy);
  if (it == g_display_refs.end()) return;
  if (--it->second == 0) {
    eglTerminate(dpy);
    g_display_refs.erase(it);
  }
}

std::vector<EGLDeviceEXT> query_devices() {
  std::vector<EGLDeviceEXT> devices;
  if (ext().query_devices == nullptr) return devices;
  EGLint n = 0;
  if (ext().query_devices(0, nullptr, &n) != EGL_TRUE || n <= 0) return devices;
  devices.resize(static_cast<std::size_t>(n));
  if (ext().query_devices(n, devices.data(), &n) != EGL_TRUE) return {};
  devices.resize(static_cast<std::size_t>(n));
  return devices;
}

std::string describe_device(EGLDeviceEXT device, int index) {
  std::string d = "#" + std::to_string(index);
  if (ext().query_device_string != nullptr) {
    if (const char* exts = ext().query_device_string(device, EGL_EXTENSIONS); exts != nullptr) {
      d += std::string(" ") + exts;
    }
#ifdef EGL_DRM_DEVICE_FILE_EXT
    if (const char* file = ext().query_device_string(device, EGL_DRM_DEVICE_FILE_EXT);
        file != nullptr) {
      d += std::string(" ") + file;
    }
#endif
  }
  eglGetError();  // the DRM query fails on the software device; that is not an error here
  return d;
}

void* egl_get_proc(const char* name, void*) {
  return reinterpret_cast<void*>(eglGetProcAddress(name));
}

class EglContext final : public Context {
 public:
  ~EglContext() override {
    if (display_ != EGL_NO_DISPLAY) {
      if (eglGetCurrentContext() == context_) {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      }
      if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
      if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
      release_display(display_);
    }
  }

  Status init(EGLDisplay display, std::string backend, std::string device) {
    if (auto st = acquire_display(display); !st) return st;
    display_ = display;
    info_.backend = std::move(backend);
    info_.device = std::move(device);
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT,
                                     EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_BIT,
                                     EGL_RED_SIZE,
                                     8,
                                     EGL_GREEN_SIZE,
                                     8,
                                     EGL_BLUE_SIZE,
                                     8,
                                     EGL_ALPHA_SIZE,
                                     8,
                                     EGL_DEPTH_SIZE,
                                     24,
                                     EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (eglChooseConfig(display_, config_attribs, &config, 1, &count) != EGL_TRUE || count < 1) {
      return make_error(ErrorCode::gl, "no pbuffer-capable OpenGL EGL config: " + egl_error());
    }
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
      return make_error(ErrorCode::gl, "eglBindAPI(EGL_OPENGL_API) failed: " + egl_error());
    }
    // No profile attributes: Mesa and NVIDIA then give the compatibility profile.
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) {
      return make_error(ErrorCode::gl, "eglCreateContext failed: " + egl_error());
    }
    // Everything renders into FBOs; a 16x16 pbuffer keeps the default framebuffer complete.
    const EGLint pbuffer_attribs[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
    surface_ = eglCreatePbufferSurface(display_, config, pbuffer_attribs);
    if (surface_ == EGL_NO_SURFACE) {
      return make_error(ErrorCode::gl, "eglCreatePbufferSurface failed: " + egl_error());
    }
    if (auto st = make_current(); !st) return st;
    return finish_init(&egl_get_proc, nullptr);
  }

  Status make_current() override {
    if (eglMakeCurrent(display_, surface_, surface_, context_) != EGL_TRUE) {
      return make_error(ErrorCode::gl, "eglMakeCurrent failed: " + egl_error());
    }
    return {};
  }

  void release_current() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
};

}  // namespace

std::vector<std::string> list_egl_devices() {
  std::vector<std::string> out;
  const auto devices = query_devices();
  for (std::size_t i = 0; i < devices.size(); ++i)
    out.push_back(describe_device(devices[i], static_cast<int>(i)));
  return out;
}

Result<std::unique_ptr<Context>> create_egl_context(int device, bool required) {
  std::string why;
  if (client_has("EGL_EXT_platform_device") && ext().get_platform_display != nullptr) {
    const auto devices = query_devices();
    if (device >= 0 && static_cast<std::size_t>(device) < devices.size()) {
      EGLDisplay dpy = ext().get_platform_display(
          EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(device)], nullptr);
      if (dpy != EGL_NO_DISPLAY) {
        auto ctx = std::unique_ptr<EglContext>(new EglContext());
        auto st = ctx->init(dpy, "egl-device",
                            describe_device(devices[static_cast<std::size_t>(device)], device));
        if (st) return std::unique_ptr<Context>(std::move(ctx));
        why = st.error().message;
      } else {
        why = "eglGetPlatformDisplayEXT(device " + std::to_string(device) +
              ") failed: " + egl_error();
      }
    } else {
      why = "EGL device " + std::to_string(device) + " does not exist (" +
            std::to_string(devices.size()) + " found)";
    }
  } else {
    why = "EGL_EXT_platform_device is not supported";
  }
  if (required) {
    return make_error(ErrorCode::gl, "cannot use EGL device " + std::to_string(device) + ": " + why,
                      "egl_device");
  }
  if (client_has("EGL_MESA_platform_surfaceless") && ext().get_platform_display != nullptr) {
    EGLDisplay dpy =
        ext().get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy != EGL_NO_DISPLAY) {
      auto ctx = std::unique_ptr<EglContext>(new EglContext());
      auto st = ctx->init(dpy, "egl-surfaceless", "");
      if (st) return std::unique_ptr<Context>(std::move(ctx));
      why += "; surfaceless: " + st.error().message;
    }
  } else {
    why += "; EGL_MESA_platform_surfaceless is not supported";
  }
  return make_error(ErrorCode::gl, "no headless EGL context could be made: " + why);
}

}  // namespace terrell::context
