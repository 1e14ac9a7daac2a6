#!/usr/bin/env python3
"""The benchmark's peer: pyrender (PyPI `pyrender-maintained`) rendering a glTF plainly.

Loads the scene with trimesh, places the camera with Terrell's default rule (outside the
bounds, from +Z and a little above, far enough that the bounding sphere fits the vertical field
of view, looking at the centre; api/render_request.cpp resolve_view) with Terrell's near and far
planes (scene_pass.cpp depth_range_for), lights it with Terrell's
default rig (scene_pass.h: directional 2.5 lux along (-0.4, -0.8, -0.45), 0.8 lux along
(0.6, -0.3, 0.75), ambient 0.25), renders N frames and writes a PNG each frame.

  pyrender_frame.py pose SCENE [--fov-y DEG]   # prints the pose as JSON (for `terrell render`)
  pyrender_frame.py render SCENE --size N --frames N --out FILE.png [--png-level L]
  pyrender_frame.py compare A.png B.png        # framing check: bounding boxes of the non-black
                                               # pixels, their overlap (IoU), mean |A - B|

`render` prints one JSON line: medians over frames 2..N (frame 1 compiles shaders) of
render (pyrender's OffscreenRenderer.render: its own 4x MSAA framebuffer, blit, colour and depth
readback), encode (Pillow PNG into memory at zlib level L; Terrell's PNG is level 1), write
(the bytes to FILE), and the GL vendor/renderer/version strings. The backend is whatever
PYOPENGL_PLATFORM says (egl or osmesa); pyrender's EGL picks EGL device 0 (EGL_DEVICE_ID).
"""
import argparse
import io
import json
import math
import os
import statistics
import sys
import time

import numpy as np


def normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def load(path):
    import trimesh

    return trimesh.load(path, force="scene")


def default_pose(tm_scene, fov_y_deg):
    """Terrell's resolve_view() default for a scene without a camera."""
    lo, hi = tm_scene.bounds
    centre = 0.5 * (lo + hi)
    radius = max(1e-3, 0.5 * float(np.linalg.norm(hi - lo)))
    fov = math.radians(fov_y_deg)
    distance = 1.1 * radius / math.sin(0.5 * min(fov, math.radians(120.0)))
    position = centre + distance * normalize([0.0, 0.35, 1.0])
    return position, centre


def depth_range(tm_scene, eye):
    """Terrell's depth_range_for() (renderer/pipeline/scene_pass.cpp): the near and far planes
    follow the scene's bounds, so millimetre-sized scenes are not clipped by a fixed near."""
    lo, hi = tm_scene.bounds
    centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    far = (float(np.linalg.norm(centre - eye)) + radius) * 1.01 + 1e-3
    return max(far * 2.5e-4, 1e-5), far


def look_at_matrix(eye, target, up=(0.0, 1.0, 0.0)):
    """Camera -> world, camera looking along -Z with +Y up (glTF and pyrender convention)."""
    f = normalize(np.asarray(target) - np.asarray(eye))
    r = normalize(np.cross(f, up))
    u = np.cross(r, f)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = r, u, -f, eye
    return m


def light_pose(direction):
    """pyrender's directional lights shine along their node's -Z."""
    d = normalize(direction)
    helper = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return look_at_matrix(np.zeros(3), d, helper)


def cmd_pose(args):
    position, centre = default_pose(load(args.scene), args.fov_y)
    forward = normalize(centre - position)
    print(json.dumps({"position": position.tolist(), "look_at": centre.tolist(),
                      "forward": forward.tolist(), "fov_y": args.fov_y}))


def cmd_render(args):
    import pyrender
    from OpenGL import GL
    from PIL import Image

    tm_scene = load(args.scene)
    position, centre = default_pose(tm_scene, args.fov_y)
    scene = pyrender.Scene.from_trimesh_scene(tm_scene, bg_color=[0.0, 0.0, 0.0, 1.0],
                                              ambient_light=[0.25, 0.25, 0.25])
    znear, zfar = depth_range(tm_scene, position)
    camera = pyrender.PerspectiveCamera(yfov=math.radians(args.fov_y), aspectRatio=1.0,
                                        znear=znear, zfar=zfar)
    scene.add(camera, pose=look_at_matrix(position, centre))
    scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=2.5),
              pose=light_pose([-0.4, -0.8, -0.45]))
    scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=0.8),
              pose=light_pose([0.6, -0.3, 0.75]))

    renderer = pyrender.OffscreenRenderer(args.size, args.size)
    gl = {k: GL.glGetString(getattr(GL, "GL_" + k.upper())).decode()
          for k in ("vendor", "renderer", "version")}
    render_ms, encode_ms, write_ms, png_bytes = [], [], [], 0
    for _ in range(args.frames):
        t0 = time.perf_counter()
        color, _depth = renderer.render(scene)
        t1 = time.perf_counter()
        buf = io.BytesIO()
        Image.fromarray(color).save(buf, format="PNG", compress_level=args.png_level)
        data = buf.getvalue()
        t2 = time.perf_counter()
        with open(args.out, "wb") as f:
            f.write(data)
        t3 = time.perf_counter()
        render_ms.append(1e3 * (t1 - t0))
        encode_ms.append(1e3 * (t2 - t1))
        write_ms.append(1e3 * (t3 - t2))
        png_bytes = len(data)
    renderer.delete()

    def med(v):
        return statistics.median(v[1:] if len(v) > 1 else v)

    total = [r + e for r, e in zip(render_ms, encode_ms)]
    print(json.dumps({"render": med(render_ms), "encode": med(encode_ms), "write": med(write_ms),
                      "total": med(total), "frames": args.frames, "png_bytes": png_bytes,
                      "platform": os.environ.get("PYOPENGL_PLATFORM", ""),
                      "pyrender": pyrender.__version__, "gl": gl}))


def cmd_compare(args):
    from PIL import Image

    a, b = (np.asarray(Image.open(f).convert("RGB")).astype(np.float64) for f in (args.a, args.b))
    ma, mb = a.sum(axis=2) > 10, b.sum(axis=2) > 10

    def bbox(m):
        ys, xs = np.nonzero(m)
        return [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())] if len(xs) else None

    print(json.dumps({"bbox_a": bbox(ma), "bbox_b": bbox(mb),
                      "iou": float((ma & mb).sum() / max(1, (ma | mb).sum())),
                      "mean_abs_diff": float(np.abs(a - b).mean())}))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    pose = sub.add_parser("pose")
    pose.add_argument("scene")
    pose.add_argument("--fov-y", type=float, default=90.0)
    render = sub.add_parser("render")
    render.add_argument("scene")
    render.add_argument("--fov-y", type=float, default=90.0)
    render.add_argument("--size", type=int, default=1024)
    render.add_argument("--frames", type=int, default=9)
    render.add_argument("--out", required=True)
    render.add_argument("--png-level", type=int, default=1)
    compare = sub.add_parser("compare")
    compare.add_argument("a")
    compare.add_argument("b")
    args = p.parse_args()
    {"pose": cmd_pose, "render": cmd_render, "compare": cmd_compare}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
