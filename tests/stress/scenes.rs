//! The scenes of the stability cases (stress.rs, stress_device.rs): the bundled ones rescaled or
//! rebuilt in code from triangles, boxes and spheres.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::*;
use glam::Vec3;
use sppm::scene::{Material, MaterialKind, Scene, Triangle};

pub fn recompute_bounds(scene: &mut Scene) {
    let points = scene
        .triangles
        .iter()
        .flat_map(|t| t.positions)
        .chain(scene.point_lights.iter().map(|l| l.position));
    let (lo, hi) = points.fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    scene.bounds_min = lo;
    scene.bounds_max = hi;
}

/// A material like `template` (so fields added later keep their defaults) of another kind.
pub fn material(template: &Material, name: &str, kind: MaterialKind, base_color: Vec3) -> Material {
    Material {
        name: name.into(),
        kind,
        base_color,
        emission: Vec3::ZERO,
        ..template.clone()
    }
}

/// Adds clear glass (ior 1.5) like the scene's first material; returns its index.
pub fn push_glass(scene: &mut Scene) -> u32 {
    scene.materials.push(material(
        &scene.materials[0],
        "glass",
        MaterialKind::Dielectric { ior: 1.5 },
        Vec3::ONE,
    ));
    scene.materials.len() as u32 - 1
}

pub fn triangle(positions: [Vec3; 3], material: u32) -> Triangle {
    Triangle {
        positions,
        normals: None,
        texcoords: None,
        material,
        attributes: Default::default(),
        tangents: None,
    }
}

/// Quad `corner, corner + u, corner + u + v, corner + v`; counter-clockwise normal u x v.
pub fn quad(corner: Vec3, u: Vec3, v: Vec3, material: u32) -> [Triangle; 2] {
    [
        triangle([corner, corner + u, corner + u + v], material),
        triangle([corner, corner + u + v, corner + v], material),
    ]
}

/// Axis-aligned box (12 triangles), normals outward.
pub fn boxed(lo: Vec3, hi: Vec3, material: u32) -> Vec<Triangle> {
    let d = hi - lo;
    let (x, y, z) = (Vec3::X * d.x, Vec3::Y * d.y, Vec3::Z * d.z);
    [
        quad(lo, y, x, material),     // -z
        quad(lo + z, x, y, material), // +z
        quad(lo, z, y, material),     // -x
        quad(lo + x, y, z, material), // +x
        quad(lo, x, z, material),     // -y
        quad(lo + y, z, x, material), // +y
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Latitude-longitude sphere, normals outward.
pub fn sphere(center: Vec3, radius: f32, rings: u32, material: u32) -> Vec<Triangle> {
    let point = |i: u32, j: u32| {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        let phi = std::f32::consts::PI * j as f32 / rings as f32;
        center
            + radius
                * Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                )
    };
    let mut out = Vec::new();
    for i in 0..rings {
        for j in 0..2 * rings {
            let (a, b, c, d) = (
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            );
            if i > 0 {
                out.push(triangle([a, d, c], material));
            }
            if i + 1 < rings {
                out.push(triangle([a, c, b], material));
            }
        }
    }
    out
}

/// The cornell room lit only by a point light inside a closed glass box: next-event estimation
/// is blocked by the glass, photons carry all the light. NEE adds nothing, and the room gets
/// the light of the bare point light.
/// (the cornell room lit only by a point light, the same with a closed glass box of 10 cm
/// around the light, 1 cm above the short block; `open_faces` of the 12 triangles of both of
/// its walls left out).
pub fn point_light_in_a_glass_cube(open_faces: usize) -> (Scene, Scene) {
    let mut bare = load("cornell");
    let plane = load("plane-point");
    for m in &mut bare.materials {
        m.emission = Vec3::ZERO;
    }
    let mut light = plane.point_lights[0].clone();
    light.position = Vec3::new(0.278, 0.39, 0.28);
    light.intensity = Vec3::splat(0.3);
    bare.point_lights = vec![light];
    let mut glass = bare.clone();
    let g = push_glass(&mut glass);
    let c = Vec3::new(0.278, 0.39, 0.28);
    // A hollow cube (walls 5 mm thick, the inner box wound inward): a solid one would trap
    // the light whose three direction cosines all lie below cos(critical angle) by total
    // internal reflection forever.
    let outer = boxed(c - Vec3::splat(0.05), c + Vec3::splat(0.05), g);
    let inner = boxed(c - Vec3::splat(0.045), c + Vec3::splat(0.045), g)
        .into_iter()
        .map(|mut t| {
            t.positions.swap(1, 2);
            t
        });
    glass.triangles.extend(outer.into_iter().skip(open_faces));
    glass.triangles.extend(inner.skip(open_faces));
    recompute_bounds(&mut glass);
    (bare, glass)
}
