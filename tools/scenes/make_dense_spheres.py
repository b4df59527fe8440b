#!/usr/bin/env python3
"""Writes cornell-spheres with its two spheres tessellated finely: the large scene of the
throughput benchmark (issue 10: about 650k triangles), made from the committed
scenes/cornell-spheres so that it is the same room, camera, light and materials.

    python3 tools/scenes/make_dense_spheres.py OUT_DIR [SEGMENTS]

writes OUT_DIR/cornell-spheres-dense/scene.gltf and scene.bin (about 12 MB at the default
SEGMENTS = 570: each sphere a latitude-longitude mesh of SEGMENTS around and SEGMENTS / 2
rings, 2 SEGMENTS (SEGMENTS / 2 - 1) triangles, counter-clockwise seen from outside). The
spheres keep the centre and radius of the committed meshes (the middle of their bounds and
the largest vertex distance from it). Not committed: too large for the repository, and
deterministic, so `sppm bench OUT_DIR/cornell-spheres-dense/scene.gltf` measures the same
scene anywhere. Python standard library only.
"""

import json
import math
import struct
import sys
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2] / "scenes" / "cornell-spheres"
SPHERES = ("mirror_sphere", "glass_sphere")
FLOAT, UINT = 5126, 5125


def read_positions(gltf, blob, accessor):
    a = gltf["accessors"][accessor]
    view = gltf["bufferViews"][a["bufferView"]]
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    values = struct.unpack_from("<%df" % (3 * a["count"]), blob, start)
    return [values[i : i + 3] for i in range(0, len(values), 3)]


def centre_and_radius(points):
    lo = [min(p[k] for p in points) for k in range(3)]
    hi = [max(p[k] for p in points) for k in range(3)]
    centre = [(lo[k] + hi[k]) / 2 for k in range(3)]
    radius = max(math.dist(p, centre) for p in points)
    return centre, radius


def sphere(centre, radius, segments):
    """Vertices and triangle indices of a latitude-longitude sphere, normals outward."""
    rings = segments // 2
    vertices = [(centre[0], centre[1] + radius, centre[2])]
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            vertices.append((
                centre[0] + radius * math.sin(theta) * math.cos(phi),
                centre[1] + radius * math.cos(theta),
                centre[2] - radius * math.sin(theta) * math.sin(phi),
            ))
    vertices.append((centre[0], centre[1] - radius, centre[2]))
    south = len(vertices) - 1

    def ring(i, j):
        return 1 + (i - 1) * segments + j % segments

    indices = []
    for j in range(segments):
        indices += [0, ring(1, j), ring(1, j + 1)]
        indices += [south, ring(rings - 1, j + 1), ring(rings - 1, j)]
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b = ring(i, j), ring(i, j + 1)
            c, d = ring(i + 1, j), ring(i + 1, j + 1)
            indices += [a, c, d, a, d, b]
    return vertices, indices


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    out = Path(sys.argv[1]) / "cornell-spheres-dense"
    segments = int(sys.argv[2]) if len(sys.argv) == 3 else 570
    if segments < 4 or segments % 2:
        sys.exit("SEGMENTS must be an even number of at least 4")
    gltf = json.loads((SOURCE / "scene.gltf").read_text())
    blob = (SOURCE / "scene.bin").read_bytes()

    data = bytearray()
    views, accessors = [], []

    def add(payload, fmt, count, gltf_type, component, bounds=None):
        while len(data) % 4:
            data.append(0)
        views.append({"buffer": 0, "byteOffset": len(data), "byteLength": struct.calcsize(fmt)})
        data.extend(struct.pack(fmt, *payload))
        accessor = {"bufferView": len(views) - 1, "componentType": component, "count": count,
                    "type": gltf_type}
        if bounds:
            accessor["min"], accessor["max"] = bounds
        accessors.append(accessor)
        return len(accessors) - 1

    for mesh in gltf["meshes"]:
        for primitive in mesh["primitives"]:
            points = read_positions(gltf, blob, primitive["attributes"]["POSITION"])
            if mesh["name"] in SPHERES:
                vertices, indices = sphere(*centre_and_radius(points), segments)
            else:
                a = gltf["accessors"][primitive["indices"]]
                view = gltf["bufferViews"][a["bufferView"]]
                start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
                assert a["componentType"] == UINT, "the generator reads 32-bit indices"
                vertices = points
                indices = list(struct.unpack_from("<%dI" % a["count"], blob, start))
            flat = [c for v in vertices for c in v]
            bounds = ([min(v[k] for v in vertices) for k in range(3)],
                      [max(v[k] for v in vertices) for k in range(3)])
            primitive["attributes"] = {
                "POSITION": add(flat, "<%df" % len(flat), len(vertices), "VEC3", FLOAT, bounds)}
            primitive["indices"] = add(indices, "<%dI" % len(indices), len(indices), "SCALAR", UINT)

    gltf["accessors"], gltf["bufferViews"] = accessors, views
    gltf["buffers"] = [{"uri": "scene.bin", "byteLength": len(data)}]
    gltf["asset"]["generator"] = "tools/scenes/make_dense_spheres.py"
    out.mkdir(parents=True, exist_ok=True)
    (out / "scene.bin").write_bytes(bytes(data))
    (out / "scene.gltf").write_text(json.dumps(gltf, indent=1) + "\n")
    triangles = sum(accessors[p["indices"]]["count"] // 3 for m in gltf["meshes"] for p in m["primitives"])
    print(f"wrote {out / 'scene.gltf'}: {triangles} triangles")


if __name__ == "__main__":
    main()
