// Terrell scene loader: meshes and primitives (see meshes.h).

#include "renderer/scene/meshes.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "renderer/scene/accessors.h"
#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

struct Budget {
  std::size_t vertices = 0;  // decoded over all primitives
};

Result<std::size_t> accessor_index(const tinygltf::Model& model, int index,
                                   const std::string& field) {
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) {
    return scene_error(field, "accessor " + std::to_string(index) + " does not exist (" +
                                  std::to_string(model.accessors.size()) + " accessors)");
  }
  return static_cast<std::size_t>(index);
}

// Reads a vertex attribute of one of `types`; `count` must match when non-zero.
Result<std::vector<float>> read_attribute(const tinygltf::Model& model, int index,
                                          std::initializer_list<int> types, std::size_t count,
                                          const std::string& field, bool color = false) {
  auto a = accessor_index(model, index, field);
  if (!a) return a.error();
  const tinygltf::Accessor& acc = model.accessors[*a];
  if (std::find(types.begin(), types.end(), acc.type) == types.end()) {
    return scene_error(field,
                       "accessor " + std::to_string(*a) + " has the wrong type for this attribute");
  }
  if (count != 0 && acc.count != count) {
    return scene_error(field, "accessor " + std::to_string(*a) + " has " +
                                  std::to_string(acc.count) + " elements, POSITION has " +
                                  std::to_string(count));
  }
  // Colours are normalized by definition; a missing "normalized" flag is a common mistake.
  const bool force_normalized =
      color && (acc.componentType == kUnsignedByte || acc.componentType == kUnsignedShort);
  return read_floats(model, *a, force_normalized);
}

Result<Primitive> convert_primitive(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                    const std::string& path, const LoadLimits& limits,
                                    Budget& budget) {
  Primitive out;
  if (p.mode < 0 || p.mode > 6) {
    return scene_error(path + ".mode", "mode " + std::to_string(p.mode) + " is not in [0, 6]");
  }
  out.mode = static_cast<PrimitiveMode>(p.mode);
  if (p.material >= 0) {
    if (static_cast<std::size_t>(p.material) >= model.materials.size()) {
      return scene_error(path + ".material",
                         "material " + std::to_string(p.material) + " does not exist (" +
                             std::to_string(model.materials.size()) + " materials)");
    }
    out.material = p.material;
  }
  const std::string attr = path + ".attributes.";
  const int position_index = p.attributes.at("POSITION");
  auto pos_acc = accessor_index(model, position_index, attr + "POSITION");
  if (!pos_acc) return pos_acc.error();
  const std::size_t count = model.accessors[*pos_acc].count;
  if (count > limits.max_vertices || budget.vertices + count > limits.max_vertices) {
    return scene_error(attr + "POSITION",
                       "vertex count would reach " + std::to_string(budget.vertices + count) +
                           ", over max_vertices = " + std::to_string(limits.max_vertices),
                       ErrorCode::limit_exceeded);
  }
  budget.vertices += count;

  auto pos = read_attribute(model, position_index, {TINYGLTF_TYPE_VEC3}, 0, attr + "POSITION");
  if (!pos) return pos.error();
  out.positions.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    out.positions[i] = {(*pos)[3 * i], (*pos)[3 * i + 1], (*pos)[3 * i + 2]};
    if (!std::isfinite(out.positions[i].x) || !std::isfinite(out.positions[i].y) ||
        !std::isfinite(out.positions[i].z)) {
      return scene_error(attr + "POSITION", "vertex " + std::to_string(i) + " is not finite");
    }
  }
  for (const auto& [name, index] : p.attributes) {
    const std::string field = attr + name;
    if (name == "NORMAL") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC3}, count, field);
      if (!v) return v.error();
      out.normals.resize(count);
      for (std::size_t i = 0; i < count; ++i)
        out.normals[i] = {(*v)[3 * i], (*v)[3 * i + 1], (*v)[3 * i + 2]};
    } else if (name == "TANGENT") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC4}, count, field);
      if (!v) return v.error();
      out.tangents.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        out.tangents[i] = {(*v)[4 * i], (*v)[4 * i + 1], (*v)[4 * i + 2], (*v)[4 * i + 3]};
      }
    } else if (name == "TEXCOORD_0" || name == "TEXCOORD_1") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC2}, count, field);
      if (!v) return v.error();
      auto& dst = name == "TEXCOORD_0" ? out.texcoords0 : out.texcoords1;
      dst.resize(count);
      for (std::size_t i = 0; i < count; ++i) dst[i] = {(*v)[2 * i], (*v)[2 * i + 1]};
    } else if (name == "COLOR_0") {
      auto v = read_attribute(model, index, {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, count, field,
                              /*color=*/true);
      if (!v) return v.error();
      const std::size_t nc =
          type_components(model.accessors[static_cast<std::size_t>(index)].type) == 3 ? 3 : 4;
      out.colors0.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const float* c = v->data() + nc * i;
        out.colors0[i] = {c[0], c[1], c[2], nc == 4 ? c[3] : 1.0f};
      }
    } else {
      auto a = accessor_index(model, index, field);  // unused (JOINTS_0, ...), still checked
      if (!a) return a.error();
    }
  }

  if (p.indices >= 0) {
    const std::string field = path + ".indices";
    auto a = accessor_index(model, p.indices, field);
    if (!a) return a.error();
    const tinygltf::Accessor& acc = model.accessors[*a];
    if (acc.type != TINYGLTF_TYPE_SCALAR ||
        (acc.componentType != kUnsignedByte && acc.componentType != kUnsignedShort &&
         acc.componentType != kUnsignedInt)) {
      return scene_error(field, "accessor " + std::to_string(*a) +
                                    " must be a SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or "
                                    "UNSIGNED_INT");
    }
    if (acc.bufferView >= 0) {
      const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
      if (v.byteStride != 0 &&
          v.byteStride != static_cast<std::size_t>(component_size(acc.componentType))) {
        return scene_error(
            at("bufferViews", static_cast<std::size_t>(acc.bufferView)) + ".byteStride",
            "an index bufferView must not be strided");
      }
    }
    std::vector<std::uint32_t> sparse;
    if (acc.sparse.isSparse) {
      auto s = sparse_indices(model, *a);
      if (!s) return s.error();
      sparse = std::move(*s);
    }
    out.indices = read_uints(model, *a, sparse);
    const std::uint32_t restart = acc.componentType == kUnsignedByte    ? 0xffu
                                  : acc.componentType == kUnsignedShort ? 0xffffu
                                                                        : 0xffffffffu;
    for (std::size_t i = 0; i < out.indices.size(); ++i) {
      if (out.indices[i] == restart) {
        return scene_error(field, "indices contain the primitive restart value " +
                                      std::to_string(restart) + " (at element " +
                                      std::to_string(i) + ")");
      }
      if (out.indices[i] >= count) {
        return scene_error(field, "index " + std::to_string(out.indices[i]) + " at element " +
                                      std::to_string(i) + " is not below the vertex count " +
                                      std::to_string(count));
      }
    }
  }
  return out;
}

}  // namespace

Status convert_meshes(const tinygltf::Model& model, const LoadLimits& limits, Scene& scene) {
  std::size_t total_primitives = 0;
  for (const tinygltf::Mesh& m : model.meshes) total_primitives += m.primitives.size();
  if (total_primitives > limits.max_primitives) {
    return scene_error("meshes",
                       std::to_string(total_primitives) + " primitives, over max_primitives = " +
                           std::to_string(limits.max_primitives),
                       ErrorCode::limit_exceeded);
  }
  Budget budget;
  bool warned_targets = false;
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const tinygltf::Mesh& src = model.meshes[m];
    Mesh mesh;
    mesh.name = src.name;
    for (std::size_t p = 0; p < src.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = src.primitives[p];
      const std::string path = at(at("meshes", m) + ".primitives", p);
      if (prim.attributes.count("POSITION") == 0) {
        // Still check the references so that malformed files are reported as such.
        for (const auto& [name, index] : prim.attributes) {
          auto a = accessor_index(model, index, path + ".attributes." + name);
          if (!a) return a.error();
        }
        if (prim.indices >= 0) {
          auto a = accessor_index(model, prim.indices, path + ".indices");
          if (!a) return a.error();
        }
        scene.warnings.push_back(path + ": no POSITION attribute; the primitive is skipped");
        continue;
      }
      if (!prim.targets.empty() && !warned_targets) {
        scene.warnings.push_back(path + ": morph targets are not supported; base shape drawn");
        warned_targets = true;
      }
      auto out = convert_primitive(model, prim, path, limits, budget);
      if (!out) return out.error();
      mesh.primitives.push_back(std::move(*out));
    }
    scene.meshes.push_back(std::move(mesh));
  }
  return {};
}

}  // namespace terrell::scene::detail
