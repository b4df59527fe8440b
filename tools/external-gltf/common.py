"""The scene of scene_layout.md as plain numbers, shared by the Python generators."""

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
FIXTURES = REPO / "tests" / "fixtures" / "external"
TEXTURE = HERE / "ground.png"


def axis_angle(axis, degrees):
    """Unit quaternion (x, y, z, w) for a rotation of `degrees` about `axis`."""
    half = math.radians(degrees) / 2.0
    s = math.sin(half)
    return [axis[0] * s, axis[1] * s, axis[2] * s, math.cos(half)]


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)

# The unit quad in y = 0, counter-clockwise seen from +Y.
QUAD_POSITIONS = [[-0.5, 0.0, -0.5], [0.5, 0.0, -0.5], [0.5, 0.0, 0.5], [-0.5, 0.0, 0.5]]
QUAD_NORMALS = [[0.0, 1.0, 0.0]] * 4
QUAD_UVS = [[p[0] + 0.5, p[2] + 0.5] for p in QUAD_POSITIONS]
QUAD_INDICES = [0, 3, 2, 0, 2, 1]

MATERIALS = {
    "checker": {"base_color": [1.0, 1.0, 1.0, 1.0], "texture": True},
    "grey": {"base_color": [0.5, 0.5, 0.5, 1.0]},
    "emitter": {"base_color": [0.0, 0.0, 0.0, 1.0], "emissive": [1.0, 1.0, 1.0], "strength": 30.0},
}

# name: (parent, translation, rotation quaternion, scale, what the node holds)
NODES = [
    ("stage", None, [0.25, 0.0, -0.5], axis_angle(Y, 30.0), None, None),
    ("ground", "stage", None, None, [2.0, 1.0, 2.0], None),
    ("tile_textured", "ground", [-0.5, 0.0, 0.0], None, None, ("mesh", "checker")),
    ("tile_grey", "ground", [0.5, 0.0, 0.0], None, None, ("mesh", "grey")),
    ("lamp_arm", "stage", [-1.0, 1.2, 0.0], axis_angle(Z, 20.0), None, None),
    ("lamp", "lamp_arm", None, axis_angle(X, 180.0), [0.5, 1.0, 0.5], ("mesh", "emitter")),
    ("camera_rig", "stage", [1.0, 0.9, 0.0], None, None, None),
    ("cam_top", "camera_rig", None, axis_angle(X, -90.0), None, ("camera", "top")),
    ("cam_oblique", "camera_rig", [0.0, 0.6, 2.5], axis_angle(X, -25.0), None, ("camera", "oblique")),
    ("bulb", "stage", [1.0, 1.5, 0.0], None, None, ("light", "bulb")),
]

CAMERAS = {"top": {"yfov": 0.7, "aspect": 1.0}, "oblique": {"yfov": 0.9, "aspect": 1.5}}
BULB = {"color": [1.0, 1.0, 1.0], "intensity": 4.0}
ZNEAR = 0.01


def children(parent):
    return [n[0] for n in NODES if n[1] == parent]
