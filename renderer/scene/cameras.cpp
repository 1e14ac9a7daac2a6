// Terrell scene loader: cameras (see cameras.h).

#include "renderer/scene/cameras.h"

#include <cmath>
#include <cstddef>

#include <glm/gtc/constants.hpp>
#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

// Converts a camera number after checking it is a finite float and that `ok` holds for it;
// `rule` is how the error message states `ok`.
template <class Ok>
Result<float> camera_float(double value, const std::string& field, Ok ok, const std::string& rule) {
  TERRELL_TRY(check_float_range(value, field));
  const auto f = static_cast<float>(value);
  if (!ok(f)) return scene_error(field, rule + " (got " + number_text(value) + ")");
  return f;
}

// `pj` is the camera's "perspective" JSON object: tinygltf reads an absent zfar (infinite) or
// aspectRatio (the image's own) as 0, which an explicit value may not be.
Status read_perspective(const tinygltf::PerspectiveCamera& p, const json* pj,
                        const std::string& base, Camera& out, std::vector<std::string>& warnings) {
  auto yfov = camera_float(
      p.yfov, base + ".yfov", [&](float f) { return f > 0.0f && p.yfov < glm::pi<double>(); },
      "must be in (0, pi) radians");
  if (!yfov) return yfov.error();
  auto znear = camera_float(
      p.znear, base + ".znear", [](float f) { return f > 0.0f; }, "must be greater than 0");
  if (!znear) return znear.error();
  out.yfov = *yfov;
  out.znear = *znear;
  const auto given = [&](const char* key, double value) {
    return pj != nullptr ? member(*pj, key) != nullptr : value != 0.0;
  };
  if (given("zfar", p.zfar)) {
    auto zfar = camera_float(
        p.zfar, base + ".zfar", [&](float f) { return f > out.znear; },
        "must be greater than znear = " + number_text(p.znear));
    if (!zfar) return zfar.error();
    out.zfar = *zfar;
  }
  if (given("aspectRatio", p.aspectRatio)) {
    auto aspect = camera_float(
        p.aspectRatio, base + ".aspectRatio", [](float f) { return f > 0.0f; },
        "must be greater than 0");
    if (!aspect) return aspect.error();
    out.aspect_ratio = *aspect;
  }
  const float widest = std::nextafter(static_cast<float>(glm::radians(179.0)), 0.0f);
  if (out.yfov > widest) {
    warnings.push_back(base + ".yfov: " + number_text(glm::degrees(p.yfov)) +
                       " degrees is wider than a request's fov_y may be; narrowed to 179 degrees");
    out.yfov = widest;
  }
  return {};
}

Status read_orthographic(const tinygltf::OrthographicCamera& o, const std::string& base,
                         Camera& out) {
  const auto nonzero = [](float f) { return f != 0.0f; };
  auto xmag = camera_float(o.xmag, base + ".xmag", nonzero, "must not be 0");
  if (!xmag) return xmag.error();
  auto ymag = camera_float(o.ymag, base + ".ymag", nonzero, "must not be 0");
  if (!ymag) return ymag.error();
  auto znear = camera_float(
      o.znear, base + ".znear", [](float f) { return f >= 0.0f; }, "must not be negative");
  if (!znear) return znear.error();
  auto zfar = camera_float(
      o.zfar, base + ".zfar", [&](float f) { return f > *znear; },
      "must be greater than znear = " + number_text(o.znear));
  if (!zfar) return zfar.error();
  out.xmag = *xmag;
  out.ymag = *ymag;
  out.znear = *znear;
  out.zfar = *zfar;
  return {};
}

}  // namespace

Result<std::vector<Camera>> convert_cameras(const tinygltf::Model& model, const json& doc,
                                            std::vector<std::string>& warnings) {
  std::vector<Camera> cameras;
  const json* arr = member(doc, "cameras");
  for (std::size_t i = 0; i < model.cameras.size(); ++i) {
    const tinygltf::Camera& c = model.cameras[i];
    const std::string path = at("cameras", i);
    const json* cj = (arr != nullptr && arr->is_array() && i < arr->size()) ? &(*arr)[i] : nullptr;
    Camera out;
    out.name = c.name;
    if (c.type == "perspective") {
      out.perspective = true;
      TERRELL_TRY(read_perspective(c.perspective, cj ? member(*cj, "perspective") : nullptr,
                                   path + ".perspective", out, warnings));
    } else if (c.type == "orthographic") {
      out.perspective = false;
      TERRELL_TRY(read_orthographic(c.orthographic, path + ".orthographic", out));
    } else {
      return scene_error(path + ".type", "camera type must be perspective or orthographic");
    }
    cameras.push_back(out);
  }
  return cameras;
}

}  // namespace terrell::scene::detail
