// Terrell scene loader: images, samplers and textures (see textures.h).

#include "renderer/scene/textures.h"

#include <cstddef>
#include <string>
#include <utility>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

Status convert_textures(tinygltf::Model& model, Scene& scene) {
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& src = model.images[i];
    Image img;
    img.name = src.name;
    if (!src.image.empty() && src.component == 4 && src.bits == 8) {
      img.width = src.width;
      img.height = src.height;
      img.rgba8 = std::move(src.image);
    }
    scene.images.push_back(std::move(img));
  }
  for (const tinygltf::Sampler& s : model.samplers) {
    Sampler out;
    if (s.magFilter >= 0) out.mag_filter = s.magFilter;
    if (s.minFilter >= 0) out.min_filter = s.minFilter;
    out.wrap_s = s.wrapS;
    out.wrap_t = s.wrapT;
    scene.samplers.push_back(out);
  }
  for (std::size_t i = 0; i < model.textures.size(); ++i) {
    const tinygltf::Texture& t = model.textures[i];
    const std::string path = at("textures", i);
    Texture out;
    if (t.source >= 0) {
      if (static_cast<std::size_t>(t.source) >= scene.images.size()) {
        return scene_error(path + ".source", "image " + std::to_string(t.source) +
                                                 " does not exist (" +
                                                 std::to_string(scene.images.size()) + " images)");
      }
      if (!scene.images[static_cast<std::size_t>(t.source)].rgba8.empty()) out.image = t.source;
    }
    if (t.sampler >= 0) {
      if (static_cast<std::size_t>(t.sampler) >= scene.samplers.size()) {
        return scene_error(path + ".sampler",
                           "sampler " + std::to_string(t.sampler) + " does not exist (" +
                               std::to_string(scene.samplers.size()) + " samplers)");
      }
      out.sampler = t.sampler;
    }
    scene.textures.push_back(out);
  }
  return {};
}

}  // namespace terrell::scene::detail
