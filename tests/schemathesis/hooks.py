"""Schemathesis hooks for scripts/schemathesis.sh: keep each generated request cheap to serve.

Generated renders and batches stay inside the documented ranges, but a 4096 x 4096 frame or a
10,000-frame batch costs minutes on a CPU renderer; these hooks cap the sizes so that the
run's time goes into many cases, not a few expensive ones. Only values inside the schema's
range are lowered (a value past the schema's maximum is a negative case, left as it is). A
listed batch is cut to its first frames, which can drop the one frame a negative case broke; so
the caps run as a `map_case` hook and assign the body back, and schemathesis validates the body
again and labels the case by what is sent (a `map_body` hook runs before the case exists, so a
cut negative case stayed labelled negative and its 202 counted as a failure).
"""
import copy

import schemathesis

MAX_EDGE = 64        # image width and height (the schema allows up to 8192)
MAX_FRAMES = 3       # listed frames or a path's frame count (up to 10000)
MAX_FACE = 64        # render.face_size (up to 4096)
MAX_TESSELLATION = 8  # render.tessellation (up to 512)
SCHEMA_MAX = {"width": 8192, "height": 8192, "face_size": 4096, "tessellation": 512,
              "frames": 10000}


def _lower(obj, key, cap):
    """obj[key] = cap when it is an integer in (cap, the schema's maximum]."""
    value = obj.get(key)
    if isinstance(value, int) and not isinstance(value, bool) and cap < value <= SCHEMA_MAX[key]:
        obj[key] = cap


def _cap_image(image):
    if isinstance(image, dict):
        _lower(image, "width", MAX_EDGE)
        _lower(image, "height", MAX_EDGE)


def _cap_render(render):
    if isinstance(render, dict):
        _lower(render, "face_size", MAX_FACE)
        _lower(render, "tessellation", MAX_TESSELLATION)


def _cap_request(request):
    if not isinstance(request, dict):
        return
    _cap_image(request.get("image"))
    _cap_render(request.get("render"))
    frames = request.get("frames")
    if isinstance(frames, list):
        if len(frames) <= SCHEMA_MAX["frames"]:
            del frames[MAX_FRAMES:]
        for frame in frames:
            _cap_request(frame)
    path = request.get("path")
    if isinstance(path, dict):
        _lower(path, "frames", MAX_FRAMES)


@schemathesis.hook
def map_case(context, case):
    body = case.body
    if isinstance(body, dict):
        body = copy.deepcopy(body)
        _cap_request(body)
        if isinstance(body.get("request"), dict):
            _cap_request(body["request"])  # the multipart form's JSON part
        case.body = body  # marks the body changed: schemathesis checks it against the schema again
    return case
