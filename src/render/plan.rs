//! What a scene needs (DESIGN.md §4): the features found at load decide the shader variants
//! (specialization constants) and which passes run. `sppm info` prints this plan.

use crate::interface::*;
use crate::scene::{MaterialKind, Scene};

use super::DirectLighting;

#[derive(Clone, Debug)]
pub struct RenderPlan {
    pub has_specular: bool,
    pub has_area_lights: bool,
    pub has_point_lights: bool,
    pub direct: DirectLighting,
    pub workgroup_size: u32,
}

impl RenderPlan {
    pub fn new(scene: &Scene, direct: DirectLighting, workgroup_size: u32) -> RenderPlan {
        let used: Vec<bool> = {
            let mut used = vec![false; scene.materials.len()];
            for t in &scene.triangles {
                if let Some(u) = used.get_mut(t.material as usize) {
                    *u = true;
                }
            }
            used
        };
        let used_materials = || {
            scene
                .materials
                .iter()
                .zip(&used)
                .filter(|(_, u)| **u)
                .map(|(m, _)| m)
        };
        RenderPlan {
            has_specular: used_materials().any(|m| m.kind != MaterialKind::Lambert),
            has_area_lights: used_materials().any(|m| m.is_emissive()),
            has_point_lights: !scene.point_lights.is_empty(),
            direct,
            workgroup_size,
        }
    }

    /// Specialization constants shared by every pass (the scan overrides the workgroup size).
    pub fn specialization(&self) -> Vec<(u32, u32)> {
        vec![
            (SPEC_WORKGROUP_SIZE, self.workgroup_size),
            (SPEC_HAS_SPECULAR, self.has_specular as u32),
            (SPEC_HAS_AREA_LIGHTS, self.has_area_lights as u32),
            (SPEC_HAS_POINT_LIGHTS, self.has_point_lights as u32),
            (
                SPEC_DIRECT_PHOTONS,
                (self.direct == DirectLighting::Photons) as u32,
            ),
        ]
    }

    /// One line per decision, for `sppm info`.
    pub fn describe(&self) -> Vec<String> {
        let on = |b: bool| if b { "compiled in" } else { "left out" };
        vec![
            format!("specular (mirror/glass) code: {}", on(self.has_specular)),
            format!("area-light sampling: {}", on(self.has_area_lights)),
            format!("point-light sampling: {}", on(self.has_point_lights)),
            format!(
                "direct light: {}",
                match self.direct {
                    DirectLighting::NextEvent =>
                        "next-event estimation with MIS at the visible point, photons at depth >= 1",
                    DirectLighting::Photons => "photons only (all depths)",
                }
            ),
            format!("workgroup size: {}", self.workgroup_size),
        ]
    }
}
