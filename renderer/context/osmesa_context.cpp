// Terrell context: OSMesa through dlopen (see osmesa_context.h).
#include "renderer/context/osmesa_context.h"

#include <dlfcn.h>

#include <vector>

#include "renderer/context/context.h"

#ifdef TERRELL_WITH_OSMESA
#include <GL/osmesa.h>
#endif

namespace terrell::context {

bool osmesa_available_in_build() {
#ifdef TERRELL_WITH_OSMESA
  return true;
#else
  return false;
#endif
}

#ifdef TERRELL_WITH_OSMESA
namespace {

struct OsMesaLib {
  void* handle = nullptr;
  decltype(&::OSMesaCreateContextAttribs) create = nullptr;
  decltype(&::OSMesaMakeCurrent) make_current = nullptr;
  decltype(&::OSMesaDestroyContext) destroy = nullptr;
  decltype(&::OSMesaGetProcAddress) get_proc = nullptr;
  std::string error;
};

const OsMesaLib& lib() {
  static const OsMesaLib l = [] {
    OsMesaLib x;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
      x.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (x.handle != nullptr) break;
    }
    if (x.handle == nullptr) {
      x.error = "libOSMesa could not be opened (install libosmesa6; Mesa 25.1 removed OSMesa)";
      return x;
    }
    x.create = reinterpret_cast<decltype(x.create)>(dlsym(x.handle, "OSMesaCreateContextAttribs"));
    x.make_current =
        reinterpret_cast<decltype(x.make_current)>(dlsym(x.handle, "OSMesaMakeCurrent"));
    x.destroy = reinterpret_cast<decltype(x.destroy)>(dlsym(x.handle, "OSMesaDestroyContext"));
    x.get_proc = reinterpret_cast<decltype(x.get_proc)>(dlsym(x.handle, "OSMesaGetProcAddress"));
    if (!x.create || !x.make_current || !x.destroy || !x.get_proc)
      x.error = "libOSMesa lacks OSMesaCreateContextAttribs";
    return x;
  }();
  return l;
}

void* osmesa_get_proc(const char* name, void*) {
  return reinterpret_cast<void*>(lib().get_proc(name));
}

class OsMesaContext final : public Context {
 public:
  ~OsMesaContext() override {
    if (ctx_ != nullptr) lib().destroy(ctx_);
  }

  Status init() {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           0};
    ctx_ = lib().create(attribs, nullptr);
    if (ctx_ == nullptr) return make_error(ErrorCode::gl, "OSMesaCreateContextAttribs failed");
    info_.backend = "osmesa";
    if (auto st = make_current(); !st) return st;
    return finish_init(&osmesa_get_proc, nullptr);
  }

  Status make_current() override {
    // Everything renders into FBOs; the 16x16 buffer only completes the default framebuffer.
    if (lib().make_current(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, kSize, kSize) != GL_TRUE) {
      return make_error(ErrorCode::gl, "OSMesaMakeCurrent failed");
    }
    return {};
  }

  void release_current() override { lib().make_current(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0); }

 private:
  static constexpr int kSize = 16;
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_ = std::vector<unsigned char>(kSize * kSize * 4);
};

}  // namespace

Result<std::unique_ptr<Context>> create_osmesa_context() {
  if (!lib().error.empty()) return make_error(ErrorCode::gl, lib().error, "backend");
  auto ctx = std::unique_ptr<OsMesaContext>(new OsMesaContext());
  if (auto st = ctx->init(); !st) return st.error();
  return std::unique_ptr<Context>(std::move(ctx));
}
#else
Result<std::unique_ptr<Context>> create_osmesa_context() {
  return make_error(ErrorCode::unsupported,
                    "this build has no OSMesa backend (TERRELL_WITH_OSMESA=OFF)", "backend");
}
#endif

}  // namespace terrell::context
