// Terrell scene loader: the node hierarchy and world matrices (see nodes.h).

#include "renderer/scene/nodes.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "renderer/physics/relativity.h"
#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

glm::mat4 local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::mat4 m(1.0f);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r)
        m[c][r] = static_cast<float>(n.matrix[static_cast<std::size_t>(c * 4 + r)]);
    }
    return m;
  }
  glm::mat4 m(1.0f);
  if (n.translation.size() == 3) m = glm::translate(m, to_vec3(n.translation, glm::vec3(0.0f)));
  if (n.rotation.size() == 4) {
    // Normalized in double after dividing by the largest component: in float, a quaternion
    // like (0, 0, 1e-30, 1e-30) underflows to length 0 and glm quietly makes it the identity.
    // check_node_transform has refused the zero quaternion and non-finite components.
    double big = 0.0;
    for (const double c : n.rotation) big = std::max(big, std::abs(c));
    const glm::dquat q = glm::normalize(glm::dquat(n.rotation[3] / big, n.rotation[0] / big,
                                                   n.rotation[1] / big, n.rotation[2] / big));
    m = m * glm::mat4_cast(glm::quat(q));
  }
  if (n.scale.size() == 3) m = glm::scale(m, to_vec3(n.scale, glm::vec3(1.0f)));
  return m;
}

// Rotation part of a world matrix (scale stripped) as a unit quaternion; in double, since the
// length of a finite float column (scale 1e20) can overflow a float.
glm::quat world_rotation(const glm::mat4& world) {
  glm::dmat3 r{glm::mat3(world)};
  for (int c = 0; c < 3; ++c) {
    const double len = glm::length(r[c]);
    if (len > 0.0) r[c] /= len;
  }
  if (glm::determinant(r) < 0.0) r[2] = -r[2];  // mirrored: keep a proper rotation
  return glm::quat(glm::normalize(glm::quat_cast(r)));
}

// A node's own numbers. World matrices are float, so each must be within float range: numbers
// beyond a double (1e309) are refused while parsing, but 1e39 is a double that overflows the
// cast. The zero quaternion is refused too: it names no rotation, and glm would quietly make it
// the identity.
Status check_node_transform(const tinygltf::Node& n, const std::string& path) {
  const struct {
    const char* name;
    const std::vector<double>* values;
    std::size_t size;
  } parts[] = {{"matrix", &n.matrix, 16},
               {"translation", &n.translation, 3},
               {"rotation", &n.rotation, 4},
               {"scale", &n.scale, 3}};
  for (const auto& part : parts) {
    if (part.values->empty()) continue;
    const std::string field = path + "." + part.name;
    if (part.values->size() != part.size) {
      return scene_error(field, "must have " + std::to_string(part.size) + " numbers");
    }
    for (std::size_t k = 0; k < part.size; ++k) {
      TERRELL_TRY(check_float_range((*part.values)[k], at(field, k)));
    }
  }
  if (!n.rotation.empty() &&
      std::all_of(n.rotation.begin(), n.rotation.end(), [](double c) { return c == 0.0; })) {
    return scene_error(path + ".rotation", "must not be the zero quaternion [0, 0, 0, 0]");
  }
  return {};
}

// Finite local transforms can still overflow when composed (a 1e20 scale under another one);
// a non-finite world matrix would put inf or NaN into vertices, bounds and camera poses.
Result<glm::mat4> world_matrix(const glm::mat4& parent, const tinygltf::Node& n,
                               std::size_t index) {
  const glm::mat4 world = parent * local_matrix(n);
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(world[c][r])) {
        return scene_error(at("nodes", index),
                           "the world matrix (the node's transform composed with its ancestors') "
                           "is not finite: it overflows the 32-bit float range");
      }
    }
  }
  return world;
}

// Which node is whose child; checks ranges, two parents, cycles and depth.
Result<std::vector<int>> node_parents(const tinygltf::Model& model, const LoadLimits& limits) {
  const std::size_t n = model.nodes.size();
  std::vector<int> parent(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& children = model.nodes[i].children;
    for (std::size_t k = 0; k < children.size(); ++k) {
      const int c = children[k];
      const std::string field = at(at("nodes", i) + ".children", k);
      if (c < 0 || static_cast<std::size_t>(c) >= n) {
        return scene_error(field, "node " + std::to_string(c) + " does not exist (" +
                                      std::to_string(n) + " nodes)");
      }
      if (static_cast<std::size_t>(c) == i) {
        return scene_error(field, "node " + std::to_string(c) + " is its own child (cycle)");
      }
      if (parent[static_cast<std::size_t>(c)] != -1) {
        return scene_error(field, "node " + std::to_string(c) + " has two parents (nodes " +
                                      std::to_string(parent[static_cast<std::size_t>(c)]) +
                                      " and " + std::to_string(i) + ")");
      }
      parent[static_cast<std::size_t>(c)] = static_cast<int>(i);
    }
  }
  // With at most one parent each, the nodes not reachable from a root lie on (or under) a cycle.
  std::vector<std::size_t> depth(n, 0);
  std::vector<std::size_t> stack;
  for (std::size_t i = 0; i < n; ++i) {
    if (parent[i] == -1) {
      depth[i] = 1;
      stack.push_back(i);
    }
  }
  std::size_t reached = 0;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    ++reached;
    if (depth[i] > limits.max_node_depth) {
      return scene_error(at("nodes", i),
                         "node depth " + std::to_string(depth[i]) +
                             " is over max_node_depth = " + std::to_string(limits.max_node_depth),
                         ErrorCode::limit_exceeded);
    }
    for (const int c : model.nodes[i].children) {
      depth[static_cast<std::size_t>(c)] = depth[i] + 1;
      stack.push_back(static_cast<std::size_t>(c));
    }
  }
  if (reached != n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (depth[i] == 0) {
        return scene_error(at("nodes", i),
                           "the node hierarchy contains a cycle through node " + std::to_string(i));
      }
    }
  }
  return parent;
}

// A node's TERRELL_motion extension: {"velocity": [ux, uy, uz]}, finite, |u| < kMaxSpeed.
Status read_motion(const json& ext, const std::string& path, glm::dvec3* velocity) {
  const std::string field = path + ".extensions.TERRELL_motion.velocity";
  const json* v = ext.is_object() ? member(ext, "velocity") : nullptr;
  if (v == nullptr || !v->is_array() || v->size() != 3 ||
      !std::all_of(v->begin(), v->end(), [](const json& c) { return c.is_number(); })) {
    return scene_error(field, "must be an array of 3 numbers (the velocity, c = 1)");
  }
  const glm::dvec3 u((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
  const double speed = glm::length(u);
  if (!std::isfinite(speed) || !(speed < physics::kMaxSpeed)) {
    return scene_error(
        field, "must be finite with |u| < 0.999999 (got |u| = " + std::to_string(speed) + ")");
  }
  *velocity = u;
  return {};
}

// The moving node above `i` (itself excluded), or -1.
int moving_ancestor(const std::vector<Node>& nodes, int i) {
  for (int p = nodes[static_cast<std::size_t>(i)].parent; p >= 0;
       p = nodes[static_cast<std::size_t>(p)].parent) {
    if (nodes[static_cast<std::size_t>(p)].velocity != glm::dvec3(0.0)) return p;
  }
  return -1;
}

}  // namespace

Status build_hierarchy(const tinygltf::Model& model, const json& doc, const LoadOptions& options,
                       const std::vector<Light>& lights, const std::vector<Camera>& cameras,
                       Scene& scene) {
  const LoadLimits& limits = options.limits;
  if (model.nodes.size() > limits.max_nodes) {
    return scene_error("nodes",
                       std::to_string(model.nodes.size()) +
                           " nodes, over max_nodes = " + std::to_string(limits.max_nodes),
                       ErrorCode::limit_exceeded);
  }
  auto parents = node_parents(model, limits);
  if (!parents) return parents.error();
  const json* nodes_json = member(doc, "nodes");

  // Per-node references, all checked up front.
  std::vector<int> node_light(model.nodes.size(), -1);
  scene.nodes.assign(model.nodes.size(), Node{});
  bool warned_skin = false;
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    const tinygltf::Node& n = model.nodes[i];
    const std::string path = at("nodes", i);
    if (n.mesh >= 0 && static_cast<std::size_t>(n.mesh) >= model.meshes.size()) {
      return scene_error(path + ".mesh", "mesh " + std::to_string(n.mesh) + " does not exist (" +
                                             std::to_string(model.meshes.size()) + " meshes)");
    }
    if (n.camera >= 0 && static_cast<std::size_t>(n.camera) >= model.cameras.size()) {
      return scene_error(path + ".camera", "camera " + std::to_string(n.camera) +
                                               " does not exist (" +
                                               std::to_string(model.cameras.size()) + " cameras)");
    }
    TERRELL_TRY(check_node_transform(n, path));
    if (n.skin >= 0 && !warned_skin) {
      scene.warnings.push_back(path + ": skins are not supported; the bind pose is drawn");
      warned_skin = true;
    }
    if (const json* lp =
            nodes_json ? extension(&(*nodes_json)[i], "KHR_lights_punctual") : nullptr) {
      const json* l = member(*lp, "light");
      const std::string field = path + ".extensions.KHR_lights_punctual.light";
      if (l == nullptr || l->get<std::uint64_t>() >= lights.size()) {
        return scene_error(field,
                           "light does not exist (" + std::to_string(lights.size()) + " lights)");
      }
      node_light[i] = l->get<int>();
    }
    Node& node = scene.nodes[i];
    node.name = n.name;
    node.parent = (*parents)[i];
    if (const json* m = nodes_json ? extension(&(*nodes_json)[i], "TERRELL_motion") : nullptr) {
      TERRELL_TRY(read_motion(*m, path, &node.velocity));
    }
  }
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
    const int above = scene.nodes[i].velocity != glm::dvec3(0.0)
                          ? moving_ancestor(scene.nodes, static_cast<int>(i))
                          : -1;
    if (above >= 0) {
      return scene_error(at("nodes", i) + ".extensions.TERRELL_motion",
                         "node " + std::to_string(i) + " moves, and so does its ancestor node " +
                             std::to_string(above) +
                             ": a body moves as one (children move with it)");
    }
  }

  // Roots of the chosen scene.
  std::vector<int> roots;
  if (options.scene >= 0) {
    if (static_cast<std::size_t>(options.scene) >= model.scenes.size()) {
      return make_error(ErrorCode::not_found,
                        "scene " + std::to_string(options.scene) + " does not exist (" +
                            std::to_string(model.scenes.size()) + " scenes)",
                        "scene");
    }
  }
  int chosen =
      options.scene >= 0 ? options.scene : (model.defaultScene >= 0 ? model.defaultScene : 0);
  if (model.scenes.empty()) {
    chosen = -1;
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
      if ((*parents)[i] == -1) roots.push_back(static_cast<int>(i));
    }
  } else {
    if (static_cast<std::size_t>(chosen) >= model.scenes.size()) {
      return scene_error("scene", "scene " + std::to_string(chosen) + " does not exist (" +
                                      std::to_string(model.scenes.size()) + " scenes)");
    }
    const tinygltf::Scene& s = model.scenes[static_cast<std::size_t>(chosen)];
    scene.name = s.name;
    std::set<int> seen;
    for (std::size_t k = 0; k < s.nodes.size(); ++k) {
      const int r = s.nodes[k];
      const std::string field = at(at("scenes", static_cast<std::size_t>(chosen)) + ".nodes", k);
      if (r < 0 || static_cast<std::size_t>(r) >= model.nodes.size()) {
        return scene_error(field, "node " + std::to_string(r) + " does not exist (" +
                                      std::to_string(model.nodes.size()) + " nodes)");
      }
      if ((*parents)[static_cast<std::size_t>(r)] != -1) {
        return scene_error(field, "node " + std::to_string(r) + " is not a root node");
      }
      if (!seen.insert(r).second)
        return scene_error(field, "node " + std::to_string(r) + " is listed twice");
      roots.push_back(r);
    }
  }

  // Pre-order walk: instances, lights and cameras in scene-graph order.
  struct Item {
    int node;
    glm::mat4 parent_world;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, glm::mat4(1.0f)});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const auto ni = static_cast<std::size_t>(item.node);
    const tinygltf::Node& n = model.nodes[ni];
    auto composed = world_matrix(item.parent_world, n, ni);
    if (!composed) return composed.error();
    const glm::mat4 world = *composed;
    scene.nodes[ni].in_scene = true;
    scene.nodes[ni].origin = glm::vec3(world[3]);
    if (n.mesh >= 0 && !scene.meshes[static_cast<std::size_t>(n.mesh)].primitives.empty()) {
      scene.instances.push_back({n.mesh, world, item.node});
    }
    if (n.camera >= 0) {
      Camera cam = cameras[static_cast<std::size_t>(n.camera)];
      cam.position = glm::vec3(world[3]);
      const glm::quat q = world_rotation(world);
      cam.orientation = {q.x, q.y, q.z, q.w};
      cam.node = item.node;
      scene.cameras.push_back(cam);
    }
    if (node_light[ni] >= 0) {
      Light light = lights[static_cast<std::size_t>(node_light[ni])];
      light.position = glm::vec3(world[3]);
      light.direction = glm::normalize(world_rotation(world) * glm::vec3(0.0f, 0.0f, -1.0f));
      scene.lights.push_back(light);
    }
    for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) {
      stack.push_back({*it, world});
    }
  }
  return {};
}

}  // namespace terrell::scene::detail
