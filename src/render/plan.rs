//! What a scene needs (DESIGN.md §4): the features found at load decide the shader variants
//! (specialization constants), the passes that run and which buffers exist. `sppm info` prints
//! this plan.

use crate::interface::*;
use crate::scene::{AlphaMode, MaterialKind, Scene, ThinLens};
use crate::stats::Kernel;

use super::light_probe::{probe_lights, LightProbe};
use super::{DirectLighting, Mode, RenderSettings};

/// interface.glsl, read for the names of the specialization constants.
const INTERFACE_GLSL: &str = include_str!("../../shaders/lib/interface.glsl");

/// Every `#define SPEC_<NAME> <id>` of interface.glsl as (`SPEC_<NAME>`, id), in file order:
/// read from the header itself, so a constant added there is listed (and, if it is a
/// `SPEC_HAS_*` feature switch, forced on by `all_features`) without further code.
pub fn spec_constant_names() -> Vec<(&'static str, u32)> {
    INTERFACE_GLSL
        .lines()
        .filter_map(|line| {
            let code = line
                .trim_start()
                .strip_prefix("#define")?
                .split("//")
                .next()?;
            let mut parts = code.split_whitespace();
            let name = parts.next().filter(|n| n.starts_with("SPEC_"))?;
            let id = parts.next()?.trim_end_matches('u').parse().ok()?;
            Some((name, id))
        })
        .collect()
}

/// The ids of the `SPEC_HAS_*` feature switches (scene features whose code can be left out).
pub fn feature_spec_ids() -> Vec<u32> {
    spec_constant_names()
        .into_iter()
        .filter(|(name, _)| name.starts_with("SPEC_HAS_"))
        .map(|(_, id)| id)
        .collect()
}

#[derive(Clone, Debug)]
pub struct RenderPlan {
    pub has_specular: bool,
    /// glTF reference BRDF or rough dielectric used.
    pub has_glossy: bool,
    /// Some used material samples a texture: UVs and the atlas are uploaded.
    pub has_textures: bool,
    /// Some triangle's NORMAL differs from its geometric normal ([`Scene::has_shading_normals`]):
    /// shading normals are interpolated, and their buffer uploaded.
    pub has_shading_normals: bool,
    /// Some used material is alphaMode MASK or BLEND: every ray tests alpha.
    pub has_alpha: bool,
    /// Some triangle has COLOR_0: it multiplies the base colour (and alpha).
    pub has_vertex_colors: bool,
    /// Some used material has a normal map ([`Scene::has_normal_maps`]; textures and shading
    /// normals are then on too): its tangents are uploaded.
    pub has_normal_maps: bool,
    /// Some used dielectric absorbs inside (KHR_materials_volume, [`Scene::has_volume`]).
    pub has_volume: bool,
    pub has_area_lights: bool,
    pub has_point_lights: bool,
    pub has_spot_lights: bool,
    pub has_directional_lights: bool,
    pub has_environment: bool,
    /// The environment is an importance-sampled map (not a constant colour).
    pub has_environment_map: bool,
    /// NextEvent or Photons (Auto resolved by the light probe).
    pub direct: DirectLighting,
    /// The light probe's finding when `--direct auto` asked for it.
    pub light_probe: Option<LightProbe>,
    pub workgroup_size: u32,
    pub kernel: Kernel,
    /// Error-estimation statistics kept (their buffers are allocated only then).
    pub error_estimate: bool,
    /// camera: thin lens of the camera (lens sampling compiled in only then).
    pub lens: Option<ThinLens>,
    /// camera: the shutter [t0, t1] and the names of the animated nodes, when the scene moves
    /// (re-posed on the host every iteration, one iteration per submission).
    pub motion: Option<([f32; 2], Vec<String>)>,
    /// camera: animated nodes left at their static transform (no shutter in the scene, or
    /// morph weights and skeletons, which are never played).
    pub unused_animated_nodes: usize,
    pub mode: Mode,
    /// K hit points per pixel (1 unless PPM).
    pub hit_points_per_pixel: u32,
    /// What needs new camera paths every iteration (`distribution_effects`).
    pub distribution_effects: Vec<&'static str>,
    /// Every `SPEC_HAS_*` switch forced on (`sppm bench --all-features`).
    pub all_features: bool,
    /// Photon-grid levels: 1, or more for one per two float exponents of the radii.
    pub grid_levels: u32,
    /// Devices the render runs on: with several, each hit point's pass sums are exchanged
    /// (device_split.rs).
    pub devices: u32,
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
        let (direct, light_probe) = match settings.direct {
            DirectLighting::Auto => {
                let probe = probe_lights(scene);
                let direct = match probe.some_light_reaches_nee_surfaces() {
                    true => DirectLighting::NextEvent,
                    false => DirectLighting::Photons,
                };
                (direct, Some(probe))
            }
            chosen => (chosen, None),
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
            has_shading_normals: scene.has_shading_normals(),
            has_alpha: used_materials().any(|m| m.alpha_mode != AlphaMode::Opaque),
            has_vertex_colors: scene
                .triangles
                .iter()
                .any(|t| t.attributes.colors.is_some()),
            has_normal_maps: scene.has_normal_maps(),
            has_volume: scene.has_volume(),
            has_area_lights: used_materials().any(|m| m.is_emissive()),
            has_point_lights: !scene.point_lights.is_empty(),
            has_spot_lights: !scene.spot_lights.is_empty(),
            has_directional_lights: !scene.directional_lights.is_empty(),
            has_environment: scene.environment.is_some(),
            has_environment_map: scene.environment.as_ref().is_some_and(|e| e.map.is_some()),
            direct,
            light_probe,
            workgroup_size: settings.workgroup_size,
            kernel: settings.kernel,
            error_estimate: settings.error_estimate,
            lens: scene.camera.lens,
            motion: scene.motion.as_ref().map(|m| {
                let names = m.animated_nodes().map(|n| n.name.clone()).collect();
                (m.shutter, names)
            }),
            unused_animated_nodes: scene.stats.unused_animated_nodes,
            mode: settings.mode,
            hit_points_per_pixel: settings.hit_points_per_pixel(),
            distribution_effects: distribution_effects(scene),
            all_features: settings.all_features,
            grid_levels: settings.grid_levels,
            devices: settings.devices,
        }
    }

    /// Specialization constants shared by every pass (the scan overrides the workgroup size).
    pub fn specialization(&self) -> Vec<(u32, u32)> {
        let kernel = match self.kernel {
            Kernel::Box => KERNEL_BOX,
            Kernel::Biweight => KERNEL_BIWEIGHT,
        };
        let environment = match (self.has_environment, self.has_environment_map) {
            (false, _) => ENVIRONMENT_NONE,
            (true, false) => ENVIRONMENT_CONSTANT,
            (true, true) => ENVIRONMENT_MAP,
        };
        let direct_photons = self.direct == DirectLighting::Photons;
        // In id order, as interface.glsl lists them.
        let mut spec = vec![
            (SPEC_WORKGROUP_SIZE, self.workgroup_size),
            (SPEC_DIRECT_PHOTONS, direct_photons as u32),
            (SPEC_KERNEL, kernel),
            (SPEC_ERROR_ESTIMATE, self.error_estimate as u32),
            (SPEC_FIXED_HIT_POINTS, (self.mode == Mode::Ppm) as u32),
            (SPEC_GRID_LEVELS, self.grid_levels),
            (SPEC_HAS_AREA_LIGHTS, self.has_area_lights as u32),
            (SPEC_HAS_POINT_LIGHTS, self.has_point_lights as u32),
            (SPEC_HAS_SPOT_LIGHTS, self.has_spot_lights as u32),
            (
                SPEC_HAS_DIRECTIONAL_LIGHTS,
                self.has_directional_lights as u32,
            ),
            (SPEC_ENVIRONMENT, environment),
            (SPEC_HAS_LENS, self.lens.is_some() as u32),
            (SPEC_HAS_SPECULAR, self.has_specular as u32),
            (SPEC_HAS_GLOSSY, self.has_glossy as u32),
            (SPEC_HAS_TEXTURES, self.has_textures as u32),
            (SPEC_HAS_VOLUME, self.has_volume as u32),
            (SPEC_HAS_SHADING_NORMALS, self.has_shading_normals as u32),
            (SPEC_HAS_NORMAL_MAPS, self.has_normal_maps as u32),
            (SPEC_HAS_ALPHA, self.has_alpha as u32),
            (SPEC_HAS_VERTEX_COLORS, self.has_vertex_colors as u32),
        ];
        if self.all_features {
            let features = feature_spec_ids();
            for (id, value) in &mut spec {
                if features.contains(id) {
                    *value = 1;
                }
            }
        }
        spec
    }

    /// Whether the shaders interpolate shading normals (the scene has some, or `--all-features`
    /// forces every switch on): then the scene data carries them (`SceneData::build`).
    pub fn shading_normals_compiled_in(&self) -> bool {
        self.has_shading_normals || self.all_features
    }

    /// The passes that run and how often, for `sppm info` (src/render/passes.rs).
    pub fn passes(&self) -> Vec<(&'static str, String)> {
        super::passes::PASSES
            .iter()
            .filter_map(|pass| Some((pass.name, (pass.schedule)(self)?)))
            .collect()
    }

    /// One line per decision, for `sppm info`.
    pub fn describe(&self) -> Vec<String> {
        let mut lines = vec![
            format!("mode: {}", self.mode_line()),
            format!("distribution effects: {}", self.effects_line()),
            format!("camera: {}", self.lens_line()),
            format!("camera: {}", self.motion_line()),
        ];
        lines.extend(self.switch_lines());
        lines.extend([
            format!("direct light: {}", self.direct_line()),
            format!("density kernel: {:?}", self.kernel),
            format!("error estimation: {}", self.error_line()),
            format!("workgroup size: {}", self.workgroup_size),
        ]);
        if self.all_features {
            lines.push("all features forced on (benchmark)".to_string());
        }
        lines.push("shader variants (specialization constants):".to_string());
        let names = spec_constant_names();
        for (id, value) in self.specialization() {
            let name = names
                .iter()
                .find(|(_, i)| *i == id)
                .map_or("?", |(n, _)| *n);
            lines.push(format!("  {name} ({id}) = {value}"));
        }
        lines
    }

    /// The code each feature switch compiles in or leaves out.
    fn switch_lines(&self) -> Vec<String> {
        let on = |b: bool| if b { "compiled in" } else { "left out" };
        vec![
            format!("specular (mirror/glass) code: {}", on(self.has_specular)),
            format!(
                "glossy (glTF BRDF, rough glass) code: {}",
                on(self.has_glossy)
            ),
            format!("texture sampling: {}", on(self.has_textures)),
            format!(
                "alpha test (MASK cut-outs, BLEND stochastic transparency) on every ray: {}",
                on(self.has_alpha)
            ),
            format!("vertex colours (COLOR_0): {}", on(self.has_vertex_colors)),
            format!(
                "shading normals (interpolated NORMAL, adjoint-corrected photons): {}",
                on(self.has_shading_normals)
            ),
            format!("normal maps: {}", on(self.has_normal_maps)),
            format!(
                "volume absorption (KHR_materials_volume): {}",
                on(self.has_volume)
            ),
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
        ]
    }

    /// How direct light is estimated, and why (the light probe under `--direct auto`).
    fn direct_line(&self) -> String {
        let mut direct = match self.direct {
            DirectLighting::NextEvent | DirectLighting::Auto => {
                "next-event estimation with MIS at the visible point, photons at depth >= 1"
            }
            DirectLighting::Photons => "photons only (all depths)",
        }
        .to_string();
        match self.light_probe {
            Some(probe) if probe.some_light_reaches_nee_surfaces() => direct.push_str(&format!(
                " (auto: {} probe ray(s) traced from {} light(s) until one reached a diffuse or \
             glossy surface)",
                probe.rays_traced, probe.lights
            )),
            Some(probe) => direct.push_str(&format!(
                " (auto: none of {} probe rays from {} light(s) reached a diffuse or glossy \
             surface before glass, a mirror or the sky: NEE left out)",
                probe.rays_traced, probe.lights
            )),
            None => {}
        }
        direct
    }

    /// Whether the error-estimation statistics are kept.
    fn error_line(&self) -> String {
        let error = if self.error_estimate {
            "on (Laplacian and per-pass variance kept)"
        } else {
            "off"
        };
        error.to_string()
    }

    /// The camera model.
    fn lens_line(&self) -> String {
        let lens = match self.lens {
            Some(l) => format!(
                "thin lens, aperture radius {} m, focus distance {} m: lens sampling compiled in",
                l.aperture_radius, l.focus_distance
            ),
            None => "pinhole: lens sampling left out".into(),
        };
        lens
    }

    /// Motion blur, and the animation left unplayed.
    fn motion_line(&self) -> String {
        let motion = match (&self.motion, self.unused_animated_nodes) {
            (Some(([t0, t1], names)), unused) => format!(
                "motion blur over the shutter [{t0}, {t1}] s, {} animated node(s) ({}): \
             scene re-posed and BVH rebuilt every iteration, one iteration per submission{}",
                names.len(),
                names.join(", "),
                if unused > 0 {
                    format!(
                        "; {unused} animated node(s) not played (morph weights, skeletons: \
                     meshes keep their default weights and node pose)"
                    )
                } else {
                    String::new()
                }
            ),
            (None, 0) => "no motion".into(),
            (None, n) => format!(
                "no motion: {n} animated node(s) left at their static transform (the scene has \
             no extras.shutter; morph weights and skeletons are never played)"
            ),
        };
        motion
    }

    /// The mode and its unit of statistics.
    fn mode_line(&self) -> String {
        let mode = match self.mode {
            Mode::Sppm => {
                "sppm (stochastic progressive photon mapping, statistics per pixel)".to_string()
            }
            Mode::Ppm => format!(
                "ppm (progressive photon mapping, {} fixed hit points per pixel)",
                self.hit_points_per_pixel
            ),
            Mode::Pm => "pm (photon mapping, alpha = 1: the radius never shrinks)".to_string(),
        };
        mode
    }

    /// What needs new camera paths every iteration, against the mode.
    fn effects_line(&self) -> String {
        let effects = match (self.distribution_effects.is_empty(), self.mode) {
            (true, Mode::Ppm) => "none: fixed hit points suffice".to_string(),
            (true, _) => "none: fixed hit points would suffice (`--mode auto` picks ppm)".into(),
            (false, Mode::Ppm) => format!(
                "{}: the {} fixed hit points per pixel sample them that many times only \
             (`--mode sppm` re-traces camera paths every iteration)",
                self.distribution_effects.join(", "),
                self.hit_points_per_pixel
            ),
            (false, _) => format!(
                "{}: new camera paths every iteration (`--mode auto` picks sppm)",
                self.distribution_effects.join(", ")
            ),
        };
        effects
    }
}

/// What in the scene needs a new camera path every iteration (SPPM's reason to exist,
/// Hachisuka & Jensen 2009 §1): a thin lens, motion, glossy surfaces (glTF BRDF, rough glass),
/// and glass, where each crossing chooses reflection or refraction by Fresnel. With none, PPM's
/// fixed hit points (Hachisuka et al. 2008) converge to the same radiance at each of them, and
/// `--mode auto` picks PPM: the camera pass runs once and the hash grid is rebuilt only in
/// iterations 0, 1, 2, 4, 8, ... (antialiasing then comes from the K hit points per pixel).
pub fn distribution_effects(scene: &Scene) -> Vec<&'static str> {
    let mut used = vec![false; scene.materials.len()];
    for t in &scene.triangles {
        if let Some(u) = used.get_mut(t.material as usize) {
            *u = true;
        }
    }
    let uses = |f: fn(&MaterialKind) -> bool| {
        scene
            .materials
            .iter()
            .zip(&used)
            .any(|(m, u)| *u && f(&m.kind))
    };
    let mut effects = Vec::new();
    if scene.camera.lens.is_some() {
        effects.push("thin lens");
    }
    if scene.motion.is_some() {
        effects.push("motion blur");
    }
    if uses(|k| {
        matches!(
            k,
            MaterialKind::MetallicRoughness { .. } | MaterialKind::RoughDielectric { .. }
        )
    }) {
        effects.push("glossy surfaces");
    }
    if uses(|k| matches!(k, MaterialKind::Dielectric { .. })) {
        effects.push("glass (Fresnel choice per crossing)");
    }
    effects
}

/// The features the scene uses, for `sppm info` (DESIGN.md §4): material kinds, light kinds,
/// camera effects, textures, motion.
pub fn scene_features(scene: &Scene) -> Vec<String> {
    let mut used = vec![0usize; scene.materials.len()];
    for t in &scene.triangles {
        if let Some(u) = used.get_mut(t.material as usize) {
            *u += 1;
        }
    }
    let materials = material_kinds(scene, &used);
    let lights = light_kinds(scene);
    let camera_effects = match scene.camera.lens {
        Some(lens) => format!(
            "thin lens (aperture radius {} m, focus distance {} m)",
            lens.aperture_radius, lens.focus_distance
        ),
        None => "none (pinhole)".to_string(),
    };
    let textured = used
        .iter()
        .zip(&scene.materials)
        .filter(|(&count, m)| count > 0 && m.textures.any())
        .count();
    let textures = match textured {
        0 => "none".to_string(),
        n => format!(
            "{} image(s), sampled by {n} material(s)",
            scene.textures.len()
        ),
    };
    let motion = match &scene.motion {
        Some(m) => format!(
            "shutter {:?} s, {} animated node(s)",
            m.shutter,
            m.animated_nodes().count()
        ),
        None => "none (static scene)".to_string(),
    };
    let normals = shading_normals(scene);
    let normal_mapped = scene
        .triangles
        .iter()
        .filter(|t| t.tangents.is_some())
        .count();
    let absorbing = used
        .iter()
        .zip(&scene.materials)
        .filter(|(&count, m)| count > 0 && m.has_volume())
        .count();
    vec![
        format!("material kinds in use: {materials}"),
        format!("light kinds: {lights}"),
        format!("camera effects: {camera_effects}"),
        format!("textures: {textures}"),
        format!("shading normals: {normals}"),
        match normal_mapped {
            0 => "normal maps: none".to_string(),
            n => format!("normal maps: on {n} triangle(s) (TANGENT or MikkTSpace)"),
        },
        match absorbing {
            0 => "volume absorption: none".to_string(),
            n => format!("volume absorption: {n} dielectric material(s) (KHR_materials_volume)"),
        },
        format!("motion: {motion}"),
    ]
}

/// Each material kind in use and how many materials of it, e.g. "lambert x3".
fn material_kinds(scene: &Scene, used: &[usize]) -> String {
    let mut kinds: Vec<(&str, usize)> = Vec::new();
    for (m, &count) in scene.materials.iter().zip(used) {
        if count == 0 {
            continue;
        }
        let kind = match m.kind {
            MaterialKind::Lambert => "lambert",
            MaterialKind::Mirror => "mirror",
            MaterialKind::Dielectric { .. } => "dielectric",
            MaterialKind::MetallicRoughness { .. } => "glTF BRDF (GGX)",
            MaterialKind::RoughDielectric { .. } => "rough dielectric",
        };
        match kinds.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => kinds.push((kind, 1)),
        }
    }
    kinds
        .iter()
        .map(|(k, n)| format!("{k} x{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Each light kind and its count.
fn light_kinds(scene: &Scene) -> String {
    let mut lights = Vec::new();
    let emissive = scene.emissive_triangle_count();
    if emissive > 0 {
        lights.push(format!("area (emissive triangles) x{emissive}"));
    }
    if !scene.point_lights.is_empty() {
        lights.push(format!("point x{}", scene.point_lights.len()));
    }
    if !scene.spot_lights.is_empty() {
        lights.push(format!("spot x{}", scene.spot_lights.len()));
    }
    if !scene.directional_lights.is_empty() {
        lights.push(format!("directional x{}", scene.directional_lights.len()));
    }
    match &scene.environment {
        Some(env) if env.map.is_some() => lights.push("environment (map)".to_string()),
        Some(_) => lights.push("environment (constant)".to_string()),
        None => {}
    }
    lights.join(", ")
}

/// Which triangles have NORMAL and whether it differs from the geometric normal.
fn shading_normals(scene: &Scene) -> String {
    let with_normal = scene
        .triangles
        .iter()
        .filter(|t| t.normals.is_some())
        .count();
    let smooth = scene
        .triangles
        .iter()
        .filter(|t| t.has_shading_normals())
        .count();
    match (with_normal, smooth) {
        (0, _) => "none (no NORMAL: geometric normals)".to_string(),
        (n, 0) => format!(
            "NORMAL on {n} of {} triangles, all within {} rad of the geometric normal: geometric normals",
            scene.triangles.len(),
            crate::scene::SHADING_NORMAL_TOLERANCE
        ),
        (n, k) => format!(
            "NORMAL on {n} of {} triangles, {k} of them differing from the geometric normal: interpolated",
            scene.triangles.len()
        ),
    }
}
