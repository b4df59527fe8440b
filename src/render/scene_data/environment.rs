//! The environment (a constant sky or an equirectangular map, DESIGN.md §5): its light record
//! with power and flux scale, the `FrameConstants` fields that describe it, and the importance
//! sampling tables of a map (`EnvironmentDistribution`).

use glam::Vec3;

use crate::interface::*;
use crate::scene::{EnvironmentMap, Scene};

use super::lights::Lights;
use super::mean;

/// The environment's part of `SceneData` (all zero or empty without one).
pub(super) struct Sky {
    /// `SceneData::environment_radiance`.
    pub radiance: [f32; 3],
    /// `SceneData::environment_light`.
    pub light: u32,
    /// `SceneData::environment_map_size`.
    pub map_size: [u32; 2],
    /// `SceneData::environment_texels`.
    pub texels: Vec<[f32; 4]>,
    /// `SceneData::environment_cdf`.
    pub cdf: Vec<f32>,
}

impl Sky {
    /// The scene's environment, added to `lights` as the last light (its power 4 pi pi r^2
    /// mean(L), a map's integrated over the sphere); `sphere_radius`: r, the radius of the
    /// scene's bounding sphere, whose disc the environment's photons cross.
    pub fn new(scene: &Scene, sphere_radius: f32, lights: &mut Lights) -> Sky {
        let mut sky = Sky {
            radiance: [0.0; 3],
            light: 0,
            map_size: [0; 2],
            texels: Vec::new(),
            cdf: Vec::new(),
        };
        let Some(env) = &scene.environment else {
            return sky;
        };
        let pi = std::f64::consts::PI;
        let disc_area = pi * sphere_radius as f64 * sphere_radius as f64;
        let l = env.radiance;
        sky.radiance = l.to_array();
        sky.light = lights.count();
        let mut light = GpuLight {
            kind: LIGHT_ENVIRONMENT,
            emission: [l.x, l.y, l.z, 0.0],
            ..GpuLight::default()
        };
        match &env.map {
            None => {
                let power = 4.0 * pi * disc_area * mean(l) as f64;
                lights.push(light, power, 4.0 * pi * disc_area);
            }
            Some(map) => {
                let d = EnvironmentDistribution::new(map, l);
                // The texels carry the radiance: the flux bound is per unit emission.
                light.emission = [1.0, 1.0, 1.0, 0.0];
                lights.push(
                    light,
                    disc_area * d.mean_radiance_integral,
                    disc_area * d.max_radiance_over_pdf,
                );
                sky.map_size = [map.width, map.height];
                sky.texels = d.texels;
                sky.cdf = d.cdf;
            }
        }
        sky
    }
}

/// Importance sampling of an equirectangular environment map by luminance * sin(theta)
/// (pbrt-v4 ImageInfiniteLight's piecewise-constant 2D distribution, in the map's own layout).
struct EnvironmentDistribution {
    /// rgb: radiance times strength; a: pdf over the unit square, `w_ij W H / sum(w)`.
    texels: Vec<[f32; 4]>,
    /// Each row's inclusive CDF over its columns, then the inclusive marginal CDF over rows.
    cdf: Vec<f32>,
    /// Integral over the sphere of the channel mean of the radiance (texel solid angles exact).
    mean_radiance_integral: f64,
    /// Bound on max-channel(L(w)) / pdf_w(w) over the map: the photon flux headroom.
    max_radiance_over_pdf: f64,
}

/// The polar angle at the top of texel row `row` (fractional rows inside it) of a map `h` rows
/// high.
fn theta(row: f64, h: usize) -> f64 {
    std::f64::consts::PI * row / h as f64
}

impl EnvironmentDistribution {
    fn new(map: &EnvironmentMap, strength: Vec3) -> EnvironmentDistribution {
        let pi = std::f64::consts::PI;
        let (w, h) = (map.width as usize, map.height as usize);
        let mut texels = Vec::with_capacity(w * h);
        let mut weights = Vec::with_capacity(w * h);
        let mut mean_radiance_integral = 0.0;
        for (row, texel_row) in map.texels.chunks(w).enumerate() {
            let (t0, t1) = (theta(row as f64, h), theta(row as f64 + 1.0, h));
            let sin_centre = theta(row as f64 + 0.5, h).sin();
            let solid_angle = 2.0 * pi / w as f64 * (t0.cos() - t1.cos());
            for t in texel_row {
                let l = Vec3::from(*t) * strength;
                texels.push([l.x, l.y, l.z, 0.0]);
                // Rec. 709 luminance.
                let luminance = 0.2126 * l.x as f64 + 0.7152 * l.y as f64 + 0.0722 * l.z as f64;
                weights.push(luminance * sin_centre);
                mean_radiance_integral += mean(l) as f64 * solid_angle;
            }
        }
        let total: f64 = weights.iter().sum();
        let cdf = row_and_marginal_cdfs(&weights, w, h, total);
        let max_radiance_over_pdf = store_pdfs(&mut texels, &weights, w, h, total);
        EnvironmentDistribution {
            texels,
            cdf,
            mean_radiance_integral,
            max_radiance_over_pdf,
        }
    }
}

/// `EnvironmentDistribution::cdf` of a map `w` x `h` whose texels have `weights` (row by row),
/// `total` their sum.
fn row_and_marginal_cdfs(weights: &[f64], w: usize, h: usize, total: f64) -> Vec<f32> {
    let mut cdf = Vec::with_capacity(w * h + h);
    let mut row_sums = Vec::with_capacity(h);
    for row in weights.chunks(w) {
        let sum: f64 = row.iter().sum();
        let mut below = 0.0;
        for (i, weight) in row.iter().enumerate() {
            below += weight;
            // A row without weight is never chosen; its CDF is uniform to stay well formed.
            cdf.push(if sum > 0.0 {
                (below / sum) as f32
            } else {
                (i + 1) as f32 / w as f32
            });
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        row_sums.push(sum);
    }
    let mut below = 0.0;
    for sum in &row_sums {
        below += sum;
        cdf.push(if total > 0.0 {
            (below / total) as f32
        } else {
            0.0
        });
    }
    if total > 0.0 {
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
    }
    cdf
}

/// Stores each texel's pdf over the unit square in its alpha (`texels` and `weights` of a map
/// `w` x `h`, `total` the weights' sum); returns `EnvironmentDistribution::max_radiance_over_pdf`.
fn store_pdfs(texels: &mut [[f32; 4]], weights: &[f64], w: usize, h: usize, total: f64) -> f64 {
    let pi = std::f64::consts::PI;
    // pdf_w = pdf_uv / (2 pi^2 sin(theta)); inside a texel sin(theta) is at most its value at
    // the edge nearer the equator (1 if the texel spans it).
    let mut max_radiance_over_pdf = 0.0f64;
    for (i, (texel, weight)) in texels.iter_mut().zip(weights).enumerate() {
        let pdf_uv = if total > 0.0 {
            weight * (w * h) as f64 / total
        } else {
            0.0
        };
        texel[3] = pdf_uv as f32;
        if pdf_uv > 0.0 {
            let row = (i / w) as f64;
            let sin_max = if (theta(row, h)..=theta(row + 1.0, h)).contains(&(pi / 2.0)) {
                1.0
            } else {
                theta(row, h).sin().max(theta(row + 1.0, h).sin())
            };
            let peak = texel[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
            max_radiance_over_pdf =
                max_radiance_over_pdf.max(peak * 2.0 * pi * pi * sin_max / pdf_uv);
        }
    }
    max_radiance_over_pdf
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(width: u32, height: u32, texel: impl Fn(u32, u32) -> [f32; 3]) -> EnvironmentMap {
        let texels = (0..height)
            .flat_map(|row| (0..width).map(move |column| (column, row)))
            .map(|(column, row)| texel(column, row))
            .collect();
        EnvironmentMap {
            width,
            height,
            texels,
        }
    }

    /// The pdf over the unit square integrates to 1, the CDFs rise to 1, and a constant map
    /// integrates to 4 pi L over the sphere.
    #[test]
    fn environment_distribution_is_normalised() {
        let m = map(8, 5, |c, r| [0.1 * c as f32, 0.2, 0.05 * r as f32]);
        let d = EnvironmentDistribution::new(&m, Vec3::splat(2.0));
        let integral: f64 = d.texels.iter().map(|t| t[3] as f64).sum::<f64>() / 40.0;
        assert!(
            (integral - 1.0).abs() < 1e-5,
            "pdf integrates to {integral}"
        );
        for row in d.cdf[..40].chunks(8).chain([&d.cdf[40..]]) {
            assert!(row.windows(2).all(|w| w[0] <= w[1]), "{row:?}");
            assert_eq!(row.last(), Some(&1.0));
        }
        let constant = EnvironmentDistribution::new(&map(6, 4, |_, _| [0.5; 3]), Vec3::ONE);
        let expected = 4.0 * std::f64::consts::PI * 0.5;
        assert!((constant.mean_radiance_integral - expected).abs() < 1e-6 * expected);
    }

    /// The photon-flux bound holds for every direction: L / pdf_w, with pdf_w = pdf_uv /
    /// (2 pi^2 sin(theta)), never exceeds it (checked on a fine grid of theta in every row).
    #[test]
    fn environment_flux_bound_covers_every_direction() {
        let m = map(4, 6, |c, r| {
            if (c, r) == (1, 0) {
                [30.0, 0.1, 0.1]
            } else {
                [0.2, 0.3 + 0.1 * r as f32, 0.1 * c as f32]
            }
        });
        let d = EnvironmentDistribution::new(&m, Vec3::ONE);
        let pi = std::f64::consts::PI;
        let mut worst = 0.0f64;
        for (i, t) in d.texels.iter().enumerate() {
            let row = (i / 4) as f64;
            for k in 0..=100 {
                let theta = pi * (row + k as f64 / 100.0) / 6.0;
                let pdf_w = t[3] as f64 / (2.0 * pi * pi * theta.sin());
                let peak = t[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
                if pdf_w > 0.0 && pdf_w.is_finite() {
                    worst = worst.max(peak / pdf_w);
                }
            }
        }
        assert!(
            worst <= d.max_radiance_over_pdf * (1.0 + 1e-6),
            "{worst} > bound {}",
            d.max_radiance_over_pdf
        );
        assert!(
            worst >= 0.9 * d.max_radiance_over_pdf,
            "bound {} is loose",
            d.max_radiance_over_pdf
        );
    }
}
