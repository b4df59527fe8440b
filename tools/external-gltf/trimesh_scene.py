"""Writes tests/fixtures/external/trimesh/scene.glb (texture embedded) with trimesh: the scene of
scene_layout.md, node transforms as matrices (trimesh's scene graph stores edges as 4x4
matrices). trimesh writes one camera, point lights through node and scene metadata
(`gltf_extensions`), and no material extensions; the second camera and the emissive strength go
in through its `tree_postprocessor` hook. trimesh keeps colours as 8-bit values, so the grey
base colour comes out as 128/255."""

import numpy as np
import trimesh
from PIL import Image
from trimesh.transformations import quaternion_matrix, scale_matrix, translation_matrix

from common import (BULB, CAMERAS, FIXTURES, MATERIALS, NODES, QUAD_INDICES, QUAD_NORMALS,
                    QUAD_POSITIONS, QUAD_UVS, TEXTURE, ZNEAR)

OUT = FIXTURES / "trimesh"


def trs(translation, rotation, scale):
    """T * R * S as glTF composes it; trimesh quaternions are (w, x, y, z)."""
    matrix = np.eye(4)
    if translation is not None:
        matrix = matrix @ translation_matrix(translation)
    if rotation is not None:
        x, y, z, w = rotation
        matrix = matrix @ quaternion_matrix([w, x, y, z])
    if scale is not None:
        matrix = matrix @ np.diag([*scale, 1.0])
    return matrix


def quad(material_name):
    spec = MATERIALS[material_name]
    texture = Image.open(TEXTURE) if spec.get("texture") else None
    material = trimesh.visual.material.PBRMaterial(
        name=material_name, baseColorFactor=spec["base_color"], metallicFactor=0.0,
        roughnessFactor=1.0, emissiveFactor=spec.get("emissive"), baseColorTexture=texture)
    visual = trimesh.visual.TextureVisuals(uv=np.array(QUAD_UVS), material=material)
    faces = np.array(QUAD_INDICES).reshape(-1, 3)
    return trimesh.Trimesh(vertices=np.array(QUAD_POSITIONS), faces=faces,
                           vertex_normals=np.array(QUAD_NORMALS), visual=visual, process=False)


def add_second_camera_and_strength(tree):
    """The parts trimesh's exporter has no field for, added to the tree it is about to write."""
    # trimesh names the camera after its node; glTF keeps the two names apart.
    tree["cameras"][0]["name"] = "top"
    oblique = CAMERAS["oblique"]
    tree["cameras"].append({"name": "oblique", "type": "perspective", "perspective": {
        "yfov": oblique["yfov"], "aspectRatio": oblique["aspect"], "znear": ZNEAR}})
    for node in tree["nodes"]:
        if node.get("name") == "cam_oblique":
            node["camera"] = len(tree["cameras"]) - 1
    for material in tree["materials"]:
        strength = MATERIALS.get(material.get("name"), {}).get("strength")
        if strength is not None:
            material.setdefault("extensions", {})["KHR_materials_emissive_strength"] = {
                "emissiveStrength": strength}
    used = set(tree.get("extensionsUsed", [])) | {"KHR_materials_emissive_strength"}
    tree["extensionsUsed"] = sorted(used)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    top = CAMERAS["top"]
    fov_y = np.degrees(top["yfov"])
    camera = trimesh.scene.Camera(name="cam_top", fov=(fov_y * top["aspect"], fov_y), z_near=ZNEAR)
    scene = trimesh.Scene(camera=camera)
    scene.metadata["gltf_extensions"] = {"KHR_lights_punctual": {"lights": [
        {"name": "bulb", "type": "point", "color": BULB["color"], "intensity": BULB["intensity"]}]}}
    for name, parent, translation, rotation, scale, holds in NODES:
        kwargs = {"frame_to": name, "frame_from": parent or scene.graph.base_frame,
                  "matrix": trs(translation, rotation, scale)}
        if holds and holds[0] == "mesh":
            kwargs["geometry"] = f"quad_{holds[1]}"
            scene.geometry[kwargs["geometry"]] = quad(holds[1])
        if holds and holds[0] == "light":
            kwargs["metadata"] = {"gltf_extensions": {"KHR_lights_punctual": {"light": 0}}}
        scene.graph.update(**kwargs)
    glb = trimesh.exchange.gltf.export_glb(scene, include_normals=True,
                                           tree_postprocessor=add_second_camera_and_strength)
    (OUT / "scene.glb").write_bytes(glb)


if __name__ == "__main__":
    main()
