//! What the passes have not shown yet: the evidence of a pixel's Fresnel branches, the variance
//! floor of a branch never drawn, and variance pooled over neighbouring pixels.

/// Exposure at which a branch never drawn counts as absent rather than unseen: with `E` the sum
/// over passes of its probability, `P(no draw) = prod (1 - m_i) <= exp(-E)`, 5% at `E = 3` (the
/// rule of three: zero events in exposure 3 bound the rate at 95%).
pub const ABSENT_BRANCH_EXPOSURE: f64 = 3.0;

/// Passes a pixel needs before its bound counts toward `--target-error`: the Student-t factor
/// of the noise bound is within 10% of its limit from 16 passes on at 90% (1.753 against 1.645),
/// and a sample variance of fewer passes is itself too noisy to stop on.
pub const MIN_BOUNDED_PASSES: u32 = 16;

/// Default window radius (pixels) of [`pooled_variance`] for pixels whose camera paths branch:
/// on the rare-event scenes (tests/rare_events_device.rs) radius 0 leaves 19 of 4096 pixels off by more
/// than 5x their 90% bound after 200 passes, radius 1 none (docs/validation.md).
pub const POOLING_RADIUS: u32 = 1;

/// A pixel's evidence of its camera paths' discrete choices (Fresnel's reflect-or-refract at
/// glass, `ErrorStats`' `*_branch_*`), per level: the first branching vertex of the path, and the
/// later ones together. `exposure` is the sum over passes of the probability that the level
/// takes its less likely branch, `draws` the passes that did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchEvidence {
    pub exposure: [f64; 2],
    pub draws: [f64; 2],
}

impl BranchEvidence {
    /// From `ErrorStats`' `first_branch_*` and `later_branch_*` (each `[first, later]`).
    pub fn from_levels(exposure: [f32; 2], draws: [f32; 2]) -> BranchEvidence {
        BranchEvidence {
            exposure: exposure.map(f64::from),
            draws: draws.map(f64::from),
        }
    }

    /// Whether the pixel's camera paths have met a discrete choice at all.
    pub fn branches(&self) -> bool {
        self.exposure.iter().any(|e| *e > 0.0)
    }

    /// Mean per-pass probability of the levels whose less likely branch has been possible but
    /// never drawn, summed over the levels (each an unseen event of its own); 0 when every
    /// possible branch has been drawn at least once or is [absent](ABSENT_BRANCH_EXPOSURE).
    pub fn unseen_probability(&self, passes: u32) -> f64 {
        if passes == 0 {
            return 0.0;
        }
        (0..2)
            .filter(|&l| self.draws[l] == 0.0 && self.exposure[l] > 0.0)
            .map(|l| (self.exposure[l] / f64::from(passes)).clamp(0.0, 1.0))
            .sum::<f64>()
            .min(1.0)
    }

    /// Whether the passes have shown each branch they could take: every level whose less
    /// likely branch has had some probability was drawn at least once, or had exposure
    /// [`ABSENT_BRANCH_EXPOSURE`].
    pub fn complete(&self) -> bool {
        (0..2).all(|l| {
            self.exposure[l] == 0.0
                || self.draws[l] >= 1.0
                || self.exposure[l] >= ABSENT_BRANCH_EXPOSURE
        })
    }
}

/// Variance floor of a per-pass estimate whose less likely branch, taken with mean probability
/// `m` per pass, has not been drawn: the sample variance of the passes is then small only
/// because the event has not occurred. The estimate is a mixture of the value seen (about its
/// `mean`) with probability `1 - m` and an unseen value in `[0, scale]` (radiance is
/// non-negative; `scale` the brightest radiance the image shows) with probability `m`, whose
/// variance is `m (1 - m) (unseen - mean)^2 <= m (1 - m) max(mean, scale - mean)^2`. NaN in, 0 out.
pub fn unseen_branch_variance(m: f64, mean: f64, scale: f64) -> f64 {
    let m = if m.is_nan() { 0.0 } else { m.clamp(0.0, 1.0) };
    let mean = if mean.is_finite() { mean.max(0.0) } else { 0.0 };
    let scale = if scale.is_finite() {
        scale.max(mean)
    } else {
        mean
    };
    let spread = mean.max(scale - mean);
    m * (1.0 - m) * spread * spread
}

/// Neighbourhood pooling of per-pixel variances (`width x height`, row-major): each pixel takes
/// the larger of its own and the mean over the `(2 radius + 1)^2` window around it (clipped at
/// the image border). Neighbouring pixels see nearly the same paths, so a rare branch one of
/// them drew shows in the others' pooled variance before they draw it themselves. Non-finite
/// values count as 0.
pub fn pooled_variance(variance: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let value = |v: f32| {
        if v.is_finite() {
            v.max(0.0) as f64
        } else {
            0.0
        }
    };
    if radius == 0 || width == 0 || variance.len() != width * height {
        return variance.iter().map(|v| value(*v) as f32).collect();
    }
    // Summed-area table of the variances: each window mean in O(1).
    let stride = width + 1;
    let mut table = vec![0.0f64; stride * (height + 1)];
    for y in 0..height {
        let mut row = 0.0;
        for x in 0..width {
            row += value(variance[y * width + x]);
            table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + row;
        }
    }
    let mut out = Vec::with_capacity(variance.len());
    for y in 0..height {
        let (y0, y1) = (y.saturating_sub(radius), (y + radius + 1).min(height));
        for x in 0..width {
            let (x0, x1) = (x.saturating_sub(radius), (x + radius + 1).min(width));
            let sum = table[y1 * stride + x1] - table[y0 * stride + x1] - table[y1 * stride + x0]
                + table[y0 * stride + x0];
            let mean = sum / ((y1 - y0) * (x1 - x0)) as f64;
            out.push(value(variance[y * width + x]).max(mean) as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::two_sided_t;

    /// The floor is the mixture's variance when the unseen value is 0 or `scale`, and bounds it
    /// for any value between.
    #[test]
    fn unseen_branch_variance_bounds_every_unseen_value() {
        for (m, mean, scale) in [(0.04, 15.7, 15.7), (0.04, 0.08, 15.0), (0.3, 2.0, 5.0)] {
            let floor = unseen_branch_variance(m, mean, scale);
            let variance = |b: f64| m * (1.0 - m) * (b - mean) * (b - mean);
            let extreme = variance(0.0).max(variance(scale));
            assert!(
                (floor - extreme).abs() <= 1e-12 * extreme,
                "{floor} vs {extreme}"
            );
            for k in 0..=100 {
                let b = scale * f64::from(k) / 100.0;
                assert!(variance(b) <= floor * (1.0 + 1e-12), "m {m}, b {b}");
            }
        }
        assert_eq!(unseen_branch_variance(0.0, 3.0, 10.0), 0.0);
        assert_eq!(unseen_branch_variance(f64::NAN, 3.0, 10.0), 0.0);
        assert!(unseen_branch_variance(0.5, f64::NAN, f64::INFINITY).is_finite());
    }

    /// While a branch's exposure `m n` is at most `t^2 (1 - m)`, the floor's noise bound covers
    /// the error that never drawing it leaves in the mean, `m |b - mean|`, whatever the unseen
    /// value `b`; past about [`ABSENT_BRANCH_EXPOSURE`] it need not, and by then the branch has
    /// shown with probability 1 - e^-3 = 95%.
    #[test]
    fn unseen_branch_floor_covers_the_missing_mass_until_the_branch_is_absent() {
        let (mean, scale) = (1.0, 10.0);
        for m in [0.01, 0.04, 0.2] {
            for n in 2..2000u32 {
                let t = two_sided_t(0.9, n).unwrap();
                let bound = t * (unseen_branch_variance(m, mean, scale) / f64::from(n)).sqrt();
                let missing = m * (scale - mean);
                let exposure = m * f64::from(n);
                if exposure <= t * t * (1.0 - m) {
                    assert!(bound >= missing, "m {m}, n {n}: {bound} < {missing}");
                }
                if exposure >= 1.5 * ABSENT_BRANCH_EXPOSURE {
                    assert!(
                        bound < missing,
                        "m {m}, n {n}: the floor outlives the rule of three"
                    );
                }
            }
        }
    }

    /// A pixel whose per-pass estimate is a rare dark value among bright ones (a light seen
    /// through glass, the 4% reflection rarely drawn), 13 passes: with the floor for an unseen
    /// branch the 90% bound covers the true mean in at least 85% of runs; the sample variance
    /// alone (negative control) fails every run that never drew the branch (0.96^13 = 59%).
    #[test]
    fn unseen_branch_floor_restores_coverage_of_a_rare_branch() {
        let (m, bright, passes, runs) = (0.04, 15.7, 13u32, 20_000);
        let truth = (1.0 - m) * bright;
        let t = two_sided_t(0.9, passes).unwrap();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut covered, mut covered_plain) = (0, 0);
        for _ in 0..runs {
            let draws: Vec<bool> = (0..passes).map(|_| uniform() < m).collect();
            let xs: Vec<f64> = draws
                .iter()
                .map(|&d| if d { 0.0 } else { bright })
                .collect();
            let mean = xs.iter().sum::<f64>() / f64::from(passes);
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(passes - 1);
            let evidence = BranchEvidence {
                exposure: [m * f64::from(passes), 0.0],
                draws: [draws.iter().filter(|d| **d).count() as f64, 0.0],
            };
            let floor = unseen_branch_variance(evidence.unseen_probability(passes), mean, bright);
            let n = f64::from(passes);
            covered += ((mean - truth).abs() <= t * (var.max(floor) / n).sqrt()) as u32;
            covered_plain += ((mean - truth).abs() <= t * (var / n).sqrt()) as u32;
        }
        let (with_floor, plain) = (
            f64::from(covered) / f64::from(runs),
            f64::from(covered_plain) / f64::from(runs),
        );
        assert!(
            with_floor >= 0.85,
            "coverage with the floor {with_floor:.3}"
        );
        assert!(
            plain <= 0.45,
            "negative control: coverage without it {plain:.3}"
        );
    }

    #[test]
    fn branch_evidence_counts_unseen_and_absent_branches() {
        let e = |exposure: [f64; 2], draws: [f64; 2]| BranchEvidence { exposure, draws };
        // No branching vertex: nothing unseen, complete.
        assert_eq!(e([0.0; 2], [0.0; 2]).unseen_probability(10), 0.0);
        assert!(e([0.0; 2], [0.0; 2]).complete());
        // First level possible and never drawn: its mean probability; incomplete.
        assert!((e([0.4, 0.0], [0.0; 2]).unseen_probability(10) - 0.04).abs() < 1e-12);
        assert!(!e([0.4, 0.0], [0.0; 2]).complete());
        // Drawn once: nothing unseen at that level; the later level still is.
        let both = e([0.4, 0.2], [1.0, 0.0]);
        assert!((both.unseen_probability(10) - 0.02).abs() < 1e-12);
        assert!(!both.complete());
        // Exposure 3 without a draw: absent (the rule of three), complete.
        assert!(e([3.0, 0.0], [0.0; 2]).complete());
        assert_eq!(e([0.4, 0.0], [0.0; 2]).unseen_probability(0), 0.0);
        assert_eq!(e([50.0, 50.0], [0.0; 2]).unseen_probability(10), 1.0);
    }

    #[test]
    fn pooled_variance_spreads_a_spike_to_its_window_only() {
        let (w, h) = (5, 4);
        let mut v = vec![0.0f32; w * h];
        v[w + 2] = 9.0;
        v[3 * w + 4] = f32::NAN;
        let pooled = pooled_variance(&v, w, h, 1);
        for y in 0..h {
            for x in 0..w {
                let got = pooled[y * w + x];
                let want = if (x, y) == (2, 1) {
                    9.0
                } else if x.abs_diff(2) <= 1 && y.abs_diff(1) <= 1 {
                    // The window around (x, y) holds the spike: 9 over its clipped size.
                    let cols = (x + 2).min(w) - x.saturating_sub(1);
                    let rows = (y + 2).min(h) - y.saturating_sub(1);
                    9.0 / (cols * rows) as f32
                } else {
                    0.0
                };
                assert!((got - want).abs() < 1e-6, "({x}, {y}): {got} vs {want}");
            }
        }
        assert_eq!(pooled_variance(&v, w, h, 0)[w + 2], 9.0);
        assert_eq!(pooled_variance(&v, w, h, 0)[3 * w + 4], 0.0);
        // A window wider than the image is the whole image's mean.
        let wide = pooled_variance(&v, w, h, 10);
        assert!((wide[0] - 9.0 / 20.0).abs() < 1e-6);
    }
}
