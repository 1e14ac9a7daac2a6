#!/usr/bin/env python3
"""The layering, checked from the compiler's own dependency output.

Every object file of a built tree records the headers its translation unit read (the compiler's
-MD depfiles, which ninja keeps: `ninja -t deps`). This script reads them and fails when a
translation unit reads a header its folder may not:

  - no translation unit outside renderer/{gl,context,pipeline} reads a GL, EGL or OSMesa header;
  - each folder includes only the project folders below it (service -> api -> renderer), and
    of the pipeline only its GL-free public headers.

    scripts/check_layers.py [BUILD_DIR]      (default: build)
"""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUILD = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "build").resolve()

GL_HEADER = re.compile(r"/(GL|GLES\d*|EGL|KHR)/[^/]+\.h$|/osmesa\.h$")

# The pipeline's and the context's public headers that name no GL type (checked below too:
# a header listed here must itself read no GL header).
GL_FREE_PIPELINE = {
    "renderer/pipeline/frame.h",
    "renderer/pipeline/renderer.h",
    "renderer/pipeline/uploaded_scene.h",
    "renderer/pipeline/driver_quirks.h",
    "renderer/context/context.h",
}
RENDERER_BASE = ["renderer/core/", "renderer/physics/", "renderer/scene/", "renderer/image/"]

# folder -> the project header prefixes (or exact headers) its translation units may read.
ALLOWED = {
    "renderer/core/": ["renderer/core/"],
    "renderer/physics/": ["renderer/core/", "renderer/physics/"],
    "renderer/scene/": ["renderer/core/", "renderer/physics/", "renderer/scene/"],
    "renderer/image/": ["renderer/core/", "renderer/image/"],
    "renderer/gl/": ["renderer/core/", "renderer/gl/"],
    "renderer/context/": ["renderer/core/", "renderer/gl/", "renderer/context/"],
    "renderer/pipeline/": RENDERER_BASE + ["renderer/gl/", "renderer/context/",
                                            "renderer/pipeline/"],
    "api/": RENDERER_BASE + ["renderer/pipeline/frame.h", "api/"],
    "service/": RENDERER_BASE + sorted(GL_FREE_PIPELINE) + ["api/", "service/"],
    "tests/unit/": RENDERER_BASE + sorted(GL_FREE_PIPELINE) + [
        "renderer/pipeline/frame_plan.h", "renderer/pipeline/memo.h",
        "renderer/pipeline/sky_cache.h", "api/", "service/",
        "tests/unit/", "tests/support/", "tests/e2e/e2e_support.h"],
}
GL_FREE_FOLDERS = ["renderer/core/", "renderer/physics/", "renderer/scene/", "renderer/image/",
                   "api/", "service/", "tests/unit/"]


def deps():
    """{source (repo-relative): [headers read (absolute)]} for every object in the build."""
    out = subprocess.run(["ninja", "-C", str(BUILD), "-t", "deps"], check=True,
                         capture_output=True, text=True).stdout
    result, current, source = {}, None, None
    for line in out.splitlines():
        if not line.startswith(" ") and line.strip():
            current = []
            source = None
            continue
        path = line.strip()
        if not path or current is None:
            continue
        if source is None:
            source = path
            rel = pathlib.Path(path).resolve()
            try:
                key = str(rel.relative_to(ROOT))
            except ValueError:
                key = None  # generated sources in the build tree
            if key is not None:
                result[key] = current
            continue
        current.append(path)
    return result


def project_header(path):
    try:
        return str(pathlib.Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return None


def main():
    if not (BUILD / "build.ninja").exists():
        sys.exit(f"check_layers: no ninja build in {BUILD} (build it first)")
    problems, checked = [], 0
    all_deps = deps()
    for source, headers in sorted(all_deps.items()):
        folder = next((f for f in ALLOWED if source.startswith(f)), None)
        if folder is None:
            continue
        checked += 1
        if folder in GL_FREE_FOLDERS:
            for h in headers:
                if GL_HEADER.search(h):
                    problems.append(f"{source}: reads the GL header {h}")
                    break
        for h in headers:
            rel = project_header(h)
            if rel is None or rel == source or rel.startswith("build"):
                continue
            if not any(rel == a or (a.endswith("/") and rel.startswith(a))
                       for a in ALLOWED[folder]):
                problems.append(f"{source}: includes {rel}, which {folder} may not")
    if checked == 0:
        sys.exit("check_layers: the build records no dependencies (is it built?)")
    for p in problems:
        print("check_layers:", p)
    if problems:
        sys.exit(f"check_layers: {len(problems)} layering problem(s) in {checked} units")
    print(f"check_layers: {checked} translation units; none outside renderer/{{gl,context,"
          f"pipeline}} reads a GL/EGL/OSMesa header, and each folder includes only its layers")


if __name__ == "__main__":
    main()
