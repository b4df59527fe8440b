// Writes tests/fixtures/external/gltf-transform/scene.glb (texture embedded) with
// @gltf-transform/core: the scene of scene_layout.md, node transforms as TRS. The numbers are
// those of common.py (the Python generators' copy).
import { readFileSync, mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Document, NodeIO } from '@gltf-transform/core';
import { KHRLightsPunctual, KHRMaterialsEmissiveStrength } from '@gltf-transform/extensions';

const here = dirname(fileURLToPath(import.meta.url));
const out = join(here, '..', '..', 'tests', 'fixtures', 'external', 'gltf-transform');

function axisAngle(axis, degrees) {
  const half = (degrees * Math.PI) / 360;
  const s = Math.sin(half);
  return [axis[0] * s, axis[1] * s, axis[2] * s, Math.cos(half)];
}
const X = [1, 0, 0], Y = [0, 1, 0], Z = [0, 0, 1];

const doc = new Document();
const buffer = doc.createBuffer();
const lights = doc.createExtension(KHRLightsPunctual);
const strength = doc.createExtension(KHRMaterialsEmissiveStrength);

// The unit quad in y = 0, counter-clockwise seen from +Y.
const quadPositions = [-0.5, 0, -0.5, 0.5, 0, -0.5, 0.5, 0, 0.5, -0.5, 0, 0.5];
const positions = doc.createAccessor('quad_positions').setType('VEC3').setBuffer(buffer)
  .setArray(new Float32Array(quadPositions));
const normals = doc.createAccessor('quad_normals').setType('VEC3').setBuffer(buffer)
  .setArray(new Float32Array([0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0]));
const uvs = doc.createAccessor('quad_uvs').setType('VEC2').setBuffer(buffer)
  .setArray(new Float32Array([0, 0, 1, 0, 1, 1, 0, 1]));
const indices = doc.createAccessor('quad_indices').setType('SCALAR').setBuffer(buffer)
  .setArray(new Uint16Array([0, 3, 2, 0, 2, 1]));

const texture = doc.createTexture('ground').setMimeType('image/png')
  .setImage(new Uint8Array(readFileSync(join(here, 'ground.png'))));
const materials = {
  checker: doc.createMaterial('checker').setBaseColorFactor([1, 1, 1, 1])
    .setBaseColorTexture(texture).setMetallicFactor(0).setRoughnessFactor(1),
  grey: doc.createMaterial('grey').setBaseColorFactor([0.5, 0.5, 0.5, 1])
    .setMetallicFactor(0).setRoughnessFactor(1),
  emitter: doc.createMaterial('emitter').setBaseColorFactor([0, 0, 0, 1])
    .setMetallicFactor(0).setRoughnessFactor(1).setEmissiveFactor([1, 1, 1])
    .setExtension('KHR_materials_emissive_strength',
      strength.createEmissiveStrength().setEmissiveStrength(30)),
};
function quad(material) {
  const primitive = doc.createPrimitive().setAttribute('POSITION', positions)
    .setAttribute('NORMAL', normals).setAttribute('TEXCOORD_0', uvs).setIndices(indices)
    .setMaterial(materials[material]);
  return doc.createMesh(`quad_${material}`).addPrimitive(primitive);
}

function node(name, { t, r, s } = {}) {
  const n = doc.createNode(name);
  if (t) n.setTranslation(t);
  if (r) n.setRotation(r);
  if (s) n.setScale(s);
  return n;
}
const stage = node('stage', { t: [0.25, 0, -0.5], r: axisAngle(Y, 30) });
const ground = node('ground', { s: [2, 1, 2] });
ground.addChild(node('tile_textured', { t: [-0.5, 0, 0] }).setMesh(quad('checker')));
ground.addChild(node('tile_grey', { t: [0.5, 0, 0] }).setMesh(quad('grey')));
const lampArm = node('lamp_arm', { t: [-1, 1.2, 0], r: axisAngle(Z, 20) });
lampArm.addChild(node('lamp', { r: axisAngle(X, 180), s: [0.5, 1, 0.5] }).setMesh(quad('emitter')));
const rig = node('camera_rig', { t: [1, 0.9, 0] });
rig.addChild(node('cam_top', { r: axisAngle(X, -90) }).setCamera(
  doc.createCamera('top').setType('perspective').setYFov(0.7).setAspectRatio(1).setZNear(0.01)));
rig.addChild(node('cam_oblique', { t: [0, 0.6, 2.5], r: axisAngle(X, -25) }).setCamera(
  doc.createCamera('oblique').setType('perspective').setYFov(0.9).setAspectRatio(1.5)
    .setZNear(0.01)));
const bulb = node('bulb', { t: [1, 1.5, 0] }).setExtension('KHR_lights_punctual',
  lights.createLight('bulb').setType('point').setColor([1, 1, 1]).setIntensity(4));
for (const child of [ground, lampArm, rig, bulb]) stage.addChild(child);
doc.createScene('external').addChild(stage);

mkdirSync(out, { recursive: true });
const io = new NodeIO().registerExtensions([KHRLightsPunctual, KHRMaterialsEmissiveStrength]);
await io.write(join(out, 'scene.glb'), doc);
