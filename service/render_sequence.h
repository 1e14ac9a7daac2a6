// Terrell service: the frame sequences of `terrell render --repeat N`: a velocity sweep at one
// place (--velocity-sweep B0:B1, speeds evenly spaced in rapidity) and a look-around (--pan DEG,
// the view turned about world +Y), alone or together, so that the CLI shows what the sky cache
// saves without a server.
#pragma once

#include <optional>

#include "api/render_request.h"
#include "renderer/pipeline/frame.h"

namespace terrell::service {

struct SequenceOptions {
  std::optional<double> beta0, beta1;  // --velocity-sweep: the first and last speed
  double pan_deg = 0.0;                // --pan: the turn over the whole sequence
  int frames = 1;                      // --repeat
  bool active() const { return beta0.has_value() || pan_deg != 0.0; }
};

// Frame k (0 .. frames - 1) of the sequence from `base`, whose view resolved to `resolved`:
// the speed tanh(eta0 + (eta1 - eta0) k / (frames - 1)) along the base velocity's direction
// (-Z when it is zero), the orientation turned by pan_deg k / frames about world +Y.
api::RenderRequest sequence_frame(const api::RenderRequest& base, const pipeline::View& resolved,
                                  const SequenceOptions& sequence, int k);

// "B0:B1" with 0 <= B < 1 each.
Result<std::pair<double, double>> parse_sweep(const std::string& text);

}  // namespace terrell::service
