//! The lights as the shaders read them (`GpuLight`), with the power of each, the two CDFs that
//! pick them (photons by power, NEE by a defensive mixture), the bound on a photon's flux that
//! follows, and the fixed-point scale of the photon sums that the bound sets
//! (`flux_to_fixed_scale`).
//!
//! Powers: an emissive triangle emits pi A mean(Le), a point light 4 pi mean(I), a spot light
//! mean(I) times its falloff's solid angle, a directional light pi r^2 mean(E) and the
//! environment 4 pi pi r^2 mean(L) (environment.rs), r the scene's bounding radius; photons and
//! NEE pick lights in proportion to power. Each light also has a flux scale: a photon of light i
//! carries at most its peak channel times that over p_select (the fixed-point headroom).
//! tests/host_shader_agreement_device.rs holds the bound, the fixed-point scale and the powers
//! against the flux lib/photon_emission.glsl emits.

use glam::Vec3;

use crate::interface::*;
use crate::render::{RenderError, SceneDataError};
use crate::scene::{MaterialKind, Scene, Triangle};

use super::{mean, scene_error};

/// The lights in index order while they are collected, each with its power and flux scale.
#[derive(Default)]
pub(super) struct Lights {
    lights: Vec<GpuLight>,
    powers: Vec<f64>,
    flux_scales: Vec<f64>,
}

/// The lights with their selection CDFs filled in (`GpuLight::photon_cdf_start` and the rest).
pub(super) struct SelectedLights {
    pub lights: Vec<GpuLight>,
    /// `SceneData::max_photon_flux`.
    pub max_photon_flux: f32,
    /// The sum of the lights' powers.
    pub total_power: f32,
}

impl Lights {
    /// The number of lights so far (the index the next one gets).
    pub fn count(&self) -> u32 {
        self.lights.len() as u32
    }

    /// Adds `light` with its `power` and `flux_scale` (this module's opening comment); returns
    /// its index.
    pub fn push(&mut self, light: GpuLight, power: f64, flux_scale: f64) -> u32 {
        let index = self.count();
        self.lights.push(light);
        self.powers.push(power);
        self.flux_scales.push(flux_scale);
        index
    }

    /// Adds emissive triangle `t`, which emits `le` (its material's emission, or that times an
    /// emissive texture's mean over it); returns its light index.
    pub fn push_triangle(&mut self, t: &Triangle, le: Vec3) -> u32 {
        let pi = std::f64::consts::PI;
        let [p0, p1, p2] = t.positions;
        let (e1, e2) = (p1 - p0, p2 - p0);
        let area = t.area();
        let light = GpuLight {
            kind: LIGHT_TRIANGLE,
            position: [p0.x, p0.y, p0.z, 0.0],
            edge1: [e1.x, e1.y, e1.z, 0.0],
            edge2: [e2.x, e2.y, e2.z, 0.0],
            area,
            emission: [le.x, le.y, le.z, 0.0],
            ..GpuLight::default()
        };
        self.push(light, pi * area as f64 * mean(le) as f64, pi * area as f64)
    }

    /// Adds the scene's point, spot and directional lights, in that order; `sphere_radius`: the
    /// radius of the scene's bounding sphere, whose disc a directional light's photons cross.
    pub fn push_punctual(&mut self, scene: &Scene, sphere_radius: f32) {
        let pi = std::f64::consts::PI;
        let disc_area = pi * sphere_radius as f64 * sphere_radius as f64;
        for light in &scene.point_lights {
            let (p, i) = (light.position, light.intensity);
            let light = GpuLight {
                kind: LIGHT_POINT,
                position: [p.x, p.y, p.z, 0.0],
                emission: [i.x, i.y, i.z, 0.0],
                ..GpuLight::default()
            };
            self.push(light, 4.0 * pi * mean(i) as f64, 4.0 * pi);
        }
        for light in &scene.spot_lights {
            let (p, d, i) = (light.position, light.direction, light.intensity);
            let cos_outer = light.outer_cone_angle.cos();
            let (scale, offset) = light.falloff_scale_offset();
            let power = light.falloff_solid_angle() * mean(i) as f64;
            let light = GpuLight {
                kind: LIGHT_SPOT,
                position: [p.x, p.y, p.z, 0.0],
                direction: [d.x, d.y, d.z, 0.0],
                cos_outer,
                falloff_scale: scale,
                falloff_offset: offset,
                emission: [i.x, i.y, i.z, 0.0],
                ..GpuLight::default()
            };
            // I att / pdf_w with att <= 1 and pdf_w = 1 / (2 pi (1 - cos_outer)).
            self.push(light, power, 2.0 * pi * (1.0 - cos_outer as f64));
        }
        for light in &scene.directional_lights {
            let (d, e) = (light.direction, light.illuminance);
            let light = GpuLight {
                kind: LIGHT_DIRECTIONAL,
                direction: [d.x, d.y, d.z, 0.0],
                emission: [e.x, e.y, e.z, 0.0],
                ..GpuLight::default()
            };
            self.push(light, disc_area * mean(e) as f64, disc_area);
        }
    }

    /// Fills in every light's selection (photon and NEE CDF entries) and bounds the photon flux;
    /// an error when the lights emit no power. `shading_normals`: the render interpolates them,
    /// so the bound leaves their headroom (`with_headroom`).
    pub fn select(
        self,
        scene: &Scene,
        shading_normals: bool,
    ) -> Result<SelectedLights, RenderError> {
        let Lights {
            mut lights,
            powers,
            flux_scales,
        } = self;
        let total_power: f64 = powers.iter().sum();
        if lights.is_empty()
            || total_power.is_nan()
            || total_power <= 0.0
            || total_power.is_infinite()
        {
            return Err(scene_error(
                scene,
                SceneDataError::NoLightPower { total: total_power },
            ));
        }
        // Photons pick lights by power. With a sun or sky NEE picks them by half power, half
        // uniformly (a defensive mixture, Hesterberg 1995): power alone starves a lamp of NEE
        // samples next to a sun or sky, whose "power" grows with the scene's bounding disc
        // (pi r^2). Without one, power is the better guide (a weak light gets few samples).
        let infinite_lights = !scene.directional_lights.is_empty() || scene.environment.is_some();
        let light_count = lights.len() as f64;
        let nee_weights: Vec<f64> = powers
            .iter()
            .map(|p| match infinite_lights {
                true => 0.5 * p / total_power + 0.5 / light_count,
                false => *p,
            })
            .collect();
        let photon_cdf = fixed_point_cdf(&powers);
        let nee_cdf = fixed_point_cdf(&nee_weights);
        let mut max_photon_flux = 0.0f32;
        for (i, (light, flux_scale)) in lights.iter_mut().zip(&flux_scales).enumerate() {
            let ((start, p_select), (nee_start, nee_p)) = (photon_cdf[i], nee_cdf[i]);
            light.photon_cdf_start = start;
            light.photon_pdf = p_select as f32;
            light.nee_cdf_start = nee_start;
            light.nee_pdf = nee_p as f32;
            let peak = light.emission[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
            if p_select > 0.0 {
                max_photon_flux = max_photon_flux.max((peak * flux_scale / p_select) as f32);
            }
        }
        Ok(SelectedLights {
            lights,
            max_photon_flux: with_headroom(max_photon_flux, scene, shading_normals),
            total_power: total_power as f32,
        })
    }
}

/// `max_photon_flux`, the largest flux a photon leaves its light with, raised by what the
/// bounces may add to it.
fn with_headroom(mut max_photon_flux: f32, scene: &Scene, shading_normals: bool) -> f32 {
    // Photon flux may grow up to GLOSSY_FLUX_HEADROOM x at glTF-BRDF bounces (photon_pass).
    let glossy = scene.triangles.iter().any(|t| {
        scene
            .materials
            .get(t.material as usize)
            .is_some_and(|m| matches!(m.kind, MaterialKind::MetallicRoughness { .. }))
    });
    if glossy {
        max_photon_flux *= GLOSSY_FLUX_HEADROOM as f32;
    }
    // Shading normals: the adjoint correction may raise a photon's flux up to the same cap
    // (photon_pass), and the gather weighs a photon by up to SHADING_RATIO_MAX
    // (photon_gather), so a worst-case pass sum keeps the headroom of
    // `fixed_point_scale_keeps_headroom_at_every_light_power`.
    if shading_normals {
        if !glossy {
            max_photon_flux *= GLOSSY_FLUX_HEADROOM as f32;
        }
        max_photon_flux *= SHADING_RATIO_MAX as f32;
    }
    max_photon_flux
}

/// A CDF over `weights` in 0.32 fixed point: per entry (start, probability), the probability
/// being exactly the width of the entry's interval, so a pdf used in weights and flux is the
/// probability with which 32 random bits pick the entry.
fn fixed_point_cdf(weights: &[f64]) -> Vec<(u32, f64)> {
    let total: f64 = weights.iter().sum();
    let mut below = 0.0f64;
    weights
        .iter()
        .map(|w| {
            let start = ((below / total) * 4294967296.0).round().min(4294967295.0) as u64;
            below += w;
            let end = ((below / total) * 4294967296.0).round().min(4294967296.0) as u64;
            (
                start as u32,
                end.saturating_sub(start) as f64 / 4294967296.0,
            )
        })
        .collect()
}

/// Fixed-point scale for Phi (lib/fixed_point.glsl). One contribution is
/// `beta_vp * albedo/pi * flux <= beta_max / pi * max_photon_flux`; with the scale
/// `2^32 / max_photon_flux` it stays below 2^32 * beta_max / pi, so a 64-bit sum holds more than
/// 2^31 contributions even for beta_max = 2.25 (one refraction into glass): more photons than
/// any pass can deliver to one pixel (M is itself a 32-bit counter). The resolution is
/// `max_photon_flux / 2^32` per unit, 2.3e-10 of the brightest photon. A glTF-BRDF visible point
/// has f_r up to D V ~ 1 / (4 pi alpha^2) near normal incidence, about 8 at the smallest alpha a
/// visible point takes (CAMERA_SPECULAR_ALPHA = 0.1): 25x albedo/pi, still 10^8 contributions
/// per pixel and pass.
pub fn flux_to_fixed_scale(max_photon_flux: f32) -> f32 {
    (4294967296.0f64 / max_photon_flux.max(f32::MIN_POSITIVE) as f64).min(f32::MAX as f64 / 16.0)
        as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The headroom argument of `flux_to_fixed_scale`, checked over the light powers a scene can
    /// have: the brightest photon is 2^32 units at any power from 1e-24 to 1e36 (so the integer
    /// sums, hence the images, scale exactly linearly with the lights), and a worst-case pass sum
    /// (2^24 contributions of the brightest photon at beta = 2.25 and f_r = 50 at a glossy visible
    /// point) stays below 2^64.
    #[test]
    fn fixed_point_scale_keeps_headroom_at_every_light_power() {
        let two_32 = 4294967296.0f64;
        for exponent in -24..=36 {
            let max_flux = 10f32.powi(exponent);
            let scale = flux_to_fixed_scale(max_flux);
            assert!(
                scale.is_finite() && scale > 0.0,
                "scale {scale} at {max_flux:e}"
            );
            let brightest = max_flux as f64 * scale as f64;
            assert!(
                (brightest / two_32 - 1.0).abs() < 1e-6,
                "max flux {max_flux:e}: the brightest photon is {brightest} units"
            );
            let worst_pass = (1u64 << 24) as f64 * brightest * 2.25 * 50.0;
            assert!(
                worst_pass < 18446744073709551616.0,
                "{worst_pass:e} overflows 64 bits"
            );
        }
    }
}
