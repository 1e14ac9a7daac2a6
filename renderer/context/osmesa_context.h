// Terrell context: OSMesa (Mesa's off-screen renderer, removed in Mesa 25.1). libOSMesa is
// opened at run time, so a build works, and says why, where it is missing.
#pragma once

#include <memory>

#include "renderer/context/context.h"

namespace terrell::context {

Result<std::unique_ptr<Context>> create_osmesa_context();

}  // namespace terrell::context
