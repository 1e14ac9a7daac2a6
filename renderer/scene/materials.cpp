// Terrell scene loader: materials and their texture references (see materials.h).

#include "renderer/scene/materials.h"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

Result<TextureRef> texture_ref(int index, int texcoord, const json* info_json,
                               const tinygltf::Model& model, const std::string& path,
                               std::vector<std::string>& warnings) {
  TextureRef ref;
  if (index < 0) return ref;
  if (static_cast<std::size_t>(index) >= model.textures.size()) {
    return scene_error(path + ".index", "texture " + std::to_string(index) + " does not exist (" +
                                            std::to_string(model.textures.size()) + " textures)");
  }
  ref.texture = index;
  ref.texcoord = texcoord;
  if (const json* tt = extension(info_json, "KHR_texture_transform")) {
    ref.transform.offset = json_vec2(tt, "offset", glm::vec2(0.0f));
    ref.transform.rotation = static_cast<float>(json_number(tt, "rotation", 0.0));
    ref.transform.scale = json_vec2(tt, "scale", glm::vec2(1.0f));
    if (const json* tc = member(*tt, "texCoord")) ref.texcoord = tc->get<int>();
  }
  if (ref.texcoord < 0 || ref.texcoord > 1) {
    warnings.push_back(path + ": TEXCOORD_" + std::to_string(ref.texcoord) +
                       " is not supported (only 0 and 1); the texture is ignored");
    ref.texture = -1;
    ref.texcoord = 0;
  }
  return ref;
}

}  // namespace

Status convert_materials(const tinygltf::Model& model, const json& doc, Scene& scene) {
  const json* materials_json = member(doc, "materials");
  for (std::size_t i = 0; i < model.materials.size(); ++i) {
    const tinygltf::Material& m = model.materials[i];
    const std::string path = at("materials", i);
    const json* mj = materials_json ? &(*materials_json)[i] : nullptr;
    const json* pbr_json = mj ? member(*mj, "pbrMetallicRoughness") : nullptr;
    const auto info = [](const json* parent, const char* key) {
      return parent ? member(*parent, key) : nullptr;
    };
    Material out;
    out.name = m.name;
    const tinygltf::PbrMetallicRoughness& pbr = m.pbrMetallicRoughness;
    out.base_color_factor = to_vec4(pbr.baseColorFactor, glm::vec4(1.0f));
    out.metallic_factor = static_cast<float>(pbr.metallicFactor);
    out.roughness_factor = static_cast<float>(pbr.roughnessFactor);
    out.normal_scale = static_cast<float>(m.normalTexture.scale);
    out.occlusion_strength = static_cast<float>(m.occlusionTexture.strength);
    out.emissive_factor = to_vec3(m.emissiveFactor, glm::vec3(0.0f));
    out.alpha_cutoff = static_cast<float>(m.alphaCutoff);
    out.double_sided = m.doubleSided;
    if (m.alphaMode.empty() || m.alphaMode == "OPAQUE") {
      out.alpha_mode = AlphaMode::opaque;
    } else if (m.alphaMode == "MASK") {
      out.alpha_mode = AlphaMode::mask;
    } else if (m.alphaMode == "BLEND") {
      out.alpha_mode = AlphaMode::blend;
    } else {
      return scene_error(path + ".alphaMode", "unknown alphaMode '" + m.alphaMode + "'");
    }
    out.unlit = extension(mj, "KHR_materials_unlit") != nullptr;
    out.emissive_strength = static_cast<float>(
        json_number(extension(mj, "KHR_materials_emissive_strength"), "emissiveStrength", 1.0));

    struct Slot {
      TextureRef* ref;
      int index;
      int texcoord;
      const json* info_json;
      std::string field;
    };
    const Slot slots[] = {
        {&out.base_color_texture, pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
         info(pbr_json, "baseColorTexture"), path + ".pbrMetallicRoughness.baseColorTexture"},
        {&out.metallic_roughness_texture, pbr.metallicRoughnessTexture.index,
         pbr.metallicRoughnessTexture.texCoord, info(pbr_json, "metallicRoughnessTexture"),
         path + ".pbrMetallicRoughness.metallicRoughnessTexture"},
        {&out.normal_texture, m.normalTexture.index, m.normalTexture.texCoord,
         info(mj, "normalTexture"), path + ".normalTexture"},
        {&out.occlusion_texture, m.occlusionTexture.index, m.occlusionTexture.texCoord,
         info(mj, "occlusionTexture"), path + ".occlusionTexture"},
        {&out.emissive_texture, m.emissiveTexture.index, m.emissiveTexture.texCoord,
         info(mj, "emissiveTexture"), path + ".emissiveTexture"},
    };
    for (const Slot& slot : slots) {
      auto ref =
          texture_ref(slot.index, slot.texcoord, slot.info_json, model, slot.field, scene.warnings);
      if (!ref) return ref.error();
      *slot.ref = *ref;
    }
    scene.materials.push_back(std::move(out));
  }
  return {};
}

}  // namespace terrell::scene::detail
