// Terrell service: the output file of `terrell render` (see output_file.h).
#include "service/output_file.h"

#include <array>
#include <filesystem>
#include <string_view>
#include <system_error>

#include "renderer/scene/file_names.h"

namespace terrell::service {

namespace fs = std::filesystem;

Result<api::ImageFormat> output_format(const std::string& out,
                                       std::optional<api::ImageFormat> format) {
  std::optional<api::ImageFormat> by_name;
  if (scene::ends_with_ci(out, ".png")) by_name = api::ImageFormat::png;
  if (scene::ends_with_ci(out, ".exr")) by_name = api::ImageFormat::exr;
  static constexpr std::array<std::string_view, 10> kOtherImages = {
      ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".gif", ".webp", ".hdr", ".ppm", ".tga"};
  for (std::string_view ext : kOtherImages) {
    if (scene::ends_with_ci(out, ext)) {
      return make_error(ErrorCode::invalid_argument,
                        "--out " + out + ": Terrell writes PNG or EXR; name the file .png or .exr",
                        "out");
    }
  }
  if (by_name && format && *by_name != *format) {
    return make_error(ErrorCode::invalid_argument,
                      "--out " + out + " names a ." + api::to_string(*by_name) +
                          " file but --format is " + api::to_string(*format) +
                          "; drop --format (the extension decides) or make them agree",
                      "format");
  }
  if (by_name) return *by_name;
  return format.value_or(api::ImageFormat::png);
}

Status check_output_path(const std::string& out) {
  std::error_code ec;
  const fs::path p(out);
  if (out.empty() || fs::is_directory(p, ec) || out.back() == '/') {
    return make_error(ErrorCode::io, "--out " + out + " is a folder; name a file in it", "out");
  }
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    return make_error(ErrorCode::io,
                      "--out " + out + ": the folder " + parent.string() +
                          (fs::exists(parent, ec) ? " is not a folder" : " does not exist"),
                      "out");
  }
  return {};
}

}  // namespace terrell::service
