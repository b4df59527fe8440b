//! The per-pixel error bound (Hachisuka, Jarosz & Jensen 2010; DESIGN.md §2) from resolve.comp's
//! layers, widened where the passes have not shown enough (src/stats.rs, "what the passes have
//! not shown yet"):
//!
//! - where the camera paths branch, the noise variance is pooled over the `variance_pooling`
//!   neighbourhood ([`pooled_variance`]): a rare branch a neighbour drew raises the pixel's
//!   bound too;
//! - where a camera path's Fresnel branch has been possible but never drawn, the variance is at
//!   least [`unseen_branch_variance`], with the brightest pixel as the scale of the unseen value;
//! - a pixel counts as bounded only after `min_bounded_passes` passes
//!   ([`MIN_BOUNDED_PASSES`](crate::stats::MIN_BOUNDED_PASSES) by default) and with every branch
//!   drawn or absent ([`BranchEvidence::complete`]).

use super::ErrorEstimate;
use crate::convergence::pixel_values;
use crate::interface::ErrorStats;
use crate::output::Image;
use crate::stats::{pooled_variance, unseen_branch_variance, BranchEvidence};

/// A hit point's branch evidence as camera_pass.comp leaves it in its `ErrorStats`.
pub(super) fn branch_evidence(s: &ErrorStats) -> BranchEvidence {
    BranchEvidence::from_levels(
        [s.first_branch_exposure, s.later_branch_exposure],
        [s.first_branch_draws, s.later_branch_draws],
    )
}

/// What the bound is made of, per pixel: resolve.comp's `[bias, noise, bound, bias excess]`,
/// the branch evidence (None in PPM, whose camera paths are traced once), and the image.
pub(super) struct BoundInputs<'a> {
    pub layers: &'a [[f32; 4]],
    pub branches: Option<&'a [BranchEvidence]>,
    pub image: &'a Image,
    /// Passes so far, and `t_{1-beta/2, i-1}` of the noise bound (0 before two passes).
    pub passes: u32,
    pub t_factor: f64,
    /// Window radius of the variance pooling, in pixels (0: each pixel alone).
    pub pooling: u32,
    /// Passes before a pixel counts as bounded.
    pub min_passes: u32,
}

pub(super) fn error_estimate(inputs: &BoundInputs) -> ErrorEstimate {
    let (w, h) = (inputs.image.width as usize, inputs.image.height as usize);
    let passes = inputs.passes;
    // noise = t sqrt(V / i) for every pixel with the same t and i: pooling noise^2 pools V.
    let noise_sq: Vec<f32> = inputs.layers.iter().map(|p| p[1] * p[1]).collect();
    let pooled = pooled_variance(&noise_sq, w, h, inputs.pooling as usize);
    // The channel mean, the scalar the bound is for; its largest value scales an unseen branch.
    let values = pixel_values(inputs.image);
    let scale = values
        .iter()
        .map(|v| *v as f64)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let per_pass = if passes > 0 {
        inputs.t_factor * inputs.t_factor / f64::from(passes)
    } else {
        0.0
    };
    let mut estimate = ErrorEstimate {
        bias: Vec::with_capacity(w * h),
        noise: Vec::with_capacity(w * h),
        bound: Vec::with_capacity(w * h),
        counted: Vec::with_capacity(w * h),
    };
    for (i, layer) in inputs.layers.iter().enumerate() {
        let evidence = inputs.branches.map(|b| b[i]).unwrap_or_default();
        let mean = values[i] as f64;
        // In the units of noise^2, t^2 V / i, like noise_sq.
        let floor_sq =
            per_pass * unseen_branch_variance(evidence.unseen_probability(passes), mean, scale);
        // Pooled only where the camera paths branch: elsewhere the pixel's own passes show all
        // it can take, and pooling would only spread the overstated variance of the edges
        // (resolve.comp, stratified jitter) into their neighbours.
        let pixel_noise_sq = if evidence.branches() {
            pooled[i]
        } else {
            noise_sq[i]
        };
        let noise = (pixel_noise_sq as f64).max(floor_sq).sqrt() as f32;
        let bound = layer[3] + noise;
        estimate.bias.push(layer[0]);
        estimate
            .noise
            .push(if noise.is_finite() { noise } else { 0.0 });
        estimate
            .bound
            .push(if bound.is_finite() { bound } else { f32::MAX });
        estimate
            .counted
            .push(passes >= inputs.min_passes && evidence.complete());
    }
    estimate
}
