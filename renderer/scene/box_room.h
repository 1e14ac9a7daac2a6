// Terrell built-in test scene: the "box room", after the test room in Weiskopf's 1999
// relativistic-rendering paper (Figures 5 and 6). A closed, box-shaped room with marked walls and
// a few boxes on the floor, so that aberration (straight lines bending, the field of view
// widening or narrowing) is easy to see. Generated in code, no files, the same bytes every call.
//
// Layout (metres, right-handed, +Y up):
//   - Room interior x in [-4, 4], y in [0, 4], z in [-16, 4]: 8 m wide, 4 m high, 20 m long.
//   - Six walls (floor, ceiling, left x = -4, right x = +4, near z = +4, far z = -16), one
//     primitive each, subdivided into 1 m x 1 m quads, normals facing into the room.
//   - Walls, ceiling, floor and boxes carry a 1 m tile: a two-tone checker of 0.5 m cells with
//     thin dark grid lines on every metre; texture coordinates in metres, repeat wrap. Each wall
//     has its own tint (base_color_factor): floor grey-beige, ceiling light grey, left reddish,
//     right bluish, near greenish, far light yellow.
//   - The far wall has its own 8 m x 4 m texture (the same grid and checker, plus a dark cross
//     through the wall's centre (0, 2, -16) and a dark ring of radius 1.5 m around it); its
//     texture coordinates span [0, 1] over the wall, clamp-to-edge.
//   - Five axis-aligned boxes standing on the floor (red cube, tall blue box, green box near the
//     far wall, magenta bench, and an orange cube behind-left of the observer that is seen only
//     when looking back or sideways), outward normals, no bottom face.
//   - Three white point lights of 30 cd just below the ceiling at (0, 3.8, z) for
//     z = 0, -8, -14; ambient (0.15, 0.15, 0.15); black background.
//   - cameras[0]: the observer at (0, 1.6, 2.5) looking along -Z at the far wall, perspective,
//     vertical field of view 90 degrees.
#pragma once

#include "renderer/scene/scene.h"

namespace terrell::scene {

// Room interior, metres.
inline constexpr float kBoxRoomMinX = -4.0f;
inline constexpr float kBoxRoomMaxX = 4.0f;
inline constexpr float kBoxRoomMinY = 0.0f;
inline constexpr float kBoxRoomMaxY = 4.0f;
inline constexpr float kBoxRoomMinZ = -16.0f;
inline constexpr float kBoxRoomMaxZ = 4.0f;

// The observer's default eye position (cameras[0]), metres; it looks along -Z.
inline constexpr float kBoxRoomEyeX = 0.0f;
inline constexpr float kBoxRoomEyeY = 1.6f;
inline constexpr float kBoxRoomEyeZ = 2.5f;

// Builds the box room described above, with bounds and stats filled in. Deterministic.
// Meshes are named "wall-<floor|ceiling|left|right|near|far>" and "box-<colour>", one primitive
// and one identity-transform instance each.
Scene make_box_room();

}  // namespace terrell::scene
