// Terrell GL tests: fixture helpers (see gl_fixture.h).
#include "tests/gl/gl_fixture.h"

#include "tests/support/test_support.h"

namespace terrell::testing {

void save_for_review(const image::Image8& img, const std::string& name) {
  auto png = image::encode_png(img);
  if (png) (void)image::write_file(output_dir() + "/" + name + ".png", *png);
}

}  // namespace terrell::testing
