// Terrell service: `terrell serve`, the HTTP service's main loop: render pool, scene store,
// batches, civetweb; SIGTERM / SIGINT drain the requests in flight and exit 0.
#pragma once

namespace terrell::service {

int run_serve(int argc, char** argv, int first);

}  // namespace terrell::service
