// Terrell api: a request's moving bodies resolved against its scene (see render_request.h).
#include <string>
#include <vector>

#include "api/render_request.h"

namespace terrell::api {

namespace {

Error bad_motion(const std::string& field, const std::string& message) {
  return make_error(ErrorCode::invalid_argument, field + " " + message, field);
}

std::string motion_field(std::size_t k) { return "scene.motions[" + std::to_string(k) + "].node"; }

// The node scene.motions[k] names: by index, or by a name exactly one node has.
Result<std::size_t> named_node(const MotionRequest& m, std::size_t k, const scene::Scene& s) {
  const std::string field = motion_field(k);
  const std::size_t n = s.nodes.size();
  if (m.node_index >= 0) {
    if (static_cast<std::size_t>(m.node_index) >= n) {
      return bad_motion(field, "names node " + std::to_string(m.node_index) +
                                   ", which does not exist (the scene has " + std::to_string(n) +
                                   " nodes)");
    }
    return static_cast<std::size_t>(m.node_index);
  }
  std::size_t found = n, count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.nodes[i].name == m.node) {
      if (count++ == 0) found = i;
    }
  }
  if (count == 0) {
    return bad_motion(field, "names \"" + m.node + "\", which no node of the scene is called");
  }
  if (count > 1) {
    return bad_motion(field, "names \"" + m.node + "\", which " + std::to_string(count) +
                                 " nodes are called: give the node's index instead");
  }
  return found;
}

}  // namespace

Result<pipeline::SceneMotion> resolve_motion(const RenderRequest& r, const scene::Scene& s) {
  pipeline::SceneMotion out;
  out.time = r.observer.time;
  const std::size_t n = s.nodes.size();
  std::vector<glm::dvec3> velocity(n);
  std::vector<int> named(n, -1);  // which scene.motions entry set the node's velocity
  for (std::size_t i = 0; i < n; ++i) velocity[i] = s.nodes[i].velocity;
  for (std::size_t k = 0; k < r.motions.size(); ++k) {
    auto node = named_node(r.motions[k], k, s);
    if (!node) return node.error();
    const std::size_t i = *node;
    if (!s.nodes[i].in_scene) {
      return bad_motion(motion_field(k), "names node " + std::to_string(i) +
                                             ", which is not in the scene being rendered");
    }
    if (named[i] >= 0) {
      return bad_motion(motion_field(k), "names node " + std::to_string(i) + ", as scene.motions[" +
                                             std::to_string(named[i]) + "] does");
    }
    named[i] = static_cast<int>(k);
    velocity[i] = r.motions[k].velocity;
  }
  // One moving node per chain: a body moves as one, its children with it.
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (velocity[i] == glm::dvec3(0.0)) continue;
    any = true;
    for (int p = s.nodes[i].parent; p >= 0; p = s.nodes[static_cast<std::size_t>(p)].parent) {
      const auto pi = static_cast<std::size_t>(p);
      if (velocity[pi] == glm::dvec3(0.0)) continue;
      const int k = named[i] >= 0 ? named[i] : named[pi];
      return bad_motion(k >= 0 ? motion_field(static_cast<std::size_t>(k)) : "scene.motions",
                        "makes node " + std::to_string(i) + " move under node " +
                            std::to_string(p) +
                            ", which moves too: a body moves as one (children move with it)");
    }
  }
  if (!any) return out;
  out.instances.resize(s.instances.size());
  for (std::size_t k = 0; k < s.instances.size(); ++k) {
    for (int p = s.instances[k].node; p >= 0; p = s.nodes[static_cast<std::size_t>(p)].parent) {
      const auto pi = static_cast<std::size_t>(p);
      if (pi >= n) break;
      if (velocity[pi] != glm::dvec3(0.0)) {
        out.instances[k] = {velocity[pi], glm::dvec3(s.nodes[pi].origin)};
        break;
      }
    }
  }
  return out;
}

}  // namespace terrell::api
