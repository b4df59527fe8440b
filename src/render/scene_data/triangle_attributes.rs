//! The per-triangle attributes, each a buffer in BVH order that the shaders interpolate at a
//! hit: texture coordinates, shading normals, tangents and vertex colours (each empty when the
//! scene or the render does not use it).

use glam::Vec3;

use crate::interface::*;
use crate::scene::Scene;

use super::normal_packing::{pack_normal, pack_tangents};

/// `SceneData::triangle_uvs` of the triangles in `order`: empty unless `textured` (the atlas
/// holds textures).
pub(super) fn texture_coordinates(
    scene: &Scene,
    order: &[u32],
    textured: bool,
) -> Vec<GpuTriangleUv> {
    let mut uvs = Vec::new();
    if !textured {
        return uvs;
    }
    let uv = |[a, b, c]: [glam::Vec2; 3]| GpuTriangleUv {
        uv0_uv1: [a.x, a.y, b.x, b.y],
        uv2: [c.x, c.y, 0.0, 0.0],
    };
    uvs.extend(order.iter().map(|&index| {
        uv(scene.triangles[index as usize]
            .texcoords
            .unwrap_or_default())
    }));
    if reads_texcoord_set1(scene) {
        uvs.extend(order.iter().map(|&index| {
            uv(scene.triangles[index as usize]
                .attributes
                .texcoords1
                .unwrap_or_default())
        }));
    }
    uvs
}

/// `SceneData::triangle_normals` of the triangles in `order`: empty unless `shading_normals`.
pub(super) fn shading_normals(
    scene: &Scene,
    order: &[u32],
    shading_normals: bool,
) -> Vec<GpuTriangleNormals> {
    if !shading_normals {
        return Vec::new();
    }
    order
        .iter()
        .map(|&index| {
            let t = &scene.triangles[index as usize];
            // A corner without a usable NORMAL (none in the mesh, or one a pose collapsed)
            // takes the geometric normal.
            let ng = t.geometric_normal();
            let corner = |k: usize| {
                let n = t.normals.map_or(Vec3::ZERO, |n| n[k].normalize_or_zero());
                pack_normal(if n == Vec3::ZERO { ng } else { n })
            };
            GpuTriangleNormals {
                normal0: corner(0),
                normal1: corner(1),
                normal2: corner(2),
            }
        })
        .collect()
}

/// `SceneData::triangle_tangents` of the triangles in `order`: empty unless `normal_maps` (a
/// used material has one and the atlas holds textures); zero where the material has none.
pub(super) fn tangents(
    scene: &Scene,
    order: &[u32],
    normal_maps: bool,
) -> Vec<GpuTriangleTangents> {
    if !normal_maps {
        return Vec::new();
    }
    order
        .iter()
        .map(|&index| {
            let t = &scene.triangles[index as usize];
            let material = &scene.materials[t.material as usize];
            match t.tangents {
                Some(tangents) if material.has_normal_map() => pack_tangents(tangents),
                _ => GpuTriangleTangents::default(),
            }
        })
        .collect()
}

/// Whether some triangle's material samples a texture with TEXCOORD_1.
fn reads_texcoord_set1(scene: &Scene) -> bool {
    scene.triangles.iter().any(|t| {
        scene.materials.get(t.material as usize).is_some_and(|m| {
            let (t, c) = (&m.textures, &m.texture_coordinates);
            (t.base_color.is_some() && c.base_color.set == 1)
                || (t.metallic_roughness.is_some() && c.metallic_roughness.set == 1)
                || (t.emissive.is_some() && c.emissive.set == 1)
        })
    })
}

/// COLOR_0 of every triangle in `order` (BVH order), white where a mesh has none; empty when
/// no triangle has COLOR_0.
pub(super) fn colors(scene: &Scene, order: &[u32]) -> Vec<GpuTriangleColors> {
    if scene
        .triangles
        .iter()
        .all(|t| t.attributes.colors.is_none())
    {
        return Vec::new();
    }
    order
        .iter()
        .map(|&index| {
            let colors = scene.triangles[index as usize].attributes.colors;
            let [c0, c1, c2] = colors.unwrap_or([glam::Vec4::ONE; 3]).map(|c| c.to_array());
            GpuTriangleColors {
                color0: c0,
                color1: c1,
                color2: c2,
            }
        })
        .collect()
}
