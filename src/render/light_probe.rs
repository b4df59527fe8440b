//! Can next-event estimation reach any light? (DESIGN.md §4: no NEE where no light can be
//! sampled directly.)
//!
//! NEE's shadow rays treat every triangle as an occluder, glass and mirrors included, so a light
//! whose every emitted ray first meets a specular surface (a bulb inside a glass lantern, a lamp
//! behind a window) contributes nothing through NEE: each of its shadow rays is wasted and all
//! of its light arrives through photons anyway. The probe traces two kinds of rays on the CPU,
//! alternately, for every light in turn, and reports whether any of them finds a surface where
//! a camera path does NEE (Lambert or the glTF BRDF) lit directly by a light:
//! - from the light, as it emits (from the front of emissive triangles, within the cone of a
//!   spot, toward the triangles' bounding sphere from outside it, from the bounding disc for the
//!   sun and the environment): does the first hit receive NEE?
//! - from a point of a receiving triangle (by area), NEE's own shadow ray to a point of the light:
//!   is it unoccluded? This one finds a far or grazing lamp whose rays mostly pass the scene.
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
pub enum ProbeLight {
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
    let lights = probe_lights_of(scene);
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
    let (center, radius) = triangle_sphere(scene);
    let (receiver_cdf, receiver_area) = receivers_by_area(scene, &receives_nee);
    let total = (PROBE_RAYS_PER_LIGHT * lights.len()).min(PROBE_RAYS_MAX);
    let mut rng = SplitMix64(0x9e37_79b9_7f4a_7c15);
    for ray_index in 0..total {
        let light = &lights[(ray_index / 2) % lights.len()];
        let u = [rng.unit(), rng.unit(), rng.unit(), rng.unit()];
        let reached = if ray_index % 2 == 0 {
            // From the light: does its first hit receive NEE?
            let Some((origin, dir)) = emit(light, u, center, radius) else {
                continue;
            };
            // Emitter origins are already off their triangle (`emit`); others lie on no surface.
            let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, f32::INFINITY);
            let mut hit = RayHit::none();
            probe.rays_traced += 1;
            let found = bvh2.ray_traverse(ray, &mut hit, |ray, id| {
                tris[bvh2.primitive_indices[id] as usize].intersect(ray)
            });
            found && receives_nee(bvh2.primitive_indices[hit.primitive_id as usize] as usize)
        } else {
            // From a receiving surface: is NEE's shadow ray to the light unoccluded? (This finds
            // a far or grazing lamp whose rays toward the scene mostly pass beside it.)
            let pick = rng.unit() as f64 * receiver_area;
            let Some(&(_, receiver)) = receiver_cdf
                .get(receiver_cdf.partition_point(|(c, _)| *c < pick))
                .or(receiver_cdf.last())
            else {
                continue;
            };
            let Some((origin, dir, distance)) = shadow_ray(
                &scene.triangles[receiver].positions,
                light,
                u,
                center,
                radius,
            ) else {
                continue;
            };
            let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, distance);
            let mut hit = RayHit::none();
            probe.rays_traced += 1;
            !bvh2.ray_traverse(ray, &mut hit, |ray, id| {
                tris[bvh2.primitive_indices[id] as usize].intersect(ray)
            })
        };
        if reached {
            probe.reaching_ray = Some(ray_index);
            break;
        }
    }
    probe
}

/// Every light of `scene` as the probe emits from it: emissive triangles (in the scene's order,
/// not the GPU's), point, spot and directional lights, the environment.
pub fn probe_lights_of(scene: &Scene) -> Vec<ProbeLight> {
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
    lights
}

/// The sphere around the triangles (the scene's bounds also hold its punctual lights).
fn triangle_sphere(scene: &Scene) -> (Vec3, f32) {
    let (lo, hi) = scene.triangles.iter().flat_map(|t| t.positions).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    (
        0.5 * (lo + hi),
        (0.5 * (hi - lo).length()).max(f32::MIN_POSITIVE),
    )
}

/// The triangles that receive NEE as a CDF by area (running area, triangle), and their area:
/// the shadow rays drawn from the surfaces' side start on them.
fn receivers_by_area(
    scene: &Scene,
    receives_nee: &dyn Fn(usize) -> bool,
) -> (Vec<(f64, usize)>, f64) {
    let mut receiver_cdf = Vec::new();
    let mut receiver_area = 0.0f64;
    for (i, t) in scene.triangles.iter().enumerate() {
        if receives_nee(i) && t.area() > 0.0 {
            receiver_area += t.area() as f64;
            receiver_cdf.push((receiver_area, i));
        }
    }
    (receiver_cdf, receiver_area)
}

/// A ray leaving `light`, from four uniform numbers, toward the sphere (`center`, `radius`)
/// around the triangles where the light is outside it (a far lamp would otherwise miss a small
/// scene with every ray); None for a degenerate emitter or a direction the light does not emit.
/// Otherwise it is lib/photon_emission.glsl's photon for `u` = (u_pos, u_dir): the same origin
/// and, for point, spot, sun and constant sky, the same direction (an emissive triangle's is
/// uniform over its front hemisphere, the shader's cosine-distributed; a sky map's uniform over
/// the sphere, the shader's by the map); tests/host_shader_agreement_device.rs holds the two
/// together.
pub fn emit(light: &ProbeLight, u: [f32; 4], center: Vec3, radius: f32) -> Option<(Vec3, Vec3)> {
    let toward_scene = |origin: Vec3, u: [f32; 2]| {
        let to_center = center - origin;
        let distance = to_center.length();
        (distance > radius * 1.001).then(|| {
            let sin_max = radius / distance;
            let cos_max = (1.0 - sin_max * sin_max).max(0.0).sqrt();
            uniform_cone(to_center / distance, cos_max, u)
        })
    };
    match *light {
        ProbeLight::Triangle([p0, p1, p2]) => {
            let n = (p1 - p0).cross(p2 - p0).try_normalize()?;
            // A uniform point and a direction in front of the triangle.
            let p = triangle_point(&[p0, p1, p2], [u[0], u[1]]);
            let d = match toward_scene(p, [u[2], u[3]]) {
                Some(d) => d,
                None => uniform_cone(n, 0.0, [u[2], u[3]]),
            };
            if d.dot(n) <= 0.0 {
                return None;
            }
            Some((p + n * ray_epsilon(&[p0, p1, p2]), d))
        }
        ProbeLight::Point(p) => Some((
            p,
            toward_scene(p, [u[2], u[3]])
                .unwrap_or_else(|| uniform_cone(Vec3::Z, -1.0, [u[2], u[3]])),
        )),
        ProbeLight::Spot(p, axis, cos_outer) => {
            let d = toward_scene(p, [u[2], u[3]])
                .unwrap_or_else(|| uniform_cone(axis, cos_outer, [u[2], u[3]]));
            (d.dot(axis) >= cos_outer).then_some((p, d))
        }
        ProbeLight::Directional(d) => Some((disc_origin(d, center, radius, [u[0], u[1]]), d)),
        ProbeLight::Environment => {
            // Travelling away from the sky direction w.
            let d = -uniform_cone(Vec3::Z, -1.0, [u[2], u[3]]);
            Some((disc_origin(d, center, radius, [u[0], u[1]]), d))
        }
    }
}

/// NEE's shadow ray from a uniform point of the receiving triangle `corners` to a point of
/// `light` (origin off the surface toward the light, direction, length short of the light);
/// None where the light does not shine on that point.
fn shadow_ray(
    corners: &[Vec3; 3],
    light: &ProbeLight,
    u: [f32; 4],
    center: Vec3,
    radius: f32,
) -> Option<(Vec3, Vec3, f32)> {
    let [p0, p1, p2] = *corners;
    let x = triangle_point(corners, [u[0], u[1]]);
    let n = (p1 - p0).cross(p2 - p0).try_normalize()?;
    let (to_light, distance) = match *light {
        ProbeLight::Triangle(emitter) => {
            let y = triangle_point(&emitter, [u[2], u[3]]);
            let [q0, q1, q2] = emitter;
            let light_normal = (q1 - q0).cross(q2 - q0);
            // One-sided emission: x must lie in front of the emitter.
            if light_normal.dot(x - y) <= 0.0 {
                return None;
            }
            (y - x, (y - x).length())
        }
        ProbeLight::Point(p) => (p - x, (p - x).length()),
        ProbeLight::Spot(p, axis, cos_outer) => {
            if (x - p).normalize_or_zero().dot(axis) < cos_outer {
                return None;
            }
            (p - x, (p - x).length())
        }
        ProbeLight::Directional(d) => (-d, 4.0 * radius + (x - center).length()),
        // Any direction: the receiver's side facing it is chosen below.
        ProbeLight::Environment => (
            uniform_cone(Vec3::Z, -1.0, [u[2], u[3]]),
            4.0 * radius + (x - center).length(),
        ),
    };
    let dir = to_light.try_normalize()?;
    // Two-sided receivers: leave from the side that faces the light.
    let side = if n.dot(dir) >= 0.0 { n } else { -n };
    let origin = x + side * ray_epsilon(corners);
    Some((origin, dir, distance * (1.0 - 1e-5)))
}

/// A uniform point of the triangle `corners` (square-root map, Osada et al. 2002), the one
/// sampling.glsl's `sample_triangle_barycentrics` and lights.glsl's `sample_triangle_light` take
/// for the same `u`: barycentrics (1 - sqrt(u0), u1 sqrt(u0)) of p1 and p2.
fn triangle_point(corners: &[Vec3; 3], u: [f32; 2]) -> Vec3 {
    let [p0, p1, p2] = *corners;
    let s = u[0].sqrt();
    p0 + (p1 - p0) * (1.0 - s) + (p2 - p0) * (u[1] * s)
}

/// trace.glsl's `ray_epsilon` at a point of the triangle with `corners`: 64 ulps of its largest
/// vertex coordinate magnitude (tests/host_shader_agreement_device.rs holds the two together).
pub fn ray_epsilon(corners: &[Vec3; 3]) -> f32 {
    let [p0, p1, p2] = *corners;
    RAY_EPSILON * p0.abs().max(p1.abs()).max(p2.abs()).max_element()
}

/// Uniform direction within the cone of half-angle acos(cos_max) about `axis` (cos_max = -1:
/// the whole sphere): light_sampling.glsl's `sample_spot_cone` turned by `to_world_frame`.
fn uniform_cone(axis: Vec3, cos_max: f32, u: [f32; 2]) -> Vec3 {
    let cos_theta = 1.0 - u[0] * (1.0 - cos_max);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = make_basis(axis);
    (t * (sin_theta * phi.cos()) + b * (sin_theta * phi.sin()) + axis * cos_theta).normalize()
}

/// A point of the disc of the bounding sphere facing rays of direction `d`, outside the sphere
/// (light_sampling.glsl's `sample_bounding_disc`).
fn disc_origin(d: Vec3, center: Vec3, radius: f32, u: [f32; 2]) -> Vec3 {
    let (t, b) = make_basis(d);
    let r = radius * u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    center - d * (1.01 * radius) + t * (r * phi.cos()) + b * (r * phi.sin())
}

/// Orthonormal basis around unit `n` (Duff et al. 2017), sampling.glsl's `make_basis`: glam's
/// `any_orthonormal_pair` is the same but for n.z = -0.0, which it takes as negative (a sky
/// photon's direction along the horizon is one).
fn make_basis(n: Vec3) -> (Vec3, Vec3) {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let c = n.x * n.y * a;
    (
        Vec3::new(1.0 + s * n.x * n.x * a, s * c, -s * n.x),
        Vec3::new(c, s + n.y * n.y * a, -n.y),
    )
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
