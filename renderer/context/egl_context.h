// Terrell context: EGL, on the device platform (EGL_EXT_platform_device, pick a device by
// index) with a fallback to EGL_MESA_platform_surfaceless. Renders into FBOs; the surface
// is a tiny pbuffer (or none, with EGL_KHR_surfaceless_context).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "renderer/context/context.h"

namespace terrell::context {

// device: index into eglQueryDevicesEXT. When `required` is false and the device platform is
// unavailable, the surfaceless platform is tried instead.
Result<std::unique_ptr<Context>> create_egl_context(int device, bool required);

}  // namespace terrell::context
