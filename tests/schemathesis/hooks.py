"""Schemathesis hooks for scripts/schemathesis.sh: keep each generated request cheap to serve.

Generated renders and batches stay inside the documented ranges, but a 4096 x 4096 frame or a
10,000-frame batch costs minutes on a CPU renderer; these hooks cap the sizes so that the
run's time goes into many cases, not a few expensive ones. Only sizes are changed, never the
shape of a request, so every check still sees what the schema allows.
"""
import schemathesis

MAX_EDGE = 64        # image width and height
MAX_FRAMES = 3       # listed frames or a path's frame count
MAX_FACE = 64        # render.face_size
MAX_TESSELLATION = 8


def _cap_image(image):
    if isinstance(image, dict):
        for key in ("width", "height"):
            value = image.get(key)
            if isinstance(value, int) and not isinstance(value, bool) and value > MAX_EDGE:
                image[key] = MAX_EDGE


def _cap_render(render):
    if isinstance(render, dict):
        for key, cap in (("face_size", MAX_FACE), ("tessellation", MAX_TESSELLATION)):
            value = render.get(key)
            if isinstance(value, int) and not isinstance(value, bool) and value > cap:
                render[key] = cap


def _cap_request(request):
    if not isinstance(request, dict):
        return
    _cap_image(request.get("image"))
    _cap_render(request.get("render"))
    frames = request.get("frames")
    if isinstance(frames, list):
        del frames[MAX_FRAMES:]
        for frame in frames:
            _cap_request(frame)
    path = request.get("path")
    if isinstance(path, dict):
        count = path.get("frames")
        if isinstance(count, int) and not isinstance(count, bool) and count > MAX_FRAMES:
            path["frames"] = MAX_FRAMES


@schemathesis.hook
def map_body(context, body):
    _cap_request(body)
    if isinstance(body, dict) and isinstance(body.get("request"), dict):
        _cap_request(body["request"])  # the multipart form's JSON part
    return body
