//! `sppm merge`: independent renders of one scene (checkpoints of runs with other seeds, e.g. a
//! scheduler's job array) combined into one image, on the CPU.
//!
//! - Radiance: each run's estimate (resolve.comp's formula, `L = L_direct / i + tau / (N_e pi
//!   R^2)`, the mean of a pixel's K hit points), then their mean weighted by photon paths N_e.
//! - Noise: each hit point's Welford statistics of the per-pass estimates (mean and M2 of L_i
//!   and of B_i) merged over the runs (Chan, Golub & LeVeque 1979), then resolve.comp's
//!   `t_{1-beta/2, n-1} sqrt(V / n)` over all n passes: the runs are independent, so the noise
//!   falls as one over the square root of the passes in all.
//! - Bias: the photon-weighted mean of each run's kernel bias `(R^2 / 2) k2 Laplacian(L)`: every
//!   run has its own radii, and more runs do not shrink them, so the bias does not fall.
//! - The bound then as for one render (error_bound.rs: pooling, branch evidence summed over runs).
//!
//! This is not the render the runs' photons would make together: that one would shrink its radii
//! with all the photons, and its bias would fall too (issue: one render on many devices). In
//! PPM every run converges to its own fixed hit points: the merged statistics then hold the
//! spread between the runs too, so the merged noise bound is larger than 1/sqrt(runs) of one
//! run's (and, divided by all the passes, still optimistic, as one PPM run's is).

use crate::interface::{DirectAccum, ErrorStats, PixelStats, BINDING_DIRECT_ACCUM};
use crate::interface::{BINDING_ERROR_STATS, BINDING_PIXEL_STATS};
use crate::output::{Checkpoint, Image};
use crate::stats::{two_sided_t, BranchEvidence, Kernel};

use super::error_bound::{branch_evidence, error_estimate, BoundInputs};
use super::{ErrorEstimate, RenderOutput};

/// What shapes the bound, as for a render (`--confidence`, `--variance-pooling`,
/// `--min-passes`).
#[derive(Clone, Copy, Debug)]
pub struct BoundSettings {
    pub confidence: f64,
    pub pooling: u32,
    pub min_passes: u32,
}

/// The merged image with its totals.
pub struct Merged {
    pub output: RenderOutput,
    pub iterations: u32,
    pub photons: u64,
    pub seeds: Vec<String>,
}

/// One run's state, read from its checkpoint.
struct Run<'a> {
    checkpoint: &'a Checkpoint,
    stats: &'a [PixelStats],
    direct: &'a [DirectAccum],
    errors: Option<&'a [ErrorStats]>,
}

fn setting<'a>(checkpoint: &'a Checkpoint, name: &str) -> Result<&'a str, String> {
    checkpoint
        .header
        .settings
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v.as_str())
        .ok_or_else(|| format!("it does not record {name}"))
}

fn buffer<T: bytemuck::Pod>(
    checkpoint: &Checkpoint,
    binding: u32,
    count: usize,
) -> Result<Option<&[T]>, String> {
    let Some(index) = checkpoint
        .header
        .buffers
        .iter()
        .position(|b| b.binding == binding)
    else {
        return Ok(None);
    };
    let bytes = &checkpoint.buffers[index];
    let want = count * std::mem::size_of::<T>();
    if bytes.len() < want || bytes.len() % std::mem::size_of::<T>() != 0 {
        let name = &checkpoint.header.buffers[index].name;
        return Err(format!(
            "its {name} buffer has {} bytes, {count} hit points need {want}",
            bytes.len()
        ));
    }
    bytemuck::try_cast_slice(&bytes[..want])
        .map(Some)
        .map_err(|e| format!("binding {binding}: {e}"))
}

/// Merges `checkpoints` (of one scene and settings but the seed); an error names the
/// checkpoint (by its index) and what does not fit.
pub fn merge(checkpoints: &[Checkpoint], bound: BoundSettings) -> Result<Merged, String> {
    let first = checkpoints.first().ok_or("no checkpoint to merge")?;
    let parse = |name: &str| -> Result<u32, String> {
        setting(first, name)?
            .parse()
            .map_err(|_| format!("{name} is not a count"))
    };
    let (width, height) = (parse("--width")?, parse("--height")?);
    let k = parse("--hit-points-per-pixel")?.max(1) as usize;
    let kernel = match setting(first, "--kernel")? {
        "Box" => Kernel::Box,
        "Biweight" => Kernel::Biweight,
        other => return Err(format!("unknown --kernel {other}")),
    };
    let error = setting(first, "--error")? == "on";
    // PPM traces its camera paths once: no branch evidence (as in Renderer::resolve).
    let ppm = setting(first, "--mode")? == "ppm";
    let points = (width as usize) * (height as usize) * k;
    let mut runs = Vec::with_capacity(checkpoints.len());
    let mut seeds: Vec<String> = Vec::new();
    for (i, c) in checkpoints.iter().enumerate() {
        let which = |m: String| format!("checkpoint {} ({}): {m}", i + 1, c.header.scene);
        if c.header.scene_hash != first.header.scene_hash {
            return Err(which(
                "it is of another scene (or other scene content)".into(),
            ));
        }
        for (name, value) in &first.header.settings {
            let this = setting(c, name).map_err(which)?;
            if name != "--seed" && this != value {
                return Err(which(format!(
                    "it was rendered with {name} {this}, the first with {value}"
                )));
            }
        }
        let seed = setting(c, "--seed").map_err(which)?.to_string();
        if seeds.contains(&seed) {
            return Err(which(format!(
                "its --seed {seed} is another run's: runs with one seed are the same render, \
                 not independent ones"
            )));
        }
        seeds.push(seed);
        let missing = |what: &str| which(format!("it holds no {what}"));
        runs.push(Run {
            checkpoint: c,
            stats: buffer(c, BINDING_PIXEL_STATS, points)
                .map_err(which)?
                .ok_or_else(|| missing("pixel statistics"))?,
            direct: buffer(c, BINDING_DIRECT_ACCUM, points)
                .map_err(which)?
                .ok_or_else(|| missing("direct light sums"))?,
            errors: if error {
                Some(
                    buffer(c, BINDING_ERROR_STATS, points)
                        .map_err(which)?
                        .ok_or_else(|| missing("error statistics"))?,
                )
            } else {
                None
            },
        });
    }
    Ok(merge_runs(
        &runs,
        (width, height, k),
        (kernel, ppm),
        bound,
        seeds,
    ))
}

/// resolve.comp's radiance and bias of one hit point of `run` (f64).
fn hit_point_estimate(run: &Run, point: usize, k2: f64) -> ([f64; 3], f64, f64) {
    let totals = &run.checkpoint.header.totals;
    let emitted = totals.photons_emitted as f64;
    let passes = totals.iterations.max(1) as f64;
    let s = &run.stats[point];
    let radius_sq = s.radius_sq as f64;
    let mut radiance = [0.0; 3];
    for (c, value) in radiance.iter_mut().enumerate() {
        let photons = if radius_sq > 0.0 && emitted > 0.0 {
            s.tau[c] as f64 / (emitted * std::f64::consts::PI * radius_sq)
        } else {
            0.0
        };
        *value = run.direct[point].sum[c] as f64 / passes + photons;
    }
    let bias = match run.errors {
        Some(errors) if radius_sq > 0.0 && emitted > 0.0 => {
            let lap = &errors[point].laplacian;
            let mean = (lap[0] as f64 + lap[1] as f64 + lap[2] as f64) / 3.0;
            let laplacian = mean / (emitted * std::f64::consts::PI * radius_sq * radius_sq);
            0.5 * radius_sq * k2 * laplacian
        }
        _ => 0.0,
    };
    (radiance, bias, radius_sq.max(0.0).sqrt())
}

/// Welford statistics `(n, mean, M2)` of several independent sample sets merged (Chan et al.).
fn chan_merge(parts: impl Iterator<Item = (f64, f64, f64)>) -> (f64, f64, f64) {
    parts.fold((0.0, 0.0, 0.0), |(n, mean, m2), (nb, mb, m2b)| {
        let total = n + nb;
        if total == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let delta = mb - mean;
        (
            total,
            mean + delta * nb / total,
            m2 + m2b + delta * delta * n * nb / total,
        )
    })
}

/// Hit point `point`'s per-pass variances of L_i and B_i, from the runs' Welford statistics
/// merged (Chan et al.), added to `variance`; and its branch evidence, summed into `evidence`.
fn merge_error_stats(
    runs: &[Run],
    errors: &[&[ErrorStats]],
    point: usize,
    variance: &mut [f64; 2],
    evidence: &mut BranchEvidence,
) {
    // Welford of L_i and of B_i.
    let welford = [
        |s: &ErrorStats| (s.estimate_mean, s.estimate_m2),
        |s: &ErrorStats| (s.bias_mean, s.bias_m2),
    ];
    for (v, statistic) in variance.iter_mut().zip(welford) {
        let (n, _, total_m2) = chan_merge(runs.iter().zip(errors).map(|(r, e)| {
            let (mean, m2) = statistic(&e[point]);
            let n = r.checkpoint.header.totals.iterations as f64;
            (n, mean as f64, m2 as f64)
        }));
        *v += if n > 1.0 { total_m2 / (n - 1.0) } else { 0.0 };
    }
    for e in errors {
        let b = branch_evidence(&e[point]);
        for level in 0..2 {
            evidence.exposure[level] += b.exposure[level];
            evidence.draws[level] += b.draws[level];
        }
    }
}

/// The photon-weighted mean of the runs' images, radii and counts, and their merged error
/// statistics, pixel by pixel (about 80 lines: one loop whose parts share the pixel's sums).
fn merge_runs(
    runs: &[Run],
    (width, height, k): (u32, u32, usize),
    (kernel, ppm): (Kernel, bool),
    bound: BoundSettings,
    seeds: Vec<String>,
) -> Merged {
    let pixels = width as usize * height as usize;
    let photons: u64 = runs
        .iter()
        .map(|r| r.checkpoint.header.totals.photons_emitted)
        .sum();
    let iterations: u32 = runs
        .iter()
        .map(|r| r.checkpoint.header.totals.iterations)
        .sum();
    let weight =
        |r: &Run| r.checkpoint.header.totals.photons_emitted as f64 / photons.max(1) as f64;
    let k2 = kernel.second_moment();
    let t_factor = two_sided_t(bound.confidence, iterations).unwrap_or(0.0);
    let mut image = Image::new(width, height);
    let mut radius = vec![0.0f32; pixels];
    let mut photon_count = vec![0u64; pixels];
    let mut layers = vec![[0.0f32; 4]; pixels];
    let mut branches = vec![BranchEvidence::default(); pixels];
    let errors: Option<Vec<&[ErrorStats]>> = runs.iter().map(|r| r.errors).collect();
    for pixel in 0..pixels {
        let (mut radiance, mut bias, mut radius_sum) = ([0.0f64; 3], 0.0, 0.0);
        let mut variance = [0.0f64; 2];
        for point in pixel * k..(pixel + 1) * k {
            for run in runs {
                let (l, b, r) = hit_point_estimate(run, point, k2);
                let w = weight(run);
                for c in 0..3 {
                    radiance[c] += w * l[c];
                }
                bias += w * b;
                radius_sum += w * r;
                photon_count[pixel] += run.stats[point].photon_count();
            }
            if let Some(errors) = &errors {
                merge_error_stats(runs, errors, point, &mut variance, &mut branches[pixel]);
            }
        }
        let kf = k as f64;
        image.pixels[pixel] = radiance.map(|v| (v / kf) as f32);
        radius[pixel] = (radius_sum / kf) as f32;
        // resolve.comp: the mean of K estimates taken as independent, noise t sqrt(V / n).
        let passes = iterations.max(1) as f64;
        let noise = variance.map(|v| t_factor * (v / (kf * kf)).max(0.0).sqrt() / passes.sqrt());
        let bias = bias / kf;
        let excess = (bias.abs() - noise[1]).max(0.0);
        layers[pixel] = [
            bias as f32,
            noise[0] as f32,
            (excess + noise[0]) as f32,
            excess as f32,
        ];
    }
    let error: Option<ErrorEstimate> = errors.is_some().then(|| {
        error_estimate(&BoundInputs {
            layers: &layers,
            branches: (!ppm).then_some(&branches[..]),
            image: &image,
            passes: iterations,
            t_factor,
            pooling: bound.pooling,
            min_passes: bound.min_passes,
        })
    });
    Merged {
        output: RenderOutput {
            image,
            radius,
            photon_count,
            error,
        },
        iterations,
        photons,
        seeds,
    }
}
