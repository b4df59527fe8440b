//! What a scene needs (DESIGN.md §4): the features found at load decide the shader variants
//! (specialization constants) and which buffers exist. `sppm info` prints this plan.

use crate::interface::*;
use crate::scene::{MaterialKind, Scene, ThinLens};
use crate::stats::Kernel;

use super::{DirectLighting, RenderSettings};

#[derive(Clone, Debug)]
pub struct RenderPlan {
    pub has_specular: bool,
    pub has_area_lights: bool,
    pub has_point_lights: bool,
    pub has_spot_lights: bool,
    pub has_directional_lights: bool,
    pub has_environment: bool,
    /// The environment is an importance-sampled map (not a constant colour).
    pub has_environment_map: bool,
    pub direct: DirectLighting,
    pub workgroup_size: u32,
    pub kernel: Kernel,
    /// Error-estimation statistics kept (their buffers are allocated only then).
    pub error_estimate: bool,
    /// camera: thin lens of the camera (lens sampling compiled in only then).
    pub lens: Option<ThinLens>,
    /// camera: the shutter [t0, t1] and the names of the animated nodes, when the scene moves
    /// (re-posed on the host every iteration, one iteration per submission).
    pub motion: Option<([f32; 2], Vec<String>)>,
    /// camera: animated nodes left at their static transform (no shutter in the scene).
    pub unused_animated_nodes: usize,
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
            has_specular: used_materials().any(|m| m.kind != MaterialKind::Lambert),
            has_area_lights: used_materials().any(|m| m.is_emissive()),
            has_point_lights: !scene.point_lights.is_empty(),
            has_spot_lights: !scene.spot_lights.is_empty(),
            has_directional_lights: !scene.directional_lights.is_empty(),
            has_environment: scene.environment.is_some(),
            has_environment_map: scene.environment.as_ref().is_some_and(|e| e.map.is_some()),
            direct: settings.direct,
            workgroup_size: settings.workgroup_size,
            kernel: settings.kernel,
            error_estimate: settings.error_estimate,
            lens: scene.camera.lens,
            motion: scene.motion.as_ref().map(|m| {
                let names = m.animated_nodes().map(|n| n.name.clone()).collect();
                (m.shutter, names)
            }),
            unused_animated_nodes: scene.stats.unused_animated_nodes,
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
            (SPEC_HAS_SPOT_LIGHTS, self.has_spot_lights as u32),
            (
                SPEC_HAS_DIRECTIONAL_LIGHTS,
                self.has_directional_lights as u32,
            ),
            (
                SPEC_ENVIRONMENT,
                match (self.has_environment, self.has_environment_map) {
                    (false, _) => ENVIRONMENT_NONE,
                    (true, false) => ENVIRONMENT_CONSTANT,
                    (true, true) => ENVIRONMENT_MAP,
                },
            ),
            (SPEC_HAS_LENS, self.lens.is_some() as u32),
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
        let lens = match self.lens {
            Some(l) => format!(
                "thin lens, aperture radius {} m, focus distance {} m: lens sampling compiled in",
                l.aperture_radius, l.focus_distance
            ),
            None => "pinhole: lens sampling left out".into(),
        };
        let motion = match (&self.motion, self.unused_animated_nodes) {
            (Some(([t0, t1], names)), _) => format!(
                "motion blur over the shutter [{t0}, {t1}] s, {} animated node(s) ({}): \
                 scene re-posed and BVH rebuilt every iteration, one iteration per submission",
                names.len(),
                names.join(", ")
            ),
            (None, 0) => "no motion".into(),
            (None, n) => format!(
                "no motion: {n} animated node(s) left at their static transform (the scene has \
                 no extras.shutter)"
            ),
        };
        vec![
            format!("camera: {lens}"),
            format!("camera: {motion}"),
            format!("specular (mirror/glass) code: {}", on(self.has_specular)),
            format!("area-light sampling: {}", on(self.has_area_lights)),
            format!("point-light sampling: {}", on(self.has_point_lights)),
            format!("spot-light sampling: {}", on(self.has_spot_lights)),
            format!(
                "directional-light sampling: {}",
                on(self.has_directional_lights)
            ),
            format!(
                "environment (escaped rays, sampling, photons): {}",
                match (self.has_environment, self.has_environment_map) {
                    (false, _) => "left out",
                    (true, false) => "compiled in (constant)",
                    (true, true) => "compiled in (map, importance sampled)",
                }
            ),
            format!("direct light: {direct}"),
            format!("density kernel: {:?}", self.kernel),
            format!("error estimation: {error}"),
            format!("workgroup size: {}", self.workgroup_size),
        ]
    }
}
