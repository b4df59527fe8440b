//! What a scene needs (DESIGN.md §4): the features found at load decide the shader variants
//! (specialization constants) and which buffers exist. `sppm info` prints this plan.

use crate::interface::*;
use crate::scene::{MaterialKind, Scene};
use crate::stats::Kernel;

use super::{DirectLighting, RenderSettings};

#[derive(Clone, Debug)]
pub struct RenderPlan {
    pub has_specular: bool,
    /// glTF reference BRDF or rough dielectric used.
    pub has_glossy: bool,
    /// Some used material samples a texture: UVs and the atlas are uploaded.
    pub has_textures: bool,
    pub has_area_lights: bool,
    pub has_point_lights: bool,
    pub direct: DirectLighting,
    pub workgroup_size: u32,
    pub kernel: Kernel,
    /// Error-estimation statistics kept (their buffers are allocated only then).
    pub error_estimate: bool,
}

impl RenderPlan {
    pub fn new(scene: &Scene, settings: &RenderSettings) -> RenderPlan {
        let mut used = vec![false; scene.materials.len()];
        for t in &scene.triangles {
            if let Some(u) = used.get_mut(t.material as usize) {
                *u = true;
            }
        }
        let used_materials = || {
            scene
                .materials
                .iter()
                .zip(&used)
                .filter(|(_, u)| **u)
                .map(|(m, _)| m)
        };
        RenderPlan {
            has_specular: used_materials().any(|m| {
                matches!(
                    m.kind,
                    MaterialKind::Mirror | MaterialKind::Dielectric { .. }
                )
            }),
            has_glossy: used_materials().any(|m| {
                matches!(
                    m.kind,
                    MaterialKind::MetallicRoughness { .. } | MaterialKind::RoughDielectric { .. }
                )
            }),
            has_textures: used_materials().any(|m| m.textures.any()),
            has_area_lights: used_materials().any(|m| m.is_emissive()),
            has_point_lights: !scene.point_lights.is_empty(),
            direct: settings.direct,
            workgroup_size: settings.workgroup_size,
            kernel: settings.kernel,
            error_estimate: settings.error_estimate,
        }
    }

    /// Specialization constants shared by every pass (the scan overrides the workgroup size).
    pub fn specialization(&self) -> Vec<(u32, u32)> {
        let kernel = match self.kernel {
            Kernel::Box => KERNEL_BOX,
            Kernel::Biweight => KERNEL_BIWEIGHT,
        };
        vec![
            (SPEC_WORKGROUP_SIZE, self.workgroup_size),
            (SPEC_HAS_SPECULAR, self.has_specular as u32),
            (SPEC_HAS_AREA_LIGHTS, self.has_area_lights as u32),
            (SPEC_HAS_POINT_LIGHTS, self.has_point_lights as u32),
            (
                SPEC_DIRECT_PHOTONS,
                (self.direct == DirectLighting::Photons) as u32,
            ),
            (SPEC_KERNEL, kernel),
            (SPEC_ERROR_ESTIMATE, self.error_estimate as u32),
            (SPEC_HAS_GLOSSY, self.has_glossy as u32),
            (SPEC_HAS_TEXTURES, self.has_textures as u32),
        ]
    }

    /// One line per decision, for `sppm info`.
    pub fn describe(&self) -> Vec<String> {
        let on = |b: bool| if b { "compiled in" } else { "left out" };
        let direct = match self.direct {
            DirectLighting::NextEvent => {
                "next-event estimation with MIS at the visible point, photons at depth >= 1"
            }
            DirectLighting::Photons => "photons only (all depths)",
        };
        let error = if self.error_estimate {
            "on (Laplacian and per-pass variance kept)"
        } else {
            "off"
        };
        vec![
            format!("specular (mirror/glass) code: {}", on(self.has_specular)),
            format!(
                "glossy (glTF BRDF, rough glass) code: {}",
                on(self.has_glossy)
            ),
            format!("texture sampling: {}", on(self.has_textures)),
            format!("area-light sampling: {}", on(self.has_area_lights)),
            format!("point-light sampling: {}", on(self.has_point_lights)),
            format!("direct light: {direct}"),
            format!("density kernel: {:?}", self.kernel),
            format!("error estimation: {error}"),
            format!("workgroup size: {}", self.workgroup_size),
        ]
    }
}
