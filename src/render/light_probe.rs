//! Can next-event estimation reach any light? (DESIGN.md §4: no NEE where no light can be
//! sampled directly.)
//!
//! NEE's shadow rays treat every triangle as an occluder, glass and mirrors included, so a light
//! whose every emitted ray first meets a specular surface (a bulb inside a glass lantern, a lamp
//! behind a window) contributes nothing through NEE: each of its shadow rays is wasted and all
//! of its light arrives through photons anyway. The probe traces rays from every light on the
//! CPU, drawn from the light's own emission (cosine-weighted from the front of emissive
//! triangles, over the sphere or the cone of punctual lights, from the scene's bounding disc for
//! the sun and the environment), and reports whether any of them first hits a surface where a
//! camera path does NEE (Lambert or the glTF BRDF).
//!
//! Either answer renders the same image in expectation: with no reaching ray the plan lets
//! photons carry direct light too (`--direct photons`), which is consistent for every scene; a
//! light reached only through a gap too small for the probe's rays is then carried by photons,
//! at more noise but without bias.

use std::f32::consts::PI;

use glam::{Vec3, Vec3A};
use obvhs::ray::{Ray, RayHit};

use crate::scene::{bvh, MaterialKind, Scene};

/// Probe rays per light, and at most in all (a scene of many emissive triangles gets fewer per
/// triangle). The probe stops at the first ray that reaches an NEE surface, so only scenes with
/// no reachable light pay for the whole budget.
const PROBE_RAYS_PER_LIGHT: usize = 256;
const PROBE_RAYS_MAX: usize = 1 << 16;
/// trace.glsl's `ray_epsilon` factor (64 ulps of 1).
const RAY_EPSILON: f32 = 7.629_394_5e-6;

/// What the probe found: `reaching_ray` is the index of the first ray that met an NEE surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightProbe {
    pub lights: usize,
    pub rays_traced: usize,
    pub reaching_ray: Option<usize>,
}

impl LightProbe {
    pub fn some_light_reaches_nee_surfaces(&self) -> bool {
        self.reaching_ray.is_some()
    }
}

/// One emitter as the probe samples it.
enum ProbeLight {
    /// Emissive triangle: its corners; light leaves along (p1 - p0) x (p2 - p0).
    Triangle([Vec3; 3]),
    Point(Vec3),
    /// Position, axis, cos of the outer cone angle.
    Spot(Vec3, Vec3, f32),
    /// Direction of travel.
    Directional(Vec3),
    Environment,
}

pub fn probe_lights(scene: &Scene) -> LightProbe {
    let material_of = |t: &crate::scene::Triangle| scene.materials.get(t.material as usize);
    let mut lights: Vec<ProbeLight> = scene
        .triangles
        .iter()
        .filter(|t| material_of(t).is_some_and(|m| m.is_emissive()))
        .map(|t| ProbeLight::Triangle(t.positions))
        .collect();
    lights.extend(
        scene
            .point_lights
            .iter()
            .map(|l| ProbeLight::Point(l.position)),
    );
    lights.extend(
        scene
            .spot_lights
            .iter()
            .map(|l| ProbeLight::Spot(l.position, l.direction, l.outer_cone_angle.cos())),
    );
    lights.extend(
        scene
            .directional_lights
            .iter()
            .map(|l| ProbeLight::Directional(l.direction)),
    );
    if scene.environment.is_some() {
        lights.push(ProbeLight::Environment);
    }
    let mut probe = LightProbe {
        lights: lights.len(),
        rays_traced: 0,
        reaching_ray: None,
    };
    if lights.is_empty() || scene.triangles.is_empty() {
        return probe;
    }

    let (bvh2, tris) = bvh::build_obvhs(&scene.triangles, bvh::build_params());
    let receives_nee = |triangle: usize| {
        scene
            .triangles
            .get(triangle)
            .and_then(material_of)
            .is_some_and(|m| {
                matches!(
                    m.kind,
                    MaterialKind::Lambert | MaterialKind::MetallicRoughness { .. }
                )
            })
    };
    let (center, radius) = scene.bounding_sphere();
    let radius = radius.max(1e-6);
    let total = (PROBE_RAYS_PER_LIGHT * lights.len()).min(PROBE_RAYS_MAX);
    let mut rng = SplitMix64(0x9e37_79b9_7f4a_7c15);
    for ray_index in 0..total {
        let light = &lights[ray_index % lights.len()];
        let u = [rng.unit(), rng.unit(), rng.unit(), rng.unit()];
        let Some((origin, dir)) = emit(light, u, center, radius) else {
            continue;
        };
        // Emitter origins are already off their triangle (`emit`); the others lie on no surface.
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, f32::INFINITY);
        let mut hit = RayHit::none();
        probe.rays_traced += 1;
        let found = bvh2.ray_traverse(ray, &mut hit, |ray, id| {
            let triangle = bvh2.primitive_indices[id] as usize;
            tris[triangle].intersect(ray)
        });
        if found {
            let triangle = bvh2.primitive_indices[hit.primitive_id as usize] as usize;
            if receives_nee(triangle) {
                probe.reaching_ray = Some(ray_index);
                break;
            }
        }
    }
    probe
}

/// A ray leaving `light`, from four uniform numbers; None for a degenerate emitter.
fn emit(light: &ProbeLight, u: [f32; 4], center: Vec3, radius: f32) -> Option<(Vec3, Vec3)> {
    match *light {
        ProbeLight::Triangle([p0, p1, p2]) => {
            let n = (p1 - p0).cross(p2 - p0).try_normalize()?;
            // Uniform point (Osada et al. 2002), cosine-weighted direction about the front normal.
            let s = u[0].sqrt();
            let p = p0 * (1.0 - s) + p1 * (s * (1.0 - u[1])) + p2 * (s * u[1]);
            let (t, b) = n.any_orthonormal_pair();
            let r = u[2].sqrt();
            let phi = 2.0 * PI * u[3];
            let d = t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u[2]).max(0.0).sqrt();
            // ray_epsilon of trace.glsl: 64 ulps of the triangle's vertex magnitudes.
            let scale = p0.abs().max(p1.abs()).max(p2.abs()).max_element();
            Some((p + n * (RAY_EPSILON * scale), d.try_normalize()?))
        }
        ProbeLight::Point(p) => Some((p, uniform_cone(Vec3::Z, -1.0, [u[0], u[1]]))),
        ProbeLight::Spot(p, axis, cos_outer) => {
            Some((p, uniform_cone(axis, cos_outer, [u[0], u[1]])))
        }
        ProbeLight::Directional(d) => Some((disc_origin(d, center, radius, [u[0], u[1]]), d)),
        ProbeLight::Environment => {
            let d = uniform_cone(Vec3::Z, -1.0, [u[2], u[3]]);
            Some((disc_origin(d, center, radius, [u[0], u[1]]), d))
        }
    }
}

/// Uniform direction within the cone of half-angle acos(cos_max) about `axis` (cos_max = -1:
/// the whole sphere).
fn uniform_cone(axis: Vec3, cos_max: f32, u: [f32; 2]) -> Vec3 {
    let cos_theta = 1.0 - u[0] * (1.0 - cos_max);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = axis.any_orthonormal_pair();
    (t * (sin_theta * phi.cos()) + b * (sin_theta * phi.sin()) + axis * cos_theta).normalize()
}

/// A point of the disc of the bounding sphere facing rays of direction `d`, outside the sphere.
fn disc_origin(d: Vec3, center: Vec3, radius: f32, u: [f32; 2]) -> Vec3 {
    let (t, b) = d.any_orthonormal_pair();
    let r = radius * u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    center - d * (2.0 * radius) + t * (r * phi.cos()) + b * (r * phi.sin())
}

/// SplitMix64 (Steele, Lea & Flood 2014): a fixed seed gives the same probe every load.
struct SplitMix64(u64);

impl SplitMix64 {
    fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // 24 high bits: uniform in [0, 1).
        (z >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}
