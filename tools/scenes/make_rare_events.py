#!/usr/bin/env python3
"""Writes the rare-event scenes of the error-estimate tests (tests/rare_events_device.rs, README
"Where it fails"): scenes whose camera paths cross glass, where each crossing picks reflection
or refraction by Fresnel and a pixel's per-pass estimates are rare bright values among many
ordinary ones.

    python3 tools/scenes/make_rare_events.py            # writes into scenes/ of this repository
    python3 tools/scenes/make_rare_events.py OUT_DIR    # writes into OUT_DIR/<name>/

Built with the showcase generator's helpers (make_showcase.py, same conventions); deterministic.
Each folder also holds `reference.exr`, a converged render of sppm itself (the command is in
`scene_info.json`): the tests measure the error estimate against it, not the renderer.
"""

import json
import sys
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the repository
sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_showcase as s  # noqa: E402

SIZE = {"width": 64, "height": 64}


def room(g):
    """A diffuse room, 3 x 2.5 x 4 m, one red wall."""
    wall = g.material(s.lambert("walls", [0.75, 0.75, 0.72]))
    red = g.material(s.lambert("red wall", [0.7, 0.15, 0.1]))
    g.object("room", [(s.room([-1.5, 0.0, -1.5], [1.5, 2.5, 2.5]), wall)])
    red_wall = s.quad([[-1.49, 0.0, 2.5], [-1.49, 0.0, -1.5], [-1.49, 2.5, -1.5], [-1.49, 2.5, 2.5]])
    g.object("red wall", [(red_wall, red)])


def glass_cube_light():
    """An area light (a small emissive cube) inside a solid glass cube that hangs in a diffuse
    room: every pixel that sees the cube sees the light through one or two Fresnel choices."""
    g = s.Gltf("glass-cube-light")
    g.root["scenes"][0]["extras"] = dict(SIZE)
    room(g)
    glass = g.material(s.glass("glass", 1.5))
    lamp = g.material(s.emitter("lamp", [1.0, 0.9, 0.8], 15.0))
    g.object("glass cube", [(s.box([-0.35, 0.6, -0.35], [0.35, 1.3, 0.35]), glass)])
    g.object("lamp", [(s.box([-0.08, 0.87, -0.08], [0.08, 1.03, 0.08]), lamp)])
    g.camera([0.7, 1.45, 2.2], [0.0, 0.95, 0.0], 45)
    return g


def glass_sphere_light():
    """A glass sphere in front of a small bright square light on the back wall: the light is
    seen through the sphere, and in it by reflection."""
    g = s.Gltf("glass-sphere-light")
    g.root["scenes"][0]["extras"] = dict(SIZE)
    room(g)
    glass = g.material(s.glass("glass", 1.5))
    lamp = g.material(s.emitter("lamp", [1.0, 0.95, 0.9], 40.0))
    # Faceted on purpose (no NORMAL): tests/rare_events_device.rs's figures were measured on it.
    sphere = s.sphere([0.0, 1.1, 0.2], 0.4, 24, 48)
    sphere.normals = None
    g.object("glass sphere", [(sphere, glass)])
    h, y, z = 0.12, 1.25, -1.49
    g.object("lamp", [(s.quad([[-h, y - h, z], [h, y - h, z], [h, y + h, z], [-h, y + h, z]]), lamp)])
    g.camera([0.25, 1.2, 2.3], [0.0, 1.1, 0.0], 40)
    return g


SCENES = [glass_cube_light, glass_sphere_light]


def main():
    out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "scenes"
    for make in SCENES:
        g = make()
        g.root["asset"]["generator"] = "sppm tools/scenes/make_rare_events.py"
        folder = g.write(out_dir)
        print("%s: %d triangles" % (folder, sum(
            g.root["accessors"][p["indices"]]["count"] // 3 for m in g.root["meshes"] for p in m["primitives"])))


if __name__ == "__main__":
    main()
