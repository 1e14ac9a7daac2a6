// Terrell GL tests: the exact reference and the hole sentinel (see reference_frames.h).
#include "tests/gl/reference_frames.h"

namespace terrell::testing {

int count_holes(const image::Image8& im) {
  int holes = 0;
  for (int y = 0; y < im.height; ++y) {
    for (int x = 0; x < im.width; ++x) {
      const std::uint8_t* p = im.row(y) + x * 4;
      holes += (p[0] == 255 && p[1] == 0 && p[2] == 255) ? 1 : 0;
    }
  }
  return holes;
}

Result<image::Image8> exact_reference(pipeline::Renderer& r, const pipeline::GpuScene& gpu,
                                      const pipeline::View& v) {
  pipeline::RenderSettings reference;
  reference.method = pipeline::Method::exact;
  reference.face_texels_per_pixel = 2.0;
  pipeline::View big = v;
  big.width *= 2;
  big.height *= 2;
  auto ref = r.render(gpu, big, reference);
  if (!ref) return ref.error();
  return image::downsample(ref->srgb, 2);
}

}  // namespace terrell::testing
