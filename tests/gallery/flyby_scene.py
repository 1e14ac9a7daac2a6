#!/usr/bin/env python3
"""Writes the gallery's fly-by scene: a cube (node "cube", each face its own colour, so that the
Terrell rotation shows which faces are seen; unlit, so each shows its colour) and a striped
sphere (node "sphere"), 1 m across, 6 m in
front of the origin and 1.5 m either side of the view axis, over a static grid floor. Both at
rest in the file: the gallery moves them with --motion.

    tests/gallery/flyby_scene.py OUT.gltf
"""
import base64
import json
import math
import struct
import sys


def sphere_stripe(k0, k1, segments=96):
    """Longitudes k0..k1 (of `segments`) of a sphere of diameter 1, pole to pole."""
    pos, nrm, idx = [], [], []
    rings = segments // 2
    cols = k1 - k0 + 1
    for i in range(rings + 1):
        th = math.pi * i / rings
        for k in range(k0, k1 + 1):
            ph = 2 * math.pi * k / segments
            n = (math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph))
            pos += [0.5 * c for c in n]
            nrm += n
    for i in range(rings):
        for k in range(cols - 1):
            a, b = i * cols + k, (i + 1) * cols + k
            idx += [a, b, b + 1, a, b + 1, a + 1]
    return pos, nrm, idx


def cube_face(axis, sign):
    pos, nrm = [], []
    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        p = [0.0, 0.0, 0.0]
        p[axis] = 0.5 * sign
        p[(axis + 1) % 3] = 0.5 * su * sign
        p[(axis + 2) % 3] = 0.5 * sv
        n = [0.0, 0.0, 0.0]
        n[axis] = float(sign)
        pos += p
        nrm += n
    return pos, nrm, [0, 1, 2, 0, 2, 3]


class Builder:
    def __init__(self):
        self.bin = b""
        self.doc = {"asset": {"version": "2.0", "generator": "terrell gallery"},
                    "bufferViews": [], "accessors": [], "meshes": [], "materials": [],
                    "nodes": [], "scenes": [{"nodes": []}], "scene": 0}

    def view(self, data, target):
        while len(self.bin) % 4:
            self.bin += b"\0"
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.bin),
                                        "byteLength": len(data), "target": target})
        self.bin += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind):
        if kind == "idx":
            v = self.view(struct.pack(f"<{len(values)}I", *values), 34963)
            a = {"bufferView": v, "componentType": 5125, "type": "SCALAR", "count": len(values)}
        else:
            v = self.view(struct.pack(f"<{len(values)}f", *values), 34962)
            a = {"bufferView": v, "componentType": 5126, "type": "VEC3", "count": len(values) // 3}
            if kind == "pos":
                a["min"] = [min(values[i::3]) for i in range(3)]
                a["max"] = [max(values[i::3]) for i in range(3)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def material(self, rgb, roughness=0.6, unlit=False):
        m = {"pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0,
                                      "roughnessFactor": roughness}}
        if unlit:
            m["extensions"] = {"KHR_materials_unlit": {}}
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def primitive(self, pos, nrm, idx, material):
        return {"attributes": {"POSITION": self.accessor(pos, "pos"),
                               "NORMAL": self.accessor(nrm, "nrm")},
                "indices": self.accessor(idx, "idx"), "material": material}

    def node(self, name, primitives, translation, scale=None):
        self.doc["meshes"].append({"name": name, "primitives": primitives})
        n = {"name": name, "mesh": len(self.doc["meshes"]) - 1, "translation": translation}
        if scale:
            n["scale"] = scale
        self.doc["nodes"].append(n)
        self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)


def main():
    b = Builder()
    colours = [(0.9, 0.15, 0.1), (0.1, 0.7, 0.2), (0.95, 0.95, 0.95), (0.3, 0.3, 0.3),
               (0.15, 0.35, 0.95), (0.9, 0.8, 0.1)]  # +X -X +Y -Y +Z -Z
    faces = []
    for f, rgb in enumerate(colours):
        pos, nrm, idx = cube_face(f // 2, 1 if f % 2 == 0 else -1)
        faces.append(b.primitive(pos, nrm, idx, b.material(rgb, unlit=True)))
    b.node("cube", faces, [-1.5, 1.0, -6.0])
    # The sphere in eight stripes of longitude, alternately white and orange (unlit): its turn
    # shows as the Terrell rotation does on the cube.
    white, orange = b.material((0.9, 0.9, 0.9), unlit=True), b.material((0.95, 0.45, 0.05), unlit=True)
    stripes = [b.primitive(*sphere_stripe(12 * j, 12 * (j + 1)), white if j % 2 == 0 else orange)
               for j in range(8)]
    b.node("sphere", stripes, [1.5, 1.0, -6.0])
    # The floor: a 40 m x 40 m checkerboard of 1 m squares (two materials), at rest.
    light, dark = b.material((0.7, 0.7, 0.7), 0.9), b.material((0.25, 0.25, 0.28), 0.9)
    squares = {light: ([], [], []), dark: ([], [], [])}
    for i in range(-20, 20):
        for k in range(-30, 10):
            pos, nrm, idx = squares[light if (i + k) % 2 == 0 else dark]
            base = len(pos) // 3
            for dx, dz in ((0, 0), (0, 1), (1, 1), (1, 0)):
                pos += [i + dx, 0.0, k + dz]
                nrm += [0.0, 1.0, 0.0]
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    b.node("floor", [b.primitive(*squares[m], m) for m in (light, dark)], [0.0, 0.0, 0.0])
    b.doc["buffers"] = [{"byteLength": len(b.bin), "uri": "data:application/octet-stream;base64,"
                         + base64.b64encode(b.bin).decode()}]
    b.doc["extensionsUsed"] = ["KHR_lights_punctual", "KHR_materials_unlit"]
    b.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": [1, 1, 1], "intensity": 3.0}]}}
    b.doc["nodes"].append({"name": "sun", "rotation": [-0.3535534, 0.3535534, 0.1464466, 0.8535534],
                           "extensions": {"KHR_lights_punctual": {"light": 0}}})
    b.doc["scenes"][0]["nodes"].append(len(b.doc["nodes"]) - 1)
    with open(sys.argv[1], "w") as f:
        json.dump(b.doc, f)


if __name__ == "__main__":
    main()
