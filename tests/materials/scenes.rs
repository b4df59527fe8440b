//! What materials.rs and materials_device.rs share: the glTF 2.0 Appendix B BRDF written
//! independently of the shaders (f64, world vectors), the plane-point camera and plane, and the
//! checkerboard texture.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use std::f64::consts::PI;

use crate::common::gltf::{floor, png_bytes, Camera, Mesh};
use glam::{Quat, Vec3};
use serde_json::{json, Value};

/// The 20 x 20 m plane y = 0, normal +Y, uv spanning `uv_repeats` texture periods across it.
pub fn plane(material: usize, uv_repeats: Option<f32>) -> Mesh {
    Mesh {
        texcoords: uv_repeats.map(|r| vec![[0.0, 0.0], [r, 0.0], [r, r], [0.0, r]]),
        ..floor(10.0, 0.0, material)
    }
}

pub fn gltf_material(base: [f32; 3], metallic: f32, roughness: f32, emission: f32) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": [base[0], base[1], base[2], 1.0],
        "metallicFactor": metallic, "roughnessFactor": roughness},
        "emissiveFactor": [emission, emission, emission]})
}

/// The plane-point setup: camera 2 m above the origin looking down, image up = -Z, yfov 60°.
pub fn looking_down() -> Camera {
    Camera {
        translation: Vec3::new(0.0, 2.0, 0.0),
        rotation: Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        yfov: std::f32::consts::FRAC_PI_3,
        aspect_ratio: None,
    }
}

// ---------------------------------------------------------------------------------------------
// The glTF 2.0 Appendix B BRDF, written independently of the shaders (f64, world vectors).

#[derive(Clone, Copy)]
pub struct Brdf {
    pub base: [f64; 3],
    pub metallic: f64,
    pub alpha: f64,
}

impl Brdf {
    pub fn new(base: [f32; 3], metallic: f32, roughness: f32) -> Brdf {
        Brdf {
            base: base.map(|c| c as f64),
            metallic: metallic as f64,
            alpha: (roughness as f64).powi(2),
        }
    }

    /// f(l, v) with n = +z of the frame in which `n_dot_*` and `v_dot_h`, `n_dot_h` are given.
    pub fn eval(&self, n_dot_l: f64, n_dot_v: f64, n_dot_h: f64, v_dot_h: f64) -> [f64; 3] {
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            return [0.0; 3];
        }
        let a2 = self.alpha * self.alpha;
        let d = a2 / (PI * (n_dot_h * n_dot_h * (a2 - 1.0) + 1.0).powi(2));
        let vis = 0.5
            / (n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt()
                + n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt());
        let specular = vis * d;
        let schlick = (1.0 - v_dot_h.abs()).powi(5);
        let f_dielectric = 0.04 + 0.96 * schlick;
        self.base.map(|c| {
            let metal = (c + (1.0 - c) * schlick) * specular;
            let dielectric = (1.0 - f_dielectric) * c / PI + f_dielectric * specular;
            (1.0 - self.metallic) * dielectric + self.metallic * metal
        })
    }

    pub fn eval_vectors(&self, n: Vec3, w_o: Vec3, w_i: Vec3) -> [f64; 3] {
        let h = (w_o + w_i).normalize();
        self.eval(
            n.dot(w_i) as f64,
            n.dot(w_o) as f64,
            n.dot(h) as f64,
            w_o.dot(h) as f64,
        )
    }
}

pub const CHECKER_COLORS: [[u8; 3]; 2] = [[230, 120, 20], [30, 90, 200]];

pub const CHECKER_SIDE: u32 = 32;

/// Which colour texel (u, v) of the checkerboard has: 8 x 8-texel cells.
pub fn checker_cell(u: u32, v: u32) -> usize {
    ((u / 8 + v / 8) % 2) as usize
}

pub fn write_checker_png(path: &std::path::Path) {
    let mut rgb = Vec::new();
    for v in 0..CHECKER_SIDE {
        for u in 0..CHECKER_SIDE {
            rgb.extend_from_slice(&CHECKER_COLORS[checker_cell(u, v)]);
        }
    }
    let png = png_bytes(CHECKER_SIDE, CHECKER_SIDE, png::ColorType::Rgb, &rgb);
    std::fs::write(path, png).unwrap();
}
