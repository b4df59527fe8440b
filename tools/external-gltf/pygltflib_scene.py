"""Writes tests/fixtures/external/pygltflib/scene.gltf (+ scene.bin, ground.png external) with
pygltflib: the scene of scene_layout.md, node transforms as TRS; and the same scene as
scene-embedded.gltf, buffer and image as base64 data URIs (pygltflib's own conversion)."""

import shutil
import struct

import pygltflib as g

from common import (BULB, CAMERAS, FIXTURES, MATERIALS, NODES, QUAD_INDICES, QUAD_NORMALS,
                    QUAD_POSITIONS, QUAD_UVS, TEXTURE, ZNEAR, children)

OUT = FIXTURES / "pygltflib"


def pack(fmt, rows):
    return b"".join(struct.pack(fmt, *row) for row in rows)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    positions = pack("<3f", QUAD_POSITIONS)
    normals = pack("<3f", QUAD_NORMALS)
    uvs = pack("<2f", QUAD_UVS)
    indices = struct.pack(f"<{len(QUAD_INDICES)}H", *QUAD_INDICES)
    blob = positions + normals + uvs + indices
    offsets = [0, len(positions), len(positions) + len(normals),
               len(positions) + len(normals) + len(uvs)]

    gltf = g.GLTF2(asset=g.Asset(version="2.0", generator=f"pygltflib {g.__version__}"))
    gltf.buffers = [g.Buffer(uri="scene.bin", byteLength=len(blob))]
    gltf.bufferViews = [
        g.BufferView(buffer=0, byteOffset=offsets[0], byteLength=len(positions), target=g.ARRAY_BUFFER),
        g.BufferView(buffer=0, byteOffset=offsets[1], byteLength=len(normals), target=g.ARRAY_BUFFER),
        g.BufferView(buffer=0, byteOffset=offsets[2], byteLength=len(uvs), target=g.ARRAY_BUFFER),
        g.BufferView(buffer=0, byteOffset=offsets[3], byteLength=len(indices),
                     target=g.ELEMENT_ARRAY_BUFFER),
    ]
    gltf.accessors = [
        g.Accessor(bufferView=0, componentType=g.FLOAT, count=4, type=g.VEC3,
                   min=[-0.5, 0.0, -0.5], max=[0.5, 0.0, 0.5]),
        g.Accessor(bufferView=1, componentType=g.FLOAT, count=4, type=g.VEC3),
        g.Accessor(bufferView=2, componentType=g.FLOAT, count=4, type=g.VEC2),
        g.Accessor(bufferView=3, componentType=g.UNSIGNED_SHORT, count=len(QUAD_INDICES), type=g.SCALAR),
    ]
    gltf.images = [g.Image(uri="ground.png", mimeType="image/png")]
    gltf.samplers = [g.Sampler(magFilter=g.NEAREST, minFilter=g.NEAREST)]
    gltf.textures = [g.Texture(source=0, sampler=0)]

    material_index = {}
    for name, spec in MATERIALS.items():
        pbr = g.PbrMetallicRoughness(baseColorFactor=spec["base_color"], metallicFactor=0.0,
                                     roughnessFactor=1.0)
        if spec.get("texture"):
            pbr.baseColorTexture = g.TextureInfo(index=0)
        material = g.Material(name=name, pbrMetallicRoughness=pbr)
        if "emissive" in spec:
            material.emissiveFactor = spec["emissive"]
            material.extensions = {"KHR_materials_emissive_strength": {"emissiveStrength": spec["strength"]}}
        material_index[name] = len(gltf.materials)
        gltf.materials.append(material)

    camera_index, mesh_index = {}, {}
    for name, spec in CAMERAS.items():
        camera_index[name] = len(gltf.cameras)
        gltf.cameras.append(g.Camera(name=name, type="perspective", perspective=g.Perspective(
            yfov=spec["yfov"], aspectRatio=spec["aspect"], znear=ZNEAR)))
    for name in MATERIALS:
        mesh_index[name] = len(gltf.meshes)
        gltf.meshes.append(g.Mesh(name=f"quad_{name}", primitives=[g.Primitive(
            attributes=g.Attributes(POSITION=0, NORMAL=1, TEXCOORD_0=2), indices=3,
            material=material_index[name])]))

    node_index = {n[0]: i for i, n in enumerate(NODES)}
    for name, _parent, translation, rotation, scale, holds in NODES:
        node = g.Node(name=name, translation=translation, rotation=rotation, scale=scale,
                      children=[node_index[c] for c in children(name)])
        if holds and holds[0] == "mesh":
            node.mesh = mesh_index[holds[1]]
        elif holds and holds[0] == "camera":
            node.camera = camera_index[holds[1]]
        elif holds and holds[0] == "light":
            node.extensions = {"KHR_lights_punctual": {"light": 0}}
        gltf.nodes.append(node)

    gltf.extensions = {"KHR_lights_punctual": {"lights": [
        {"name": "bulb", "type": "point", "color": BULB["color"], "intensity": BULB["intensity"]}]}}
    gltf.extensionsUsed = ["KHR_lights_punctual", "KHR_materials_emissive_strength"]
    gltf.scenes = [g.Scene(name="external", nodes=[node_index["stage"]])]
    gltf.scene = 0

    (OUT / "scene.bin").write_bytes(blob)
    shutil.copyfile(TEXTURE, OUT / "ground.png")
    gltf.save_json(str(OUT / "scene.gltf"))

    embedded = g.GLTF2().load(str(OUT / "scene.gltf"))
    embedded.convert_images(g.ImageFormat.DATAURI, path=str(OUT))
    embedded.convert_buffers(g.BufferFormat.DATAURI)
    embedded.save_json(str(OUT / "scene-embedded.gltf"))


if __name__ == "__main__":
    main()
