// Terrell service: the frame sequences of `terrell render` (see render_sequence.h).
#include "service/render_sequence.h"

#include <cmath>
#include <string>

#include <glm/gtc/quaternion.hpp>

namespace terrell::service {

api::RenderRequest sequence_frame(const api::RenderRequest& base, const pipeline::View& resolved,
                                  const SequenceOptions& sequence, int k) {
  api::RenderRequest r = base;
  const int n = std::max(1, sequence.frames);
  if (sequence.beta0 && sequence.beta1) {
    const double speed = glm::length(base.observer.velocity);
    const glm::dvec3 dir =
        speed > 0.0 ? base.observer.velocity / speed : glm::dvec3(0.0, 0.0, -1.0);
    const double eta0 = std::atanh(*sequence.beta0), eta1 = std::atanh(*sequence.beta1);
    const double f = n > 1 ? static_cast<double>(k) / (n - 1) : 0.0;
    r.observer.velocity = dir * std::tanh(eta0 + (eta1 - eta0) * f);
  }
  if (sequence.pan_deg != 0.0) {
    const double turn = glm::radians(sequence.pan_deg) * k / n;
    const glm::dquat q = glm::angleAxis(turn, glm::dvec3(0.0, 1.0, 0.0)) * resolved.orientation;
    r.observer.position = resolved.position;
    r.observer.orientation = glm::dvec4(q.x, q.y, q.z, q.w);
    r.observer.look_at.reset();
    r.observer.up.reset();
    r.image.fov_y = glm::degrees(resolved.fov_y);
  }
  return r;
}

Result<std::pair<double, double>> parse_sweep(const std::string& text) {
  const auto colon = text.find(':');
  auto bad = [&] {
    return make_error(ErrorCode::invalid_argument,
                      "--velocity-sweep: expected B0:B1 with 0 <= B < 1 (got '" + text + "')",
                      "velocity-sweep");
  };
  if (colon == std::string::npos) return bad();
  try {
    std::size_t used0 = 0, used1 = 0;
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    const double b0 = std::stod(a, &used0), b1 = std::stod(b, &used1);
    if (used0 != a.size() || used1 != b.size()) return bad();
    if (!(b0 >= 0.0 && b0 < 1.0 && b1 >= 0.0 && b1 < 1.0)) return bad();
    return std::pair{b0, b1};
  } catch (const std::exception&) {
    return bad();
  }
}

}  // namespace terrell::service
