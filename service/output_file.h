// Terrell service: the file `terrell render` writes its image to: the format its name implies,
// and a check, before any rendering, that the file can be written there.
#pragma once

#include <optional>
#include <string>

#include "api/render_request.h"
#include "renderer/core/result.h"

namespace terrell::service {

// The format to write to `out`, as oiiotool and ImageMagick choose it: from the extension
// (.png, .exr, in any case) when `format` is not given; a `format` that disagrees with the
// extension, or an extension of another image format (.jpg, .tif, ...), is invalid_argument.
// Any other name (none, ".bin", /dev/stdout) takes `format`, else PNG.
Result<api::ImageFormat> output_format(const std::string& out,
                                       std::optional<api::ImageFormat> format);

// Whether a file can be created at `out`: io when it names a folder or its folder is missing
// (or not a folder). Checked before the frame is rendered, so a typo costs no render.
Status check_output_path(const std::string& out);

}  // namespace terrell::service
