// Terrell tool: the sphere method's interpolation error (physics::measure_interpolation_error)
// in output pixels, for tessellations x speeds x view directions at a given output size.
// Prints a markdown table; docs/design/tessellation.md comes from it.
// Usage: terrell_sphere_error [WIDTH HEIGHT FOV_Y_DEG]
#include <cstdio>
#include <cstdlib>

#include <glm/gtc/quaternion.hpp>

#include "renderer/physics/sphere_mesh.h"

int main(int argc, char** argv) {
  using namespace terrell::physics;
  PerspectiveView view;
  if (argc >= 4) {
    view.width = std::atoi(argv[1]);
    view.height = std::atoi(argv[2]);
    view.fov_y = glm::radians(std::atof(argv[3]));
  }
  struct Dir {
    const char* name;
    glm::dvec3 axis;
  };
  // The view looks along -Z; motion along it, across it (+X) and against it (+Z).
  const Dir dirs[] = {{"along", {0, 0, -1}}, {"across", {1, 0, 0}}, {"against", {0, 0, 1}}};
  const int tess[] = {16, 32, 48, 64, 96, 128, 192, 256};
  std::printf("Interpolation error (max px) at %dx%d, fov_y %.0f deg\n\n| beta | motion |",
              view.width, view.height, glm::degrees(view.fov_y));
  for (int n : tess) std::printf(" N=%d |", n);
  std::printf(" auto (cells per face) | auto triangles |");
  std::printf("\n|---|---|");
  for (int i = 0; i < static_cast<int>(sizeof tess / sizeof tess[0]); ++i) std::printf("---|");
  std::printf("---|---|");
  std::printf("\n");
  for (double b : {0.0, 0.5, 0.9, 0.99}) {
    for (const Dir& d : dirs) {
      if (b == 0.0 && d.axis.z != -1) continue;
      std::printf("| %.2f | %s |", b, d.name);
      for (int n : tess) {
        const auto e = measure_interpolation_error(build_sphere_mesh(b * d.axis, n), view, 4);
        std::printf(" %.3f |", e.max_px);
      }
      const auto cells = plan_face_cells(b * d.axis, view);
      const SphereMesh adaptive = build_sphere_mesh(b * d.axis, cells);
      const auto e = measure_interpolation_error(adaptive, view, 4);
      std::printf(" %.3f (%d %d %d %d %d %d) | %zu |", e.max_px, cells[0], cells[1], cells[2],
                  cells[3], cells[4], cells[5], adaptive.indices.size() / 3);
      std::printf("\n");
    }
  }
  return 0;
}
