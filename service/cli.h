// Terrell service: the command line (`terrell render`, `terrell info`). Same code path as the
// HTTP service: options become an api::RenderRequest, rendered by api::render_to_image.
#pragma once

namespace terrell::service {

int run_cli(int argc, char** argv);

}  // namespace terrell::service
