// Terrell api: camera paths for batches (see batch_path.h): position by lerp, orientation by
// shortest-path slerp, velocity linearly in rapidity.
#include "api/batch_path.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/gtc/quaternion.hpp>

namespace terrell::api {

namespace {

// The largest double below 1: speeds are kept strictly below c.
const double kBelowOne = std::nextafter(1.0, 0.0);

// Rapidity vector w = atanh(|beta|) beta_hat.
glm::dvec3 rapidity(const glm::dvec3& beta) {
  const double speed = glm::length(beta);
  if (!(speed > 0.0)) return glm::dvec3(0.0);
  return (std::atanh(std::min(speed, kBelowOne)) / speed) * beta;
}

glm::dvec3 lerp(const glm::dvec3& a, const glm::dvec3& b, double t) {
  if (a == b || t <= 0.0) return a;
  if (t >= 1.0) return b;
  return (1.0 - t) * a + t * b;
}

glm::dquat slerp_shortest(const glm::dquat& a, glm::dquat b, double t) {
  if (t <= 0.0) return a;
  if (t >= 1.0) return b;
  if (glm::dot(a, b) < 0.0) b = -b;
  if (a == b) return a;
  return glm::normalize(glm::slerp(a, b, t));
}

}  // namespace

glm::dvec3 interpolate_velocity(const glm::dvec3& a, const glm::dvec3& b, double t) {
  if (a == b || t <= 0.0) return a;
  if (t >= 1.0) return b;
  const glm::dvec3 w = (1.0 - t) * rapidity(a) + t * rapidity(b);
  const double magnitude = glm::length(w);
  if (!(magnitude > 0.0)) return glm::dvec3(0.0);
  glm::dvec3 beta = (std::tanh(magnitude) / magnitude) * w;
  // tanh rounds to 1 for large rapidities; keep |beta| < 1.
  if (!(glm::length(beta) < 1.0)) beta *= (1.0 - 1e-12) / glm::length(beta);
  return beta;
}

namespace {

// The path at parameter p in [0, segments]: segment floor(p), fraction p - floor(p).
Keyframe at_parameter(const std::vector<Keyframe>& keys, double p) {
  const std::size_t segments = keys.size() - 1;
  if (segments == 0 || p <= 0.0) return keys.front();
  if (p >= static_cast<double>(segments)) return keys.back();
  const std::size_t seg = std::min(static_cast<std::size_t>(std::floor(p)), segments - 1);
  const double u = p - static_cast<double>(seg);
  const Keyframe& a = keys[seg];
  const Keyframe& b = keys[seg + 1];
  Keyframe k;
  k.position = lerp(a.position, b.position, u);
  k.orientation = slerp_shortest(a.orientation, b.orientation, u);
  k.velocity = interpolate_velocity(a.velocity, b.velocity, u);
  k.time = a.time + (b.time - a.time) * u;
  return k;
}

// The proper time tau(p) of a timed path: d tau / dp = (dt / dp) / gamma(beta(p)), integrated
// by Simpson's rule over kSteps steps a segment (tabulated), and over the part of a step to p.
class ProperTime {
 public:
  static constexpr int kSteps = 64;
  explicit ProperTime(const std::vector<Keyframe>& keys)
      : keys_(keys), table_((keys.size() - 1) * kSteps + 1, 0.0) {
    for (std::size_t k = 0; k + 1 < table_.size(); ++k) {
      table_[k + 1] = table_[k] + simpson(node(k), node(k + 1));
    }
  }
  double total() const { return table_.back(); }
  double at(double p) const {
    const double x = std::clamp(p * kSteps, 0.0, static_cast<double>(table_.size() - 1));
    const auto k = std::min(static_cast<std::size_t>(x), table_.size() - 2);
    return table_[k] + simpson(node(k), x / kSteps);
  }
  // The parameter whose proper time is `target`: bisection inside the table's step.
  double parameter(double target) const {
    const auto it = std::lower_bound(table_.begin(), table_.end(), target);
    if (it == table_.begin()) return 0.0;
    if (it == table_.end()) return node(table_.size() - 1);
    const auto k = static_cast<std::size_t>(it - table_.begin()) - 1;
    double lo = node(k), hi = node(k + 1);
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (at(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

 private:
  static double node(std::size_t k) { return static_cast<double>(k) / kSteps; }
  double rate(double p) const {
    const std::size_t segments = keys_.size() - 1;
    const std::size_t seg = std::min(static_cast<std::size_t>(std::floor(p)), segments - 1);
    const double u = std::clamp(p - static_cast<double>(seg), 0.0, 1.0);
    const glm::dvec3 b = interpolate_velocity(keys_[seg].velocity, keys_[seg + 1].velocity, u);
    const double speed = glm::length(b);
    return (keys_[seg + 1].time - keys_[seg].time) * std::sqrt((1.0 - speed) * (1.0 + speed));
  }
  double simpson(double p0, double p1) const {
    if (!(p1 > p0)) return 0.0;
    return (p1 - p0) / 6.0 * (rate(p0) + 4.0 * rate(0.5 * (p0 + p1)) + rate(p1));
  }
  const std::vector<Keyframe>& keys_;
  std::vector<double> table_;
};

// The parameter at world time t (times strictly increasing along the keys).
double parameter_at_time(const std::vector<Keyframe>& keys, double t) {
  for (std::size_t seg = 0; seg + 1 < keys.size(); ++seg) {
    if (t <= keys[seg + 1].time || seg + 2 == keys.size()) {
      const double span = keys[seg + 1].time - keys[seg].time;
      return static_cast<double>(seg) +
             std::clamp(span > 0.0 ? (t - keys[seg].time) / span : 0.0, 0.0, 1.0);
    }
  }
  return 0.0;
}

}  // namespace

std::vector<Keyframe> sample_path(const std::vector<Keyframe>& keys, int frames, bool timed,
                                  PathSpacing spacing) {
  std::vector<Keyframe> out;
  if (keys.empty() || frames < 1) return out;
  out.reserve(static_cast<std::size_t>(frames));
  const std::size_t segments = keys.size() - 1;
  const auto last = static_cast<double>(segments);
  auto fraction = [frames](int i) {
    return frames > 1 ? static_cast<double>(i) / static_cast<double>(frames - 1) : 0.0;
  };
  if (!timed || segments == 0) {
    for (int i = 0; i < frames; ++i) {
      Keyframe k = at_parameter(keys, i == frames - 1 && frames > 1 ? last : fraction(i) * last);
      if (!timed) k.time = 0.0;
      k.proper_time = 0.0;
      out.push_back(k);
    }
    return out;
  }
  const ProperTime tau(keys);
  const double t0 = keys.front().time, t1 = keys.back().time;
  for (int i = 0; i < frames; ++i) {
    double p = spacing == PathSpacing::proper_time
                   ? tau.parameter(fraction(i) * tau.total())
                   : parameter_at_time(keys, t0 + fraction(i) * (t1 - t0));
    if (i == 0) p = 0.0;
    if (i == frames - 1 && frames > 1) p = last;
    Keyframe k = at_parameter(keys, p);
    k.proper_time = tau.at(p);
    out.push_back(k);
  }
  return out;
}

}  // namespace terrell::api
