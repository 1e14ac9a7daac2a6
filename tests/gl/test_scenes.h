// Terrell GL tests: scenes the tests generate themselves (no files).
#pragma once

#include <array>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene/scene.h"

namespace terrell::testing {

// Small unlit white disks on black, one per rest-frame viewing direction `dirs[i]` (unit,
// world axes), each subtending the half-angle `half_angles[i]` (radians) seen from the origin,
// at `distance` metres.
scene::Scene make_marker_scene(const std::vector<glm::dvec3>& dirs,
                               const std::vector<double>& half_angles, double distance = 50.0);

// Unlit spheres of `color` (linear RGB), one per centre, each its own instance (so that each
// can move on its own), `segments` around and segments / 2 from pole to pole.
scene::Scene make_spheres(const std::vector<glm::dvec3>& centres, double radius,
                          const glm::vec3& color = glm::vec3(1.0f), int segments = 96);

// An axis-aligned cube of half-size `half` centred on `centre`, seen from outside, each face its
// own unlit colour: faces[0..5] for +X, -X, +Y, -Y, +Z, -Z. One instance, node 0 "cube".
scene::Scene make_face_coloured_cube(const glm::dvec3& centre, double half,
                                     const std::array<glm::vec3, 6>& faces);

// An unlit, uniformly coloured cube of half-size `half` around the origin, seen from inside.
scene::Scene make_sky_box(const glm::vec3& linear_color, float half = 20.0f);

// A white diffuse plane (metallic 0, roughness 1) facing +Z at z = -distance, 2 half wide,
// lit head-on by one directional light of `light_color` (intensity 1): a white surface under
// that illuminant. No ambient light.
scene::Scene make_lit_plane(const glm::vec3& light_color, float distance = 5.0f,
                            float half = 400.0f);

// A grid of `n` x `n` square tiles in the plane z = -5 facing +Z (seen from the origin through
// a 90-degree view, tile (i, j) fills most of cell (i, j) of an n x n split of the image, row 0
// at the top), tile k with its own material and attributes: k's bits choose unlit, the alpha
// mode, vertex colours, normals, and which of the five texture slots are bound, on which UV set
// and with which transform, so that nearly every tile needs its own shader variant. Lit by a
// point light and a spot light. `only` >= 0 keeps tile `only` alone (same material).
scene::Scene make_material_grid(int n, int only = -1);

}  // namespace terrell::testing
