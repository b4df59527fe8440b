//! Chi-square tests of every sampling routine of shaders/lib against its pdf (DESIGN.md §7).
//!
//! The kernel shaders/tests/sampling_test.comp runs one routine on the device, chosen by the
//! specialization constant SAMPLING_ROUTINE: it draws `SAMPLES` samples from a fixed seed, or
//! evaluates the routine's GLSL pdf at given points. Here the samples are binned (directions by
//! (cos theta, phi) about +z, in rings of equal solid angle or, for a GGX lobe, equal in its
//! slope CDF; 2-D points by cells of the unit square, each split into two triangles along its
//! anti-diagonal; light indices one bin each), the pdf is integrated over every bin (directions:
//! adaptive Gauss-Lobatto quadrature, cells halved until they converge, `integrate_bins`; the
//! square: a midpoint rule on the centroids of a sub-triangulation, exact for its piecewise
//! linear pdfs), bins expected to hold fewer than `MIN_EXPECTED` samples are merged, and
//! Pearson's statistic is compared with the chi-square distribution
//! (`sppm::stats::chi_square_survival`). A routine fails when p < `SIGNIFICANCE` (1e-3 per test;
//! the seeds are fixed, so every run draws the same samples and gives the same p), when its pdf
//! does not integrate to 1 (within `INTEGRAL_TOLERANCE`), when the quadrature's error estimate
//! exceeds `QUADRATURE_TOLERANCE`, or when a sample leaves the domain.
//! The CPU tests at the end show that the harness passes correct samplers and fails wrong ones.
//!
//! Adding a routine `sample_X(params, u)` with its `X_pdf(params, x)`:
//! 1. shaders/tests/sampling_test.comp: a `ROUTINE_X` number and one case in `draw` and `pdf`;
//! 2. here: the same number in `Routine`, and a test
//!    `check_on_device(Routine::X, [params, [0.0; 4]], SPHERE, Coordinates::Native)`
//!    (`Domain::Sphere` with `cos_min` near 1 and the lobe's axis on +z for a narrow lobe, like
//!    `CAP`; `Domain::Lobe` (`ggx_lobe`) for a GGX lobe about +z; `Domain::UnitSquare` for 2-D
//!    points; `Coordinates::Barycentric` when the routine
//!    returns world points on a triangle; `Coordinates::Disc` for points of the unit disc).
//!
//! The rough dielectric sampler has no pdf: its test is a moment test instead (its weights
//! f |cos| / pdf are at most 1, and their sums over the sphere's bins match the Walter et al.
//! BSDF integrated over the bins on the CPU).

mod common;

use std::f64::consts::PI;

use ash::vk;
use base64::Engine;
use bytemuck::Zeroable;
use glam::Vec3;
use sppm::gpu::{ComputePipeline, DescriptorBindings, GpuBuffer, GpuContext};
use sppm::interface::*;
use sppm::render::SceneData;
use sppm::scene::{Environment, EnvironmentMap, Scene};
use sppm::stats::chi_square_survival;

/// p-value below which a routine fails (per test).
const SIGNIFICANCE: f64 = 1e-3;
/// Samples per routine.
const SAMPLES: u32 = 1 << 20;
/// Bins expected to hold fewer samples are merged (the usual validity rule of Pearson's test).
const MIN_EXPECTED: f64 = 5.0;
/// Points per bin side of the fixed rule (`Domain::quadrature`: the square's bins, the rough
/// dielectric's moment test).
const QUADRATURE: usize = 8;
/// How far the integrated pdf may be from 1.
const INTEGRAL_TOLERANCE: f64 = 1e-3;
const SEED: u32 = 0x5eed_0001;

// ---- the harness: bins, quadrature, Pearson's test (no device) ----

/// Where the samples of a routine live and how they are binned.
#[derive(Clone, Copy, Debug)]
enum Domain {
    /// Unit directions: `n_cos x n_phi` cells of equal solid angle in (cos theta, phi) about +z
    /// over the cap `cos theta >= cos_min`, and, when `cos_min > -1`, one ring of `n_phi` cells
    /// for the rest of the sphere. A narrow lobe (a spot cone, a low-roughness GGX lobe) gets
    /// its bins where its samples are with its axis on +z and `cos_min` near 1; -1 bins the
    /// whole sphere evenly.
    Sphere {
        n_cos: usize,
        n_phi: usize,
        cos_min: f64,
    },
    /// Unit directions binned to follow a GGX lobe of roughness `alpha` about +z: `n_rings`
    /// rings over the upper hemisphere, equal in the slope CDF of the normal distribution
    /// D(h) cos theta_h, u = tan^2 / (alpha^2 + tan^2) (Walter et al. 2007 eq. 33 integrated;
    /// ring k ends at tan theta = alpha sqrt(u / (1 - u)), u = (k + 1) / n_rings), then
    /// `n_lower` rings of equal solid angle over the lower hemisphere, each ring cut into
    /// `n_phi` sectors. Each upper bin holds 1 / (n_rings n_phi) of D cos: a narrow lobe gets
    /// as many bins as a rough one.
    Lobe {
        alpha: f64,
        n_rings: usize,
        n_lower: usize,
        n_phi: usize,
    },
    /// Points of [0, 1]^2: `n x n` cells, each split along its anti-diagonal into a lower and an
    /// upper triangle, so that a support bounded by `x + y = 1` has no bin straddling its edge.
    UnitSquare { n: usize },
    /// Indices `0..count`, one bin each (`x` holds the index).
    Discrete { count: usize },
}

impl Domain {
    fn bin_count(&self) -> usize {
        match *self {
            Domain::Sphere {
                n_cos,
                n_phi,
                cos_min,
            } => (n_cos + (cos_min > -1.0) as usize) * n_phi,
            Domain::Lobe {
                n_rings,
                n_lower,
                n_phi,
                ..
            } => (n_rings + n_lower) * n_phi,
            Domain::UnitSquare { n } => 2 * n * n,
            Domain::Discrete { count } => count,
        }
    }

    /// The bin of a sample; None when it is not in the domain (not unit length, outside the
    /// square, not an index).
    fn bin_of(&self, x: [f32; 4]) -> Option<usize> {
        match *self {
            Domain::Sphere {
                n_cos,
                n_phi,
                cos_min,
            } => {
                let (s, phi) = sphere_coordinates(x)?;
                let cos = 1.0 - s;
                let j = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
                if cos < cos_min {
                    return Some(n_cos * n_phi + j);
                }
                let ring = (cos - cos_min) / (1.0 - cos_min) * n_cos as f64;
                let i = (ring as usize).min(n_cos - 1);
                Some(i * n_phi + j)
            }
            Domain::Lobe {
                alpha,
                n_rings,
                n_lower,
                n_phi,
            } => {
                let (s, phi) = sphere_coordinates(x)?;
                let j = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
                let ring = if s < 1.0 {
                    let u = lobe_slope_cdf(alpha, s);
                    ((u * n_rings as f64) as usize).min(n_rings - 1)
                } else {
                    n_rings + (((s - 1.0) * n_lower as f64) as usize).min(n_lower - 1)
                };
                Some(ring * n_phi + j)
            }
            Domain::UnitSquare { n } => {
                let [a, b] = [f64::from(x[0]), f64::from(x[1])];
                if !((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)) {
                    return None;
                }
                let (fa, fb) = (a * n as f64, b * n as f64);
                let (i, j) = ((fa as usize).min(n - 1), (fb as usize).min(n - 1));
                let upper = (fa - i as f64) + (fb - j as f64) >= 1.0;
                Some(2 * (j * n + i) + upper as usize)
            }
            Domain::Discrete { count } => {
                let index = x[0];
                (index >= 0.0 && index.fract() == 0.0 && (index as usize) < count)
                    .then_some(index as usize)
            }
        }
    }

    /// The rings of a direction domain, bins `ring * sectors() ..` in order: (s_lo, s_hi,
    /// quadrature steps along s per `QUADRATURE`) with s = 1 - cos theta about +z.
    fn rings(&self) -> Vec<(f64, f64, usize)> {
        match *self {
            Domain::Sphere { n_cos, cos_min, .. } => {
                let d_cos = (1.0 - cos_min) / n_cos as f64;
                let mut rings: Vec<(f64, f64, usize)> = (0..n_cos)
                    .map(|i| {
                        let (lo, hi) =
                            (cos_min + d_cos * i as f64, cos_min + d_cos * (i + 1) as f64);
                        (1.0 - hi.min(1.0), 1.0 - lo, 1)
                    })
                    .collect();
                // The rest of the sphere as one ring, integrated as finely as the cap.
                if cos_min > -1.0 {
                    rings.push((1.0 - cos_min, 2.0, n_cos));
                }
                rings
            }
            Domain::Lobe {
                alpha,
                n_rings,
                n_lower,
                ..
            } => {
                let edge = |k: usize| lobe_ring_edge(alpha, k as f64 / n_rings as f64);
                let mut rings: Vec<(f64, f64, usize)> =
                    (0..n_rings).map(|k| (edge(k), edge(k + 1), 1)).collect();
                let d_s = 1.0 / n_lower as f64;
                rings.extend(
                    (0..n_lower).map(|k| (1.0 + d_s * k as f64, 1.0 + d_s * (k + 1) as f64, 1)),
                );
                rings
            }
            _ => Vec::new(),
        }
    }

    /// Bins per ring of a direction domain.
    fn sectors(&self) -> usize {
        match *self {
            Domain::Sphere { n_phi, .. } | Domain::Lobe { n_phi, .. } => n_phi,
            _ => 0,
        }
    }

    /// Quadrature points (in domain coordinates: (s = 1 - cos theta, phi) for directions) with
    /// their bin and weight (the measure of the domain they stand for: solid angle, area, or 1
    /// for an index).
    fn quadrature(&self) -> Vec<([f64; 2], usize, f64)> {
        let q = QUADRATURE;
        let mut points = Vec::new();
        match *self {
            Domain::Sphere { .. } | Domain::Lobe { .. } => {
                let n_phi = self.sectors();
                let d_phi = 2.0 * PI / n_phi as f64;
                for (ring, (s_lo, s_hi, steps)) in self.rings().into_iter().enumerate() {
                    let q_s = q * steps;
                    let d_s = (s_hi - s_lo) / q_s as f64;
                    let weight = d_s * d_phi / q as f64;
                    for j in 0..n_phi {
                        for k in 0..q_s {
                            for l in 0..q {
                                let s = s_lo + d_s * (k as f64 + 0.5);
                                let phi = d_phi * (j as f64 + (l as f64 + 0.5) / q as f64);
                                points.push(([s, phi], ring * n_phi + j, weight));
                            }
                        }
                    }
                }
            }
            Domain::UnitSquare { n } => {
                // Each half cell is cut into q^2 congruent triangles; their centroids are at
                // (i + 1/3, j + 1/3) / q (upright, i + j < q) and (i + 2/3, j + 2/3) / q
                // (inverted, i + j < q - 1) in the half cell's own (u, v) coordinates.
                let h = 1.0 / n as f64;
                let weight = 0.5 * h * h / (q * q) as f64;
                let mut local = Vec::new();
                for i in 0..q {
                    for j in 0..q - i {
                        local.push((
                            (i as f64 + 1.0 / 3.0) / q as f64,
                            (j as f64 + 1.0 / 3.0) / q as f64,
                        ));
                        if i + j + 1 < q {
                            local.push((
                                (i as f64 + 2.0 / 3.0) / q as f64,
                                (j as f64 + 2.0 / 3.0) / q as f64,
                            ));
                        }
                    }
                }
                for cj in 0..n {
                    for ci in 0..n {
                        let (x0, y0) = (ci as f64 * h, cj as f64 * h);
                        for &(u, v) in &local {
                            // lower: (x0, y0) + u (h, 0) + v (0, h); upper: the point reflected
                            // through the cell centre.
                            let lower = [x0 + u * h, y0 + v * h];
                            let upper = [x0 + h - u * h, y0 + h - v * h];
                            points.push((lower, 2 * (cj * n + ci), weight));
                            points.push((upper, 2 * (cj * n + ci) + 1, weight));
                        }
                    }
                }
            }
            Domain::Discrete { count } => {
                points.extend((0..count).map(|i| ([i as f64, 0.0], i, 1.0)));
            }
        }
        points
    }

    /// A quadrature point as the routine's value: a direction, a 2-D point or an index.
    fn value(&self, point: [f64; 2]) -> [f32; 4] {
        match self {
            Domain::Sphere { .. } | Domain::Lobe { .. } => {
                // (s, phi) with s = 1 - cos theta: sin^2 = s (2 - s) keeps its precision at the
                // pole, where cos theta in f32 has only a few values.
                let [s, phi] = point;
                let sin = (s * (2.0 - s)).max(0.0).sqrt();
                [
                    (sin * phi.cos()) as f32,
                    (sin * phi.sin()) as f32,
                    (1.0 - s) as f32,
                    0.0,
                ]
            }
            Domain::UnitSquare { .. } | Domain::Discrete { .. } => {
                [point[0] as f32, point[1] as f32, 0.0, 0.0]
            }
        }
    }
}

/// (s = 1 - cos theta, phi in [0, 2 pi)) of a unit direction about +z; None when it is not unit
/// length. s from the sine, (a^2 + b^2) / (1 + cos), above the equator: exact where the f32
/// cosine of a narrow lobe's samples has only a few distinct values below 1.
fn sphere_coordinates(x: [f32; 4]) -> Option<(f64, f64)> {
    let [a, b, c, _] = x.map(f64::from);
    let length = (a * a + b * b + c * c).sqrt();
    let length_error = (length - 1.0).abs();
    if length_error.is_nan() || length_error > 1e-4 {
        return None;
    }
    let (a, b, c) = (a / length, b / length, c / length);
    let s = if c > 0.0 {
        (a * a + b * b) / (1.0 + c)
    } else {
        1.0 - c.max(-1.0)
    };
    Some((s, b.atan2(a).rem_euclid(2.0 * PI)))
}

/// The GGX slope CDF u = tan^2 / (alpha^2 + tan^2) = sin^2 / (alpha^2 cos^2 + sin^2) at
/// s = 1 - cos theta < 1: the share of D(h) cos theta_h within theta (Walter et al. 2007
/// eq. 33 integrated).
fn lobe_slope_cdf(alpha: f64, s: f64) -> f64 {
    let (sin2, cos) = (s * (2.0 - s), 1.0 - s);
    sin2 / (alpha * alpha * cos * cos + sin2)
}

/// The inverse of `lobe_slope_cdf`: s = 1 - cos theta where the slope CDF is u, from
/// tan^2 = alpha^2 u / (1 - u): sin^2 = alpha^2 u / (1 - u + alpha^2 u), s = sin^2 / (1 + cos).
fn lobe_ring_edge(alpha: f64, u: f64) -> f64 {
    if u >= 1.0 {
        return 1.0;
    }
    let a2 = alpha * alpha;
    let sin2 = a2 * u / (1.0 - u + a2 * u);
    let cos = ((1.0 - u) / (1.0 - u + a2 * u)).sqrt();
    sin2 / (1.0 + cos)
}

/// How a routine's values map to the domain: as they are, or world points of a triangle
/// `p0 + b1 e1 + b2 e2` binned by their barycentrics (b1, b2) (pdf_a times the Jacobian
/// `|e1 x e2|` is the density in d b1 d b2).
#[derive(Clone, Copy, Debug)]
enum Coordinates {
    Native,
    Barycentric {
        p0: Vec3,
        e1: Vec3,
        e2: Vec3,
    },
    /// Points (x, y) of the unit disc binned by (r^2, phi / 2 pi), which maps the disc onto the
    /// unit square with constant Jacobian: d A = pi d(r^2) d(phi / 2 pi).
    Disc,
}

impl Coordinates {
    fn domain_point(&self, x: [f32; 4]) -> [f32; 4] {
        match *self {
            Coordinates::Native => x,
            Coordinates::Barycentric { p0, e1, e2 } => {
                // Least squares on the triangle's plane (the Gram system of e1, e2).
                let d = Vec3::new(x[0], x[1], x[2]) - p0;
                let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                let (r1, r2) = (d.dot(e1), d.dot(e2));
                let det = a * c - b * b;
                [(c * r1 - b * r2) / det, (a * r2 - b * r1) / det, 0.0, 0.0]
            }
            Coordinates::Disc => {
                let [a, b] = [f64::from(x[0]), f64::from(x[1])];
                let turn = b.atan2(a).rem_euclid(2.0 * PI) / (2.0 * PI);
                [(a * a + b * b) as f32, turn.min(1.0) as f32, 0.0, 0.0]
            }
        }
    }

    fn routine_value(&self, x: [f32; 4]) -> [f32; 4] {
        match *self {
            Coordinates::Native => x,
            Coordinates::Barycentric { p0, e1, e2 } => {
                let p = p0 + e1 * x[0] + e2 * x[1];
                [p.x, p.y, p.z, 0.0]
            }
            Coordinates::Disc => {
                let (r, phi) = (f64::from(x[0]).sqrt(), 2.0 * PI * f64::from(x[1]));
                [(r * phi.cos()) as f32, (r * phi.sin()) as f32, 0.0, 0.0]
            }
        }
    }

    /// The factor from the routine's pdf to the density over the domain at domain point `x`.
    /// A pdf_a lives on its triangle: outside it (the square's upper corner) the density is 0.
    fn jacobian(&self, x: [f32; 4]) -> f64 {
        match *self {
            Coordinates::Native => 1.0,
            Coordinates::Barycentric { e1, e2, .. } => {
                let on_triangle = x[0] >= 0.0 && x[1] >= 0.0 && x[0] + x[1] <= 1.0;
                if on_triangle {
                    e1.cross(e2).length() as f64
                } else {
                    0.0
                }
            }
            Coordinates::Disc => PI,
        }
    }
}

#[derive(Debug)]
struct ChiSquare {
    statistic: f64,
    dof: usize,
    p_value: f64,
    /// The pdf integrated over the whole domain.
    integral: f64,
    /// Samples outside the domain.
    outside: usize,
    /// Samples in bins whose probability is exactly 0 (for a discrete domain: an index that
    /// must never be drawn).
    in_zero_bins: u64,
    /// Points at which the pdf was evaluated to integrate it over the bins.
    evaluations: usize,
    /// Quadrature cells that did not converge (`integrate_bins`).
    unconverged: usize,
    /// The quadrature's error estimate (`BinIntegrals::error`).
    quadrature_error: f64,
}

impl ChiSquare {
    fn passes(&self) -> bool {
        self.outside == 0
            && self.quadrature_error <= QUADRATURE_TOLERANCE
            && (self.integral - 1.0).abs() <= INTEGRAL_TOLERANCE
            && self.p_value >= SIGNIFICANCE
    }
}

/// Pearson's test of `samples` against bin probabilities `probability` (the pdf integrated over
/// each bin), merging the least likely bins until every merged cell expects `MIN_EXPECTED`.
fn chi_square(domain: &Domain, samples: &[[f32; 4]], probability: &[f64]) -> ChiSquare {
    let mut observed = vec![0u64; domain.bin_count()];
    let mut outside = 0;
    for s in samples {
        match domain.bin_of(*s) {
            Some(bin) => observed[bin] += 1,
            None => outside += 1,
        }
    }
    let n = samples.len() as f64;
    let mut order: Vec<usize> = (0..probability.len()).collect();
    order.sort_by(|a, b| probability[*a].total_cmp(&probability[*b]));
    let mut cells: Vec<(f64, f64)> = Vec::new(); // (observed, expected)
    let mut pool = (0.0, 0.0);
    for bin in order {
        pool.0 += observed[bin] as f64;
        pool.1 += n * probability[bin];
        if pool.1 >= MIN_EXPECTED {
            cells.push(pool);
            pool = (0.0, 0.0);
        }
    }
    match cells.last_mut() {
        Some(last) => {
            last.0 += pool.0;
            last.1 += pool.1;
        }
        None => cells.push(pool),
    }
    let statistic: f64 = cells
        .iter()
        .map(|(o, e)| {
            if *e > 0.0 {
                (o - e) * (o - e) / e
            } else if *o > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        })
        .sum();
    let dof = cells.len().saturating_sub(1).max(1);
    ChiSquare {
        statistic,
        dof,
        p_value: chi_square_survival(statistic, dof as f64),
        integral: probability.iter().sum(),
        outside,
        in_zero_bins: observed
            .iter()
            .zip(probability)
            .filter(|(_, p)| **p == 0.0)
            .map(|(o, _)| o)
            .sum(),
        evaluations: 0,
        unconverged: 0,
        quadrature_error: 0.0,
    }
}

/// Pearson's test of `samples` against the bins' integrals of `integrate_bins`.
fn chi_square_against(domain: &Domain, samples: &[[f32; 4]], bins: &BinIntegrals) -> ChiSquare {
    ChiSquare {
        evaluations: bins.evaluations,
        unconverged: bins.unconverged,
        quadrature_error: bins.error,
        ..chi_square(domain, samples, &bins.probability)
    }
}

/// The bins' probabilities from the pdf at every quadrature point (`pdf[k]` at point k).
fn bin_probabilities(
    domain: &Domain,
    quadrature: &[([f64; 2], usize, f64)],
    pdf: &[f64],
) -> Vec<f64> {
    let mut probability = vec![0.0; domain.bin_count()];
    for ((_, bin, weight), p) in quadrature.iter().zip(pdf) {
        probability[*bin] += weight * p;
    }
    probability
}

/// 5-point Gauss-Lobatto rule on [0, 1] (nodes 0, (1 -+ sqrt(3/7)) / 2, 1/2, 1; weights
/// 1/20, 49/180, 16/45; exact to degree 7). The end points make the halving below see a jump of
/// the pdf anywhere in a cell: Gauss-Legendre nodes miss one near a cell's end, and for a jump
/// near the middle the whole and its halves agree by symmetry (a texel row edge of the
/// environment map was integrated 0.7% wrong in a bin that way, the estimate saying 1e-17).
const LOBATTO_5: [(f64, f64); 5] = [
    (0.0, 0.05),
    (0.172_673_164_646_011_43, 0.272_222_222_222_222_2),
    (0.5, 0.355_555_555_555_555_56),
    (0.827_326_835_353_988_6, 0.272_222_222_222_222_2),
    (1.0, 0.05),
];
/// Rule points per cell.
const CELL_POINTS: usize = LOBATTO_5.len() * LOBATTO_5.len();
/// A cell of a direction bin is halved (in s or in phi, where the halves disagree more with the
/// whole) until its rule agrees with the sums of both pairs of halves within this share
/// of max(its integral, its solid angle / 4 pi): relative where the pdf is larger than uniform,
/// absolute in the tails.
const CELL_TOLERANCE: f64 = 1e-5;
/// ... or within this much probability outright: cells across a jump of the pdf (the reflected
/// lobe's h.z = 0 edge, which no bin edge follows) converge in absolute, never in relative
/// terms. What such cells may still miss is summed in `BinIntegrals::error`.
const CELL_FLOOR: f64 = 1e-10;
/// The quadrature's summed error estimate that a test tolerates (a tenth of what the integral
/// may be off; 100 of the 2^20 samples, against sampling noise of sqrt(n p) in every bin).
/// Cells that stop converging (f32 noise of a pdf, e.g. the reflected lobe's half vector
/// w_o + w_i at grazing) count here with their last |halves - whole|.
const QUADRATURE_TOLERANCE: f64 = 1e-4;
/// Halvings per cell at most (2^-24 of a bin's width in each of s and phi).
const MAX_DEPTH: usize = 48;
/// Past this many open cells the adaptive quadrature stops halving and takes what it has, its
/// open cells' |halves - whole| added to the error estimate (the test fails if that is too
/// large); it bounds the memory of a round (2^16 halves of 25 points).
const MAX_OPEN_CELLS: usize = 1 << 15;

/// A rectangle of (s, phi) inside one bin of a direction domain.
#[derive(Clone, Copy, Debug)]
struct Cell {
    bin: usize,
    s: [f64; 2],
    phi: [f64; 2],
}

impl Cell {
    /// The 5 x 5 Gauss-Lobatto points (s, phi) with their weights (solid angle, ds dphi).
    fn points(&self) -> impl Iterator<Item = ([f64; 2], f64)> + '_ {
        let (ds, dphi) = (self.s[1] - self.s[0], self.phi[1] - self.phi[0]);
        LOBATTO_5.iter().flat_map(move |(x, wx)| {
            LOBATTO_5.iter().map(move |(y, wy)| {
                (
                    [self.s[0] + ds * x, self.phi[0] + dphi * y],
                    ds * dphi * wx * wy,
                )
            })
        })
    }

    /// The two halves of the cell: split in s, then split in phi.
    fn halves(&self) -> [Cell; 4] {
        let (s_mid, phi_mid) = (
            0.5 * (self.s[0] + self.s[1]),
            0.5 * (self.phi[0] + self.phi[1]),
        );
        let cell = |s: [f64; 2], phi: [f64; 2]| Cell {
            bin: self.bin,
            s,
            phi,
        };
        [
            cell([self.s[0], s_mid], self.phi),
            cell([s_mid, self.s[1]], self.phi),
            cell(self.s, [self.phi[0], phi_mid]),
            cell(self.s, [phi_mid, self.phi[1]]),
        ]
    }

    fn solid_angle(&self) -> f64 {
        (self.s[1] - self.s[0]) * (self.phi[1] - self.phi[0])
    }
}

/// The pdf integrated over each bin, and what it took.
#[derive(Debug)]
struct BinIntegrals {
    probability: Vec<f64>,
    /// Points at which the pdf was evaluated.
    evaluations: usize,
    /// Cells accepted without converging (at `MAX_DEPTH` or past `MAX_OPEN_CELLS`).
    unconverged: usize,
    /// The accepted cells' |halves - whole| summed: an upper estimate of the quadrature's
    /// error in probability.
    error: f64,
}

/// The bins' probabilities of `domain` from `density`, which gives the pdf over the domain at a
/// batch of domain points. Directions: adaptive Gauss-Lobatto quadrature per bin (a narrow
/// lobe's peak, a kink where the pdf is clipped, a jump, are refined until the bin's integral
/// converges); the square and indices: the fixed rule of `Domain::quadrature` (exact for the
/// piecewise-polynomial pdfs there).
fn integrate_bins(
    domain: &Domain,
    mut density: impl FnMut(&[[f64; 2]]) -> Vec<f64>,
) -> BinIntegrals {
    let mut probability = vec![0.0; domain.bin_count()];
    let rings = domain.rings();
    if rings.is_empty() {
        let quadrature = domain.quadrature();
        let points: Vec<[f64; 2]> = quadrature.iter().map(|(p, _, _)| *p).collect();
        let pdf = density(&points);
        return BinIntegrals {
            probability: bin_probabilities(domain, &quadrature, &pdf),
            evaluations: points.len(),
            unconverged: 0,
            error: 0.0,
        };
    }
    let n_phi = domain.sectors();
    let d_phi = 2.0 * PI / n_phi as f64;
    let mut evaluations = 0;
    let mut integrate = |cells: &[Cell]| -> Vec<f64> {
        let mut points = Vec::with_capacity(cells.len() * CELL_POINTS);
        let mut weights = Vec::with_capacity(cells.len() * CELL_POINTS);
        for cell in cells {
            for (p, w) in cell.points() {
                points.push(p);
                weights.push(w);
            }
        }
        evaluations += points.len();
        let pdf = density(&points);
        pdf.chunks(CELL_POINTS)
            .zip(weights.chunks(CELL_POINTS))
            .map(|(p, w)| p.iter().zip(w).map(|(p, w)| p * w).sum())
            .collect()
    };
    // The first cells: each ring cut at s doubling from its inner edge (from 2^-10 of its outer
    // edge for the ring about the axis), so that no cell is wider in s than its distance from
    // the axis, where the domains put a lobe's peak: every cell's rule sees the pdf at
    // the scale it varies on there, and halving finds the rest.
    let mut open: Vec<Cell> = Vec::new();
    for (ring, (s_lo, s_hi, _)) in rings.into_iter().enumerate() {
        let mut edges = vec![s_lo];
        let mut s = if s_lo > 0.0 {
            2.0 * s_lo
        } else {
            s_hi / 1024.0
        };
        while s < s_hi {
            edges.push(s);
            s *= 2.0;
        }
        edges.push(s_hi);
        for pair in edges.windows(2) {
            for j in 0..n_phi {
                open.push(Cell {
                    bin: ring * n_phi + j,
                    s: [pair[0], pair[1]],
                    phi: [d_phi * j as f64, d_phi * (j + 1) as f64],
                });
            }
        }
    }
    let mut estimates = integrate(&open);
    let (mut unconverged, mut error) = (0, 0.0);
    for depth in 0..=MAX_DEPTH {
        if open.is_empty() {
            break;
        }
        let halves: Vec<Cell> = open.iter().flat_map(|c| c.halves()).collect();
        let half_estimates = integrate(&halves);
        let give_up = depth == MAX_DEPTH || halves.len() > 2 * MAX_OPEN_CELLS;
        let (mut next, mut next_estimates) = (Vec::new(), Vec::new());
        for (k, (cell, parent)) in open.iter().zip(&estimates).enumerate() {
            let e = &half_estimates[4 * k..4 * k + 4];
            let (by_s, by_phi) = (e[0] + e[1], e[2] + e[3]);
            let (error_s, error_phi) = ((by_s - parent).abs(), (by_phi - parent).abs());
            let scale = by_s.abs().max(cell.solid_angle() / (4.0 * PI));
            let cell_error = error_s.max(error_phi);
            if cell_error <= (CELL_TOLERANCE * scale).max(CELL_FLOOR) {
                probability[cell.bin] += by_s;
                error += cell_error;
            } else if give_up {
                probability[cell.bin] += by_s;
                error += cell_error;
                unconverged += 1;
            } else {
                // Halve where the pdf changes most.
                let pick = if error_s >= error_phi { 0 } else { 2 };
                next.extend_from_slice(&halves[4 * k + pick..4 * k + pick + 2]);
                next_estimates.extend_from_slice(&e[pick..pick + 2]);
            }
        }
        open = next;
        estimates = next_estimates;
    }
    BinIntegrals {
        probability,
        evaluations,
        unconverged,
        error,
    }
}

// ---- the device side ----

/// Routine numbers of shaders/tests/sampling_test.comp.
#[derive(Clone, Copy, Debug)]
enum Routine {
    CosineHemisphere = 0,
    UniformSphere = 1,
    TriangleBarycentrics = 2,
    TriangleLight = 3,
    SelectLight = 4,
    UniformHemisphereAsCosine = 5,
    RngNext2 = 6,
    GgxVndf = 7,
    GgxVndfReflected = 8,
    GltfBrdf = 9,
    RoughDielectric = 10,
    SpotCone = 11,
    UniformDisc = 12,
    ConcentricDisc = 13,
    LensPoints = 14,
    BoundingDisc = 15,
    EnvironmentUv = 16,
    EnvironmentDirection = 17,
    GgxVndfWrongAlpha = 18,
}

impl Routine {
    /// Routines that read the environment map (the kernel specialized for it).
    fn reads_environment(self) -> bool {
        matches!(self, Routine::EnvironmentUv | Routine::EnvironmentDirection)
    }
}

const MODE_SAMPLE: u32 = 0;
const MODE_PDF: u32 = 1;
const PARAMS: usize = 2;
const WORKGROUP: u32 = 64;

/// The kernel's buffers: frame and lights (light routines), the environment map and its CDF
/// (environment routines), parameters + query points in, values out, bound at the renderer's
/// binding numbers (shaders/lib/bindings.glsl).
struct Harness<'a> {
    ctx: &'a GpuContext,
    bindings: DescriptorBindings,
    buffers: Vec<GpuBuffer>,
}

const MAX_VALUES: usize = 1 << 20;

impl<'a> Harness<'a> {
    fn new(ctx: &'a GpuContext, environment: &EnvironmentMap) -> Harness<'a> {
        let bindings = common::kernel_bindings(ctx);
        let lights = test_lights();
        let sky = environment_data(environment);
        let mut frame = FrameConstants::zeroed();
        frame.light_count = lights.len() as u32;
        [frame.environment_map_width, frame.environment_map_height] = sky.environment_map_size;
        let frame_buffer = ctx
            .create_storage_buffer(
                "sampling test frame",
                std::mem::size_of::<FrameConstants>() as u64,
            )
            .expect("frame buffer");
        ctx.upload(&frame_buffer, 0, bytemuck::bytes_of(&frame))
            .expect("frame upload");
        let light_buffer = ctx
            .create_storage_buffer(
                "sampling test lights",
                std::mem::size_of_val(&lights[..]) as u64,
            )
            .expect("light buffer");
        ctx.upload(&light_buffer, 0, bytemuck::cast_slice(&lights))
            .expect("light upload");
        let sky_texels = ctx
            .create_storage_buffer(
                "sampling test environment",
                std::mem::size_of_val(&sky.environment_texels[..]) as u64,
            )
            .expect("environment buffer");
        ctx.upload(
            &sky_texels,
            0,
            bytemuck::cast_slice(&sky.environment_texels),
        )
        .expect("environment upload");
        let sky_cdf = ctx
            .create_storage_buffer(
                "sampling test environment CDF",
                std::mem::size_of_val(&sky.environment_cdf[..]) as u64,
            )
            .expect("environment CDF buffer");
        ctx.upload(&sky_cdf, 0, bytemuck::cast_slice(&sky.environment_cdf))
            .expect("environment CDF upload");
        let input = ctx
            .create_storage_buffer("sampling test input", ((PARAMS + MAX_VALUES) * 16) as u64)
            .expect("input buffer");
        let output = ctx
            .create_storage_buffer("sampling test output", (MAX_VALUES * 16) as u64)
            .expect("output buffer");
        bindings.bind_buffer(
            ctx,
            BINDING_FRAME,
            vk::DescriptorType::STORAGE_BUFFER,
            &frame_buffer,
        );
        bindings.bind_buffer(
            ctx,
            BINDING_LIGHTS,
            vk::DescriptorType::STORAGE_BUFFER,
            &light_buffer,
        );
        bindings.bind_buffer(
            ctx,
            BINDING_ERROR_OUTPUT,
            vk::DescriptorType::STORAGE_BUFFER,
            &input,
        );
        bindings.bind_buffer(
            ctx,
            BINDING_OUTPUT,
            vk::DescriptorType::STORAGE_BUFFER,
            &output,
        );
        bindings.bind_buffer(
            ctx,
            BINDING_ENVIRONMENT_TEXELS,
            vk::DescriptorType::STORAGE_BUFFER,
            &sky_texels,
        );
        bindings.bind_buffer(
            ctx,
            BINDING_ENVIRONMENT_CDF,
            vk::DescriptorType::STORAGE_BUFFER,
            &sky_cdf,
        );
        Harness {
            ctx,
            bindings,
            buffers: vec![
                frame_buffer,
                light_buffer,
                input,
                output,
                sky_texels,
                sky_cdf,
            ],
        }
    }

    /// Runs the kernel for `routine` over `count` invocations (samples, or the pdf at `points`).
    fn run(
        &self,
        routine: Routine,
        mode: u32,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
        count: usize,
    ) -> Vec<[f32; 4]> {
        let pipeline = self.pipeline(routine);
        let values = self.run_with(&pipeline, mode, params, points, count);
        pipeline.destroy(self.ctx);
        values
    }

    /// The routine's pdf at `points`, in batches of at most `MAX_VALUES`.
    fn pdf_at(
        &self,
        pipeline: &ComputePipeline,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
    ) -> Vec<f32> {
        points
            .chunks(MAX_VALUES)
            .flat_map(|batch| {
                self.run_with(pipeline, MODE_PDF, params, batch, batch.len())
                    .into_iter()
                    .map(|v| v[0])
            })
            .collect()
    }

    /// The kernel specialized for `routine`.
    fn pipeline(&self, routine: Routine) -> ComputePipeline {
        ComputePipeline::new(
            self.ctx,
            &self.bindings,
            "sampling_test",
            sppm::shaders::SAMPLING_TEST,
            WORKGROUP,
            &[
                (SPEC_WORKGROUP_SIZE, WORKGROUP),
                (SPEC_SAMPLING_ROUTINE, routine as u32),
                (
                    SPEC_ENVIRONMENT,
                    if routine.reads_environment() {
                        ENVIRONMENT_MAP
                    } else {
                        ENVIRONMENT_CONSTANT
                    },
                ),
            ],
        )
        .expect("sampling_test pipeline")
    }

    fn run_with(
        &self,
        pipeline: &ComputePipeline,
        mode: u32,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
        count: usize,
    ) -> Vec<[f32; 4]> {
        assert!(count <= MAX_VALUES && points.len() <= MAX_VALUES);
        let (input, output) = (&self.buffers[2], &self.buffers[3]);
        let mut values: Vec<[f32; 4]> = params.to_vec();
        values.extend_from_slice(points);
        self.ctx
            .upload(input, 0, bytemuck::cast_slice(&values))
            .expect("input upload");
        let push = PushConstants {
            iteration: SEED,
            phase: mode,
            emitted_lo: count as u32,
            ..PushConstants::default()
        };
        self.ctx
            .submit_and_wait("sampling_test", |rec| {
                rec.barrier();
                rec.dispatch(
                    pipeline,
                    &self.bindings,
                    bytemuck::bytes_of(&push),
                    pipeline.groups_for(count as u32),
                    None,
                );
            })
            .expect("sampling_test dispatch");
        let bytes = self.ctx.download(output).expect("output download");
        bytemuck::cast_slice::<u8, [f32; 4]>(&bytes[..count * 16]).to_vec()
    }

    /// Samples `routine` and tests them against its GLSL pdf over `domain`.
    fn check(
        &self,
        routine: Routine,
        params: [[f32; 4]; PARAMS],
        domain: Domain,
        coordinates: Coordinates,
    ) -> ChiSquare {
        let samples: Vec<[f32; 4]> = self
            .run(routine, MODE_SAMPLE, params, &[], SAMPLES as usize)
            .into_iter()
            .map(|s| coordinates.domain_point(s))
            .collect();
        let pipeline = self.pipeline(routine);
        let bins = integrate_bins(&domain, |batch| {
            let values: Vec<[f32; 4]> = batch.iter().map(|p| domain.value(*p)).collect();
            let points: Vec<[f32; 4]> = values
                .iter()
                .map(|v| coordinates.routine_value(*v))
                .collect();
            self.pdf_at(&pipeline, params, &points)
                .iter()
                .zip(&values)
                .map(|(p, x)| f64::from(*p) * coordinates.jacobian(*x))
                .collect()
        });
        pipeline.destroy(self.ctx);
        chi_square_against(&domain, &samples, &bins)
    }

    fn destroy(self) {
        self.bindings.destroy(self.ctx);
        for b in self.buffers {
            self.ctx.destroy_buffer(b);
        }
    }
}

/// Three emissive triangles of different areas and radiances and three point lights (one
/// without power, between the other two), imported from glTF and flattened by the renderer's
/// own `SceneData` (its fixed-point power CDF).
fn test_lights() -> Vec<GpuLight> {
    SceneData::new(&test_scene()).expect("scene data").lights
}

/// The environment map's texels, CDF and size as the renderer's `SceneData` builds them (the
/// test scene with `map` as its sky, strength 1).
fn environment_data(map: &EnvironmentMap) -> SceneData {
    let mut scene = test_scene();
    scene.environment = Some(Environment {
        radiance: Vec3::ONE,
        map: Some(map.clone()),
    });
    let data = SceneData::new(&scene).expect("scene data with a sky");
    assert_eq!(data.environment_map_size, [map.width, map.height]);
    data
}

/// A 16 x 8 sky: a gradient over rows and columns in three different channel ratios, and one
/// texel 40 times brighter (row 2, column 5).
fn test_sky() -> EnvironmentMap {
    let (width, height) = (16, 8);
    let texels = (0..height)
        .flat_map(|row| {
            (0..width).map(move |column| {
                let g = 0.2 + 0.05 * column as f32 + 0.1 * row as f32;
                let bright = if (row, column) == (2, 5) { 40.0 } else { 1.0 };
                [g * bright, 0.5 * g * bright, 2.0 * g * bright]
            })
        })
        .collect();
    EnvironmentMap {
        width,
        height,
        texels,
    }
}

fn test_scene() -> Scene {
    let triangles: [[f32; 9]; 3] = [
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.3, 0.0, 0.8],
        [2.0, 0.0, 0.0, 2.2, 0.1, 0.0, 2.0, 0.1, 0.3],
        [0.0, 1.0, 2.0, 2.0, 1.0, 2.0, 0.0, 1.0, 3.5],
    ];
    let strengths = [1.0, 20.0, 0.05];
    let bytes: Vec<u8> = triangles
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let accessors: Vec<serde_json::Value> = triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (lo, hi) = (0..3).fold(([f32::MAX; 3], [f32::MIN; 3]), |(mut lo, mut hi), v| {
                for c in 0..3 {
                    lo[c] = lo[c].min(t[3 * v + c]);
                    hi[c] = hi[c].max(t[3 * v + c]);
                }
                (lo, hi)
            });
            serde_json::json!({"bufferView": 0, "byteOffset": 36 * i, "componentType": 5126,
                "count": 3, "type": "VEC3", "min": lo, "max": hi})
        })
        .collect();
    let materials: Vec<serde_json::Value> = strengths
        .iter()
        .map(|k| {
            serde_json::json!({"emissiveFactor": [1.0, 1.0, 1.0],
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 1.0},
                "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": k}}})
        })
        .collect();
    let meshes: Vec<serde_json::Value> = (0..3)
        .map(
            |i| serde_json::json!({"primitives": [{"attributes": {"POSITION": i}, "material": i}]}),
        )
        .collect();
    let lights = [
        ("p", [0.3, 0.1, 0.2], 1.0),
        ("dark", [1.0; 3], 0.0),
        ("q", [1.0; 3], 2.0),
    ];
    let mut nodes: Vec<serde_json::Value> =
        (0..3).map(|i| serde_json::json!({"mesh": i})).collect();
    for (i, _) in lights.iter().enumerate() {
        nodes.push(serde_json::json!({"translation": [i as f32, 2.0, 0.0],
            "extensions": {"KHR_lights_punctual": {"light": i}}}));
    }
    nodes.push(serde_json::json!({"camera": 0, "translation": [0.0, 1.0, 5.0]}));
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
        "extensions": {"KHR_lights_punctual": {"lights": lights.iter().map(|(name, color, intensity)| {
            serde_json::json!({"name": name, "type": "point", "color": color, "intensity": intensity})
        }).collect::<Vec<_>>()}},
        "buffers": [{"byteLength": bytes.len(), "uri": format!("data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bytes))}],
        "bufferViews": [{"buffer": 0, "byteLength": bytes.len()}],
        "accessors": accessors,
        "materials": materials,
        "meshes": meshes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.01}}],
        "nodes": nodes,
        "scenes": [{"nodes": (0..7).collect::<Vec<_>>()}],
        "scene": 0,
    });
    // One folder per call: tests run in parallel threads of one process.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = common::TempDir::new(&format!("lights-{call}"));
    let path = dir.path("lights.gltf");
    std::fs::write(&path, gltf.to_string()).expect("temp file");
    let scene = Scene::load(&path, None).expect("the light scene imports");
    assert_eq!(scene.point_lights.len(), 3);
    assert_eq!(scene.emissive_triangle_count(), 3);
    scene
}

fn check_on_device(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
) -> Option<ChiSquare> {
    check_with_sky(routine, params, domain, coordinates, &test_sky())
}

fn check_with_sky(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
    sky: &EnvironmentMap,
) -> Option<ChiSquare> {
    let ctx = common::device()?;
    let harness = Harness::new(&ctx, sky);
    let result = harness.check(routine, params, domain, coordinates);
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
    eprintln!("{routine:?}: {result:?}");
    Some(result)
}

/// `check_on_device`, then `assert_passes` (nothing to check without a device outside CI).
fn check_passes(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
) {
    if let Some(r) = check_on_device(routine, params, domain, coordinates) {
        assert_passes(routine, &r);
    }
}

fn assert_passes(routine: Routine, result: &ChiSquare) {
    assert!(
        result.passes(),
        "{routine:?} fails its chi-square test: {result:?}"
    );
}

const SPHERE: Domain = Domain::Sphere {
    n_cos: 16,
    n_phi: 32,
    cos_min: -1.0,
};
/// 16 x 16 cells on the 18-degree cap about +z, one ring beyond.
const CAP: Domain = Domain::Sphere {
    n_cos: 16,
    n_phi: 16,
    cos_min: 0.95,
};
const SQUARE: Domain = Domain::UnitSquare { n: 16 };

fn direction(x: f32, y: f32, z: f32) -> [f32; 4] {
    let v = Vec3::new(x, y, z).normalize();
    [v.x, v.y, v.z, 0.0]
}

#[test]
fn cosine_hemisphere_about_z_matches_its_pdf() {
    let params = [direction(0.0, 0.0, 1.0), [0.0; 4]];
    check_passes(
        Routine::CosineHemisphere,
        params,
        SPHERE,
        Coordinates::Native,
    );
}

/// A tilted normal exercises the orthonormal basis (make_basis) too.
#[test]
fn cosine_hemisphere_about_a_tilted_normal_matches_its_pdf() {
    for n in [direction(0.3, -0.5, 0.8), direction(-0.6, 0.1, -0.79)] {
        check_passes(
            Routine::CosineHemisphere,
            [n, [0.0; 4]],
            SPHERE,
            Coordinates::Native,
        );
    }
}

#[test]
fn uniform_sphere_matches_its_pdf() {
    check_passes(
        Routine::UniformSphere,
        [[0.0; 4]; PARAMS],
        SPHERE,
        Coordinates::Native,
    );
}

#[test]
fn triangle_barycentrics_are_uniform_over_the_triangle() {
    check_passes(
        Routine::TriangleBarycentrics,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Native,
    );
}

/// The random numbers every sampler starts from: rng_next2 uniform on the unit square.
#[test]
fn rng_pairs_are_uniform_on_the_unit_square() {
    let params = [[0.0; 4]; PARAMS];
    check_passes(Routine::RngNext2, params, SQUARE, Coordinates::Native);
}

/// Points on an emissive triangle (sample_triangle_light), binned by their barycentrics.
#[test]
fn triangle_light_points_match_one_over_area() {
    let lights = test_lights();
    let light = lights
        .iter()
        .position(|l| l.kind == LIGHT_TRIANGLE)
        .expect("a triangle light");
    let l = &lights[light];
    let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
    let coordinates = Coordinates::Barycentric {
        p0: v(l.position),
        e1: v(l.edge1),
        e2: v(l.edge2),
    };
    let params = [[light as f32, 0.0, 0.0, 0.0], [0.0; 4]];
    check_passes(Routine::TriangleLight, params, SQUARE, coordinates);
}

/// select_light against the stated probabilities (GpuLight.photon_pdf), which must be the
/// lights' shares of the power (pi A mean(Le), 4 pi mean(I)) and sum to 1; a light without
/// power (an empty interval) is never selected.
#[test]
fn light_selection_follows_the_stated_power_probabilities() {
    let lights = test_lights();
    let mean = |v: [f32; 4]| (f64::from(v[0]) + f64::from(v[1]) + f64::from(v[2])) / 3.0;
    let powers: Vec<f64> = lights
        .iter()
        .map(|l| match l.kind {
            LIGHT_POINT => 4.0 * PI * mean(l.emission),
            _ => PI * f64::from(l.area) * mean(l.emission),
        })
        .collect();
    let total: f64 = powers.iter().sum();
    for (l, power) in lights.iter().zip(&powers) {
        let stated = f64::from(l.photon_pdf);
        assert!(
            (stated - power / total).abs() <= 1e-6 * (power / total) + 2.0 / 4294967296.0,
            "stated probability {stated}, power share {}",
            power / total
        );
    }
    let domain = Domain::Discrete {
        count: lights.len(),
    };
    if let Some(r) = check_on_device(
        Routine::SelectLight,
        [[0.0; 4]; PARAMS],
        domain,
        Coordinates::Native,
    ) {
        assert_passes(Routine::SelectLight, &r);
        assert_eq!(
            r.in_zero_bins, 0,
            "a light without power was selected: {r:?}"
        );
    }
}

/// The CDF select_light searches (0.32 fixed point starts in GpuLight.photon_cdf_start) splits
/// the 2^32 values of `u` into intervals whose widths are the stated probabilities (photon_pdf,
/// to f32 rounding): so the stated probability is the true one, down to the 2^-32 steps the
/// chi-square test above cannot resolve.
#[test]
fn light_cdf_intervals_are_as_wide_as_the_stated_probabilities() {
    let lights = test_lights();
    let starts: Vec<u64> = lights
        .iter()
        .map(|l| u64::from(l.photon_cdf_start))
        .collect();
    assert_eq!(starts[0], 0, "the first interval starts at {}", starts[0]);
    for (i, l) in lights.iter().enumerate() {
        let end = starts.get(i + 1).copied().unwrap_or(1 << 32);
        assert!(end >= starts[i], "light {i}: the CDF decreases");
        let width = (end - starts[i]) as f64;
        let stated = f64::from(l.photon_pdf) * 4294967296.0;
        assert!(
            (stated - width).abs() <= width * f64::from(f32::EPSILON),
            "light {i}: selected for {width} of the 2^32 values of u, stated {stated}"
        );
    }
}

/// The harness on the device catches a wrong sampler: uniform hemisphere samples tested
/// against the cosine pdf.
#[test]
fn uniform_hemisphere_fails_against_the_cosine_pdf_on_the_device() {
    let params = [direction(0.3, -0.5, 0.8), [0.0; 4]];
    if let Some(r) = check_on_device(
        Routine::UniformHemisphereAsCosine,
        params,
        SPHERE,
        Coordinates::Native,
    ) {
        assert!(
            !r.passes(),
            "a uniform hemisphere passed as cosine-weighted: {r:?}"
        );
        assert!(r.p_value < 1e-12, "{r:?}");
    }
}

// ---- glossy materials, spot and infinite lights, the lens ----

/// The bins of a GGX lobe of roughness `alpha` about +z (`Domain::Lobe`): 16 rings equal in
/// the slope CDF above the horizon, 4 below, 16 sectors.
fn ggx_lobe(alpha: f64) -> Domain {
    Domain::Lobe {
        alpha,
        n_rings: 16,
        n_lower: 4,
        n_phi: 16,
    }
}

/// GGX D(h) in f64 (Walter et al. 2007 eq. 33), with 1 - cos^2 as the sine of the unit h.
fn ggx_d_f64(h: [f64; 3], alpha: f64) -> f64 {
    if h[2] <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = a2 * h[2] * h[2] + h[0] * h[0] + h[1] * h[1];
    a2 / (PI * d * d)
}

/// Heitz 2018 eq. 3 in f64: D_{w_o}(h) = G1(w_o) max(0, w_o . h) D(h) / w_o.z, with Smith's
/// G1 = 1 / (1 + Lambda) (Heitz 2014 eqs. 43, 86).
fn ggx_vndf_pdf_f64(w_o: [f64; 3], h: [f64; 3], alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let lambda = ((a2 + (1.0 - a2) * w_o[2] * w_o[2]).sqrt() / w_o[2] - 1.0) * 0.5;
    let cos_oh = w_o[0] * h[0] + w_o[1] * h[1] + w_o[2] * h[2];
    cos_oh.max(0.0) * ggx_d_f64(h, alpha) / ((1.0 + lambda) * w_o[2])
}

/// A view direction at `theta_degrees` from the normal (in the xz plane, tilted in y too).
fn view_at(theta_degrees: f32) -> Vec3 {
    let t = theta_degrees.to_radians();
    Vec3::new(t.sin() * 0.8, t.sin() * 0.6, t.cos()).normalize()
}

fn ggx_params(w_o: Vec3, alpha: f32) -> [f32; 4] {
    [w_o.x, w_o.y, w_o.z, alpha]
}

/// (alpha, view angle from the normal in degrees): the rough lobes.
const GGX_CASES: [(f32, f32); 3] = [(0.25, 30.0), (0.25, 87.0), (1.0, 60.0)];
/// The narrow lobes: alpha = MIN_GGX_ALPHA = 1e-3 head-on and grazing, 0.02 (glossy).
const NARROW_GGX_CASES: [(f32, f32); 3] = [(1e-3, 0.0), (1e-3, 85.0), (0.02, 40.0)];

/// The bins of a routine's values: the normal lobe for visible normals; about the mirror
/// direction, where the reflected lobe is about twice as wide (theta_i = 2 theta_h head-on),
/// for reflected directions.
fn ggx_domain(routine: Routine, alpha: f32) -> Domain {
    match routine {
        Routine::GgxVndfReflected => ggx_lobe(2.0 * f64::from(alpha)),
        _ => ggx_lobe(f64::from(alpha)),
    }
}

/// The GGX routines at `cases` against their GLSL pdfs, binned to follow the lobe.
fn check_ggx_cases(routine: Routine, cases: &[(f32, f32)]) {
    for &(alpha, theta) in cases {
        let params = [ggx_params(view_at(theta), alpha), [0.0; 4]];
        let domain = ggx_domain(routine, alpha);
        if let Some(r) = check_on_device(routine, params, domain, Coordinates::Native) {
            eprintln!(
                "  {routine:?} alpha {alpha}, view at {theta} degrees: p {:.3}, pdf integral \
                 {:.6}, {} pdf evaluations ({} cells at f32 noise)",
                r.p_value, r.integral, r.evaluations, r.unconverged
            );
            assert!(
                r.passes(),
                "{routine:?} alpha {alpha}, view at {theta} degrees: {r:?}"
            );
        }
    }
}

/// Narrow lobes, visible normals and reflected directions. They failed on equal-cos caps with
/// a fixed midpoint rule (pdf integral 0.967 at alpha 1e-3, 0.956 at 0.02): that rule missed
/// the peak (its width in 1 - cos is alpha^2 / 2), and ggx_d lost D at alpha 1e-3 to f32
/// cancellation in 1 - h.z^2 (see `ggx_pdf_on_the_device_matches_the_f64_formula`).
#[test]
fn ggx_narrow_lobes_on_caps() {
    for routine in [Routine::GgxVndf, Routine::GgxVndfReflected] {
        check_ggx_cases(routine, &NARROW_GGX_CASES);
    }
}

/// sample_ggx_vndf: the microfacet normals against ggx_vndf_pdf (Heitz 2018 eq. 3).
#[test]
fn ggx_visible_normals_match_their_pdf() {
    check_ggx_cases(Routine::GgxVndf, &GGX_CASES);
}

/// The reflected directions 2 (w_o.h) h - w_o against D_{w_o}(h) / (4 w_o.h), binned about
/// the mirror direction; over the whole sphere, directions below the horizon included (the pdf
/// integrates to 1 there).
#[test]
fn ggx_reflected_directions_match_their_pdf() {
    check_ggx_cases(Routine::GgxVndfReflected, &GGX_CASES);
}

/// The lobe's bins catch a wrong sampler: visible normals drawn at 1.1 alpha against the pdf
/// at alpha, narrow and rough.
#[test]
fn ggx_vndf_at_a_wrong_alpha_fails_on_the_device() {
    for (alpha, theta) in [(1e-3, 0.0), (0.25, 30.0)] {
        let params = [ggx_params(view_at(theta), alpha), [0.0; 4]];
        if let Some(r) = check_on_device(
            Routine::GgxVndfWrongAlpha,
            params,
            ggx_lobe(f64::from(alpha)),
            Coordinates::Native,
        ) {
            assert!(
                !r.passes() && r.p_value < 1e-12,
                "alpha 1.1 x {alpha} passed as {alpha}: {r:?}"
            );
        }
    }
}

/// The formula itself integrates to 1: Heitz 2018 eq. 3 in f64 over the lobe's bins by the
/// adaptive rule, for every case above.
#[test]
fn ggx_vndf_formula_integrates_to_one_in_f64() {
    for (alpha, theta) in NARROW_GGX_CASES.into_iter().chain(GGX_CASES) {
        let w_o = view_at(theta);
        let w_o = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let domain = ggx_lobe(f64::from(alpha));
        let bins = integrate_bins(&domain, |batch| {
            batch
                .iter()
                .map(|p| {
                    let h = domain.value(*p).map(f64::from);
                    ggx_vndf_pdf_f64(w_o, [h[0], h[1], h[2]], f64::from(alpha))
                })
                .collect()
        });
        let integral: f64 = bins.probability.iter().sum();
        eprintln!(
            "alpha {alpha}, view {theta}: f64 integral {integral:.9} ({} points)",
            bins.evaluations
        );
        assert!(
            (integral - 1.0).abs() < 1e-5 && bins.unconverged == 0,
            "alpha {alpha}, view {theta}: {integral}, {bins:?}"
        );
    }
}

/// ggx_vndf_pdf on the device against the f64 formula at the lobe's quadrature points (those
/// with w_o . h >= 0.01, away from the clipping where the pdf is a difference of rounded
/// values): within f32 relative 1e-4.
#[test]
fn ggx_pdf_on_the_device_matches_the_f64_formula() {
    let Some(ctx) = common::device() else { return };
    let harness = Harness::new(&ctx, &test_sky());
    let mut failures = Vec::new();
    for (alpha, theta) in NARROW_GGX_CASES.into_iter().chain(GGX_CASES) {
        let w_o = view_at(theta);
        let params = [ggx_params(w_o, alpha), [0.0; 4]];
        let w_o = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let domain = ggx_lobe(f64::from(alpha));
        let quadrature = domain.quadrature();
        let points: Vec<[f32; 4]> = quadrature
            .iter()
            .map(|(p, _, _)| domain.value(*p))
            .collect();
        let pdf = harness.run(Routine::GgxVndf, MODE_PDF, params, &points, points.len());
        let (mut worst, mut at) = (0.0f64, [0.0f32; 4]);
        let (mut integral_f32, mut integral_f64) = (0.0, 0.0);
        for (((p, _, weight), x), value) in quadrature.iter().zip(&points).zip(&pdf) {
            let [s, phi] = *p;
            let sin = (s * (2.0 - s)).sqrt();
            let h = [sin * phi.cos(), sin * phi.sin(), 1.0 - s];
            let expected = ggx_vndf_pdf_f64(w_o, h, f64::from(alpha));
            let got = f64::from(value[0]);
            integral_f32 += weight * got;
            integral_f64 += weight * expected;
            let cos_oh = w_o[0] * h[0] + w_o[1] * h[1] + w_o[2] * h[2];
            if cos_oh >= 0.01 {
                let error = match (expected > 0.0, got == 0.0) {
                    (true, _) => (got - expected).abs() / expected,
                    (false, true) => 0.0,
                    (false, false) => f64::INFINITY,
                };
                if error.is_nan() || error > worst {
                    (worst, at) = (error, *x);
                }
            }
        }
        eprintln!(
            "alpha {alpha}, view {theta}: worst relative error {worst:.3e} at {at:?}; midpoint \
             integral f32 {integral_f32:.6}, f64 {integral_f64:.6}"
        );
        if worst.is_nan() || worst > 1e-4 {
            failures.push((alpha, theta, worst, at));
        }
    }
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
    assert!(
        failures.is_empty(),
        "ggx_vndf_pdf in f32 is off: {failures:?}"
    );
}

/// gltf_brdf_sample against gltf_brdf_pdf, the mixture of the VNDF and cosine lobes, for a
/// dielectric and a metal base at a few roughnesses (alpha = roughness^2).
#[test]
fn gltf_brdf_samples_match_the_mixture_pdf() {
    let cases = [
        // (alpha, metallic, view angle, base colour)
        (0.09, 0.0, 30.0, [0.8, 0.5, 0.2]),
        (0.25, 0.0, 70.0, [0.3, 0.6, 0.9]),
        (1.0, 0.0, 45.0, [0.8, 0.8, 0.8]),
        (0.09, 1.0, 30.0, [0.9, 0.6, 0.3]),
        (0.49, 1.0, 80.0, [0.9, 0.9, 0.9]),
        (0.25, 0.5, 10.0, [0.5, 0.5, 0.5]),
    ];
    for (alpha, metallic, theta, base) in cases {
        let params = [
            ggx_params(view_at(theta), alpha),
            [base[0], base[1], base[2], metallic],
        ];
        if let Some(r) = check_on_device(Routine::GltfBrdf, params, SPHERE, Coordinates::Native) {
            assert!(
                r.passes(),
                "alpha {alpha}, metallic {metallic}, view at {theta} degrees: {r:?}"
            );
        }
    }
}

/// sample_spot_cone: uniform in the cone, 1 / (2 pi (1 - cos_outer)) inside, none outside (the
/// cap's bins end at the cone's edge).
#[test]
fn spot_cone_directions_are_uniform_in_the_cone() {
    for angle in [0.05f32, 0.5, 1.2] {
        let cos_outer = angle.cos();
        let domain = Domain::Sphere {
            n_cos: 16,
            n_phi: 16,
            cos_min: f64::from(cos_outer),
        };
        let params = [[cos_outer, 0.0, 0.0, 0.0], [0.0; 4]];
        if let Some(r) = check_on_device(Routine::SpotCone, params, domain, Coordinates::Native) {
            assert!(r.passes(), "outer angle {angle}: {r:?}");
            // A few directions round to just outside the cone's edge in f32 (22 of 2^20 at
            // 0.5 rad); more would be a sampler that leaves the cone.
            assert!(r.in_zero_bins <= 100, "directions outside the cone: {r:?}");
        }
    }
}

#[test]
fn uniform_disc_points_are_uniform() {
    check_passes(
        Routine::UniformDisc,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Disc,
    );
}

/// The thin lens's concentric map (Shirley & Chiu 1997) is uniform on the disc, for random
/// points and for the lens_sample sequence of one pixel (a Kronecker lattice: its statistic is
/// far below the chi-square's mean, which the test allows).
#[test]
fn concentric_disc_and_lens_points_are_uniform() {
    check_passes(
        Routine::ConcentricDisc,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Disc,
    );
    let params = [[0.27, 0.771, 0.0, 0.0], [0.0; 4]];
    check_passes(Routine::LensPoints, params, SQUARE, Coordinates::Disc);
}

/// sample_bounding_disc: on the plane 1.01 radius behind the centre, perpendicular to the beam,
/// uniform over the disc of the bounding radius (pdf_a 1 / (pi r^2)).
#[test]
fn bounding_disc_points_are_uniform_on_the_disc() {
    for (center, radius, dir) in [
        ([0.5, -2.0, 3.0], 4.0, Vec3::new(0.3, -0.9, 0.2)),
        ([0.0, 0.0, 0.0], 0.25, Vec3::new(0.0, 0.0, -1.0)),
    ] {
        let d = dir.normalize();
        let params = [
            [center[0], center[1], center[2], radius],
            [d.x, d.y, d.z, 0.0],
        ];
        if let Some(r) = check_on_device(Routine::BoundingDisc, params, SQUARE, Coordinates::Disc) {
            assert!(r.passes(), "radius {radius}, dir {d}: {r:?}");
        }
    }
}

/// sample_environment over an equirectangular map: its (u, v) against environment_sample_pdf_w
/// times the map's Jacobian 2 pi^2 sin(theta) (the bins, 1/16 of the square, lie inside texels),
/// and the pdf it returns is environment_sample_pdf_w of its direction.
#[test]
fn environment_map_samples_match_their_pdf() {
    let Some(r) = check_on_device(
        Routine::EnvironmentUv,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Native,
    ) else {
        return;
    };
    assert_passes(Routine::EnvironmentUv, &r);
    let ctx = common::device().expect("the device answered above");
    let harness = Harness::new(&ctx, &test_sky());
    let samples = harness.run(
        Routine::EnvironmentUv,
        MODE_SAMPLE,
        [[0.0; 4]; PARAMS],
        &[],
        1 << 16,
    );
    harness.destroy();
    // sample_environment returns the pdf of the texel its direction maps back to (f32
    // trigonometry may round it across a texel edge), which environment_sample_pdf_w
    // evaluates; both are 0 at a pole (sin theta = 0, v rounded to 0 or 1), where callers drop
    // the sample.
    for s in &samples {
        let (returned, evaluated) = (s[2], s[3]);
        assert!(
            (returned - evaluated).abs() <= 1e-4 * evaluated || returned == evaluated,
            "sample_environment's pdf {returned}, environment_sample_pdf_w {evaluated} at {s:?}"
        );
    }
    common::assert_no_validation_messages(&ctx);
}

/// sample_environment's directions (the map's +Y on +z) on sphere bins against
/// environment_sample_pdf_w: the 1 / sin(theta) of its solid-angle pdf at the poles and the
/// texels' row edges inside the rings are left to the adaptive quadrature.
#[test]
fn environment_map_directions_match_their_pdf() {
    check_passes(
        Routine::EnvironmentDirection,
        [[0.0; 4]; PARAMS],
        SPHERE,
        Coordinates::Native,
    );
}

// ---- the rough dielectric: a moment test (the sampler has no pdf) ----

/// Walter et al. 2007 on the CPU, local frame, w_o.z > 0, eta = eta_t / eta_i on w_o's side:
/// f |cos theta_i| of the reflection (eq. 20) or of the transmission (eq. 21 with w_o as the
/// incident direction, so without the radiance factor the sampler leaves to its caller), with
/// GGX D (eq. 33), the height-correlated Smith G2 (Heitz 2014 eq. 99) and the exact Fresnel.
fn walter_bsdf_cos(w_o: [f64; 3], w_i: [f64; 3], alpha: f64, eta: f64) -> f64 {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let a2 = alpha * alpha;
    let d = |h: [f64; 3]| {
        if h[2] <= 0.0 {
            return 0.0;
        }
        let t = h[2] * h[2] * (a2 - 1.0) + 1.0;
        a2 / (PI * t * t)
    };
    let lambda = |w: [f64; 3]| {
        let c2 = w[2] * w[2];
        ((a2 + (1.0 - a2) * c2).sqrt() / w[2].abs() - 1.0) * 0.5
    };
    let fresnel = |cos_i: f64| common::fresnel_dielectric(cos_i, eta);
    let g2 = 1.0 / (1.0 + lambda(w_o) + lambda(w_i));
    let normalize = |v: [f64; 3]| {
        let l = dot(v, v).sqrt();
        v.map(|c| c / l)
    };
    if w_i[2] > 0.0 {
        let h = normalize([0, 1, 2].map(|k| w_o[k] + w_i[k]));
        fresnel(dot(w_o, h)) * g2 * d(h) / (4.0 * w_o[2])
    } else if w_i[2] < 0.0 {
        // Generalized half vector h_t = -(eta_i w_o + eta_o w_i) (eq. 16), toward +z.
        let mut h = normalize([0, 1, 2].map(|k| -(w_o[k] + eta * w_i[k])));
        if h[2] < 0.0 {
            h = h.map(|c| -c);
        }
        let (oh, ih) = (dot(w_o, h), dot(w_i, h));
        if oh <= 0.0 || ih >= 0.0 {
            return 0.0;
        }
        let denominator = oh + eta * ih;
        oh * ih.abs() * eta * eta * (1.0 - fresnel(oh)) * g2 * d(h)
            / (w_o[2] * denominator * denominator)
    } else {
        0.0
    }
}

/// (reflection, transmission) directional albedo of `walter_bsdf_cos` by the midpoint rule on an
/// n x 2n grid of (cos theta, phi).
fn walter_albedo(w_o: [f64; 3], alpha: f64, eta: f64, n: usize) -> (f64, f64) {
    let (d_cos, d_phi) = (2.0 / n as f64, PI / n as f64);
    let (mut reflection, mut transmission) = (0.0, 0.0);
    for i in 0..n {
        let cos = -1.0 + d_cos * (i as f64 + 0.5);
        let sin = (1.0 - cos * cos).sqrt();
        for j in 0..2 * n {
            let phi = d_phi * (j as f64 + 0.5);
            let w_i = [sin * phi.cos(), sin * phi.sin(), cos];
            let f = walter_bsdf_cos(w_o, w_i, alpha, eta) * d_cos * d_phi;
            if cos > 0.0 {
                reflection += f;
            } else {
                transmission += f;
            }
        }
    }
    (reflection, transmission)
}

/// rough_dielectric_sample returns weight = f |cos| / pdf = G2 / G1 (Heitz 2018 §2): every
/// weight is in (0, 1], the mean weights of reflection and of transmission equal the
/// directional albedos of the Walter BSDF (quadrature), and so do the weights summed over each
/// sphere bin (Pearson-like statistic with each bin's variance from its squared weights).
#[test]
fn rough_dielectric_weights_match_the_walter_bsdf() {
    let Some(ctx) = common::device() else { return };
    let harness = Harness::new(&ctx, &test_sky());
    // (alpha, eta, view angle): into glass, out of glass (total internal reflection beyond
    // 42 degrees of h), grazing.
    let cases = [
        (0.3, 1.5, 30.0),
        (0.6, 1.5, 75.0),
        (0.3, 1.0 / 1.5, 20.0),
        (0.5, 1.0 / 1.5, 60.0),
    ];
    for (alpha, eta, theta) in cases {
        let w_o = view_at(theta);
        let params = [ggx_params(w_o, alpha), [eta, 0.0, 0.0, 0.0]];
        let samples = harness.run(
            Routine::RoughDielectric,
            MODE_SAMPLE,
            params,
            &[],
            SAMPLES as usize,
        );
        let w_o64 = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let n = samples.len() as f64;
        let domain = SPHERE;
        let mut bin_sum = vec![0.0; domain.bin_count()];
        let mut bin_square = vec![0.0; domain.bin_count()];
        let (mut sums, mut squares) = ([0.0; 2], [0.0; 2]);
        for s in &samples {
            let weight = f64::from(s[3]);
            if weight == -1.0 {
                continue; // the path ends
            }
            assert!(
                weight > 0.0 && weight <= 1.0 + 1e-6,
                "alpha {alpha}, eta {eta}: weight {weight} at {s:?}"
            );
            let bin = domain
                .bin_of([s[0], s[1], s[2], 0.0])
                .unwrap_or_else(|| panic!("not a unit direction: {s:?}"));
            bin_sum[bin] += weight;
            bin_square[bin] += weight * weight;
            let side = (s[2] < 0.0) as usize;
            sums[side] += weight;
            squares[side] += weight * weight;
        }
        let (reflection, transmission) =
            walter_albedo(w_o64, f64::from(alpha), f64::from(eta), 1000);
        let (coarse_r, coarse_t) = walter_albedo(w_o64, f64::from(alpha), f64::from(eta), 500);
        // The quadrature's error, estimated by halving the grid, joins the tolerance.
        let quadrature_error = [
            (reflection - coarse_r).abs(),
            (transmission - coarse_t).abs(),
        ];
        assert!(
            quadrature_error.iter().all(|e| *e < 1e-3),
            "the quadrature has not converged: {reflection} / {coarse_r}, {transmission} / {coarse_t}"
        );
        for (side, expected) in [(0, reflection), (1, transmission)] {
            let mean = sums[side] / n;
            let standard_error = ((squares[side] / n - mean * mean) / n).sqrt();
            eprintln!(
                "alpha {alpha}, eta {eta:.3}, view {theta}: {} mean weight {mean:.5} +- \
                 {standard_error:.5}, albedo {expected:.5}",
                ["reflection", "transmission"][side]
            );
            assert!(
                (mean - expected).abs() <= 4.0 * standard_error + quadrature_error[side],
                "alpha {alpha}, eta {eta}, view {theta}: {} mean weight {mean} +- \
                 {standard_error}, albedo {expected}",
                ["reflection", "transmission"][side]
            );
        }
        // Per bin: E[sum of weights] = n * integral of f |cos| over the bin.
        let quadrature = domain.quadrature();
        let values: Vec<f64> = quadrature
            .iter()
            .map(|(p, _, _)| {
                let v = domain.value(*p).map(f64::from);
                walter_bsdf_cos(w_o64, [v[0], v[1], v[2]], f64::from(alpha), f64::from(eta))
            })
            .collect();
        let expected = bin_probabilities(&domain, &quadrature, &values);
        let (mut statistic, mut dof) = (0.0, 0usize);
        for b in 0..domain.bin_count() {
            // Bins with a few hundred weighted samples (about a Gaussian sum).
            if n * expected[b] > 200.0 && bin_square[b] > 0.0 {
                let deviation = bin_sum[b] - n * expected[b];
                statistic += deviation * deviation / bin_square[b];
                dof += 1;
            }
        }
        let p = chi_square_survival(statistic, dof as f64);
        eprintln!("  bins: statistic {statistic:.1} on {dof} bins, p = {p:.3}");
        assert!(
            dof > 50 && p >= SIGNIFICANCE,
            "alpha {alpha}, eta {eta}, view {theta}: binned weights {statistic} on {dof} bins, p {p}"
        );
    }
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
}

// ---- the harness itself, on the CPU ----

/// splitmix64 (Steele, Lea & Flood 2014), as uniform f64 in [0, 1).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Draws `n` samples with `sample(u1, u2)` on the CPU and tests them against `pdf` over `domain`.
fn check_on_cpu(
    domain: Domain,
    n: usize,
    sample: impl Fn(f64, f64) -> [f32; 4],
    pdf: impl Fn([f32; 4]) -> f64,
) -> ChiSquare {
    let mut rng = SplitMix(7);
    let samples: Vec<[f32; 4]> = (0..n).map(|_| sample(rng.next(), rng.next())).collect();
    let bins = integrate_bins(&domain, |batch| {
        batch.iter().map(|p| pdf(domain.value(*p))).collect()
    });
    chi_square_against(&domain, &samples, &bins)
}

fn cpu_cosine_hemisphere(u1: f64, u2: f64) -> [f32; 4] {
    let (r, phi) = (u1.sqrt(), 2.0 * PI * u2);
    [
        (r * phi.cos()) as f32,
        (r * phi.sin()) as f32,
        (1.0 - u1).sqrt() as f32,
        0.0,
    ]
}

fn cpu_uniform_hemisphere(u1: f64, u2: f64) -> [f32; 4] {
    let (z, phi) = (u1, 2.0 * PI * u2);
    let r = (1.0 - z * z).max(0.0).sqrt();
    [
        (r * phi.cos()) as f32,
        (r * phi.sin()) as f32,
        z as f32,
        0.0,
    ]
}

fn cosine_pdf(w: [f32; 4]) -> f64 {
    f64::from(w[2]).max(0.0) / PI
}

fn triangle_pdf(b: [f32; 4]) -> f64 {
    if b[0] >= 0.0 && b[1] >= 0.0 && b[0] + b[1] <= 1.0 {
        2.0
    } else {
        0.0
    }
}

#[test]
fn harness_passes_correct_samplers_on_the_cpu() {
    let r = check_on_cpu(SPHERE, 1 << 18, cpu_cosine_hemisphere, cosine_pdf);
    assert!(r.passes(), "cosine hemisphere: {r:?}");
    let sqrt_map = |u1: f64, u2: f64| {
        let s = u1.sqrt();
        [(1.0 - s) as f32, (u2 * s) as f32, 0.0, 0.0]
    };
    let r = check_on_cpu(SQUARE, 1 << 18, sqrt_map, triangle_pdf);
    assert!(r.passes(), "triangle: {r:?}");
    assert!(
        (r.integral - 1.0).abs() < 1e-12,
        "the triangle quadrature is exact: {r:?}"
    );
}

#[test]
fn harness_fails_wrong_samplers_on_the_cpu() {
    // Uniform instead of cosine-weighted.
    let r = check_on_cpu(SPHERE, 1 << 18, cpu_uniform_hemisphere, cosine_pdf);
    assert!(
        !r.passes() && r.p_value < 1e-12,
        "uniform hemisphere passed as cosine: {r:?}"
    );
    // A subtler error: the disk radius r = u1^0.55 instead of sqrt(u1) in Malley's method.
    let slightly_wrong = |u1: f64, u2: f64| {
        let r = u1.powf(0.55).min(1.0);
        let phi = 2.0 * PI * u2;
        [
            (r * phi.cos()) as f32,
            (r * phi.sin()) as f32,
            (1.0 - r * r).max(0.0).sqrt() as f32,
            0.0,
        ]
    };
    let r = check_on_cpu(SPHERE, 1 << 18, slightly_wrong, cosine_pdf);
    assert!(
        !r.passes() && r.p_value < 1e-12,
        "a 10% wrong radius exponent passed: {r:?}"
    );
    // Triangle samples folded wrongly: uniform over the square.
    let r = check_on_cpu(
        SQUARE,
        1 << 18,
        |u1, u2| [u1 as f32, u2 as f32, 0.0, 0.0],
        triangle_pdf,
    );
    assert!(!r.passes(), "square samples passed as the triangle: {r:?}");
    // Samples outside the domain are caught even when the binned ones look right.
    let r = check_on_cpu(
        SQUARE,
        1 << 14,
        |u1, u2| [u1 as f32 * 1.5, u2 as f32, 0.0, 0.0],
        triangle_pdf,
    );
    assert!(r.outside > 0 && !r.passes(), "{r:?}");
    // A pdf that does not integrate to 1.
    let r = check_on_cpu(SPHERE, 1 << 14, cpu_cosine_hemisphere, |w| {
        1.01 * cosine_pdf(w)
    });
    assert!(!r.passes() && (r.integral - 1.01).abs() < 1e-3, "{r:?}");
}

/// A narrow lobe binned on a cap about its axis: the Phong lobe `(e + 1) / (2 pi) cos^e`
/// (cos theta = u1^(1 / (e + 1))) with e = 200 (99% of it within 10 degrees), and the same
/// sampler with e = 180 tested against it.
#[test]
fn harness_resolves_a_narrow_lobe_on_a_cap() {
    let lobe = |e: f64| {
        move |u1: f64, u2: f64| {
            let cos = u1.powf(1.0 / (e + 1.0));
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let phi = 2.0 * PI * u2;
            [
                (sin * phi.cos()) as f32,
                (sin * phi.sin()) as f32,
                cos as f32,
                0.0,
            ]
        }
    };
    let pdf = |w: [f32; 4]| 201.0 / (2.0 * PI) * f64::from(w[2]).max(0.0).powf(200.0);
    let r = check_on_cpu(CAP, 1 << 18, lobe(200.0), pdf);
    assert!(r.passes(), "Phong 200 on the cap: {r:?}");
    let r = check_on_cpu(CAP, 1 << 18, lobe(180.0), pdf);
    assert!(
        !r.passes() && r.p_value < 1e-12,
        "Phong 180 passed as 200: {r:?}"
    );
}

/// Heitz 2018 (JCGT 7(4)) §3-4 in f64 on the CPU: a visible normal of the GGX lobe of
/// roughness `alpha` seen from w_o (w_o.z > 0).
fn cpu_ggx_vndf(w_o: [f64; 3], alpha: f64, u1: f64, u2: f64) -> [f32; 4] {
    let normalize = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / l)
    };
    // Stretch to the hemisphere configuration (§3.2), an orthonormal basis about it.
    let v = normalize([alpha * w_o[0], alpha * w_o[1], w_o[2]]);
    let len_sq = v[0] * v[0] + v[1] * v[1];
    let t1 = if len_sq > 0.0 {
        [-v[1] / len_sq.sqrt(), v[0] / len_sq.sqrt(), 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let t2 = [
        v[1] * t1[2] - v[2] * t1[1],
        v[2] * t1[0] - v[0] * t1[2],
        v[0] * t1[1] - v[1] * t1[0],
    ];
    // A point of the projected hemisphere (§4.2): a disc, its far half squashed.
    let (r, phi) = (u1.sqrt(), 2.0 * PI * u2);
    let (p1, p2) = (r * phi.cos(), r * phi.sin());
    let s = 0.5 * (1.0 + v[2]);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let p3 = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    let n: [f64; 3] = [0, 1, 2].map(|k| p1 * t1[k] + p2 * t2[k] + p3 * v[k]);
    // Back onto the hemisphere, unstretched (§4.3, §3.4).
    let h = normalize([alpha * n[0], alpha * n[1], n[2].max(0.0)]);
    [h[0] as f32, h[1] as f32, h[2] as f32, 0.0]
}

/// The lobe's bins and the adaptive quadrature on the CPU, against the f64 VNDF: the paper's
/// sampler passes, narrow and rough; drawn at 1.1 alpha it fails.
#[test]
fn harness_resolves_ggx_lobes_on_the_cpu() {
    for (alpha, theta) in [(1e-3, 0.0), (1e-3, 85.0), (0.25, 30.0)] {
        let w_o = view_at(theta);
        let w_o = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let pdf = |h: [f32; 4]| {
            let h = h.map(f64::from);
            ggx_vndf_pdf_f64(w_o, [h[0], h[1], h[2]], alpha)
        };
        let domain = ggx_lobe(alpha);
        let right = |u1, u2| cpu_ggx_vndf(w_o, alpha, u1, u2);
        let r = check_on_cpu(domain, 1 << 18, right, pdf);
        assert!(r.passes(), "alpha {alpha}, view {theta}: {r:?}");
        let wrong = |u1, u2| cpu_ggx_vndf(w_o, 1.1 * alpha, u1, u2);
        let r = check_on_cpu(domain, 1 << 18, wrong, pdf);
        assert!(
            !r.passes() && r.p_value < 1e-12,
            "alpha 1.1 x {alpha} passed as {alpha} at view {theta}: {r:?}"
        );
    }
}

#[test]
fn small_bins_are_merged_before_the_test() {
    // 64 samples spread over 8 bins of probability 1/8 (8 expected each) and a ninth bin of
    // probability 0, which is merged into a neighbour: 8 cells, 7 degrees of freedom.
    let domain = Domain::Discrete { count: 9 };
    let samples: Vec<[f32; 4]> = (0..64).map(|i| [(i % 8) as f32, 0.0, 0.0, 0.0]).collect();
    let mut probability = vec![0.125; 9];
    probability[8] = 0.0;
    let r = chi_square(&domain, &samples, &probability);
    assert_eq!(r.dof, 7, "{r:?}");
    assert!(r.statistic.abs() < 1e-12 && r.p_value > 0.999, "{r:?}");
    // Samples in the zero-probability bin still count in the cell it was merged into.
    let mut with_stray = samples.clone();
    with_stray.extend(std::iter::repeat_n([8.0, 0.0, 0.0, 0.0], 64));
    let r = chi_square(&domain, &with_stray, &probability);
    assert!(r.p_value < SIGNIFICANCE, "{r:?}");
}

#[test]
fn bins_and_quadrature_cover_each_domain_once() {
    for domain in [
        SPHERE,
        CAP,
        ggx_lobe(1e-3),
        ggx_lobe(1.0),
        SQUARE,
        Domain::Discrete { count: 5 },
    ] {
        let quadrature = domain.quadrature();
        let mut measure = vec![0.0; domain.bin_count()];
        for (point, bin, weight) in &quadrature {
            // Every quadrature point lies in the bin it integrates.
            assert_eq!(
                domain.bin_of(domain.value(*point)),
                Some(*bin),
                "{domain:?} at {point:?}"
            );
            measure[*bin] += weight;
        }
        let total: f64 = measure.iter().sum();
        let expected = match domain {
            Domain::Sphere { .. } | Domain::Lobe { .. } => 4.0 * PI,
            Domain::UnitSquare { .. } => 1.0,
            Domain::Discrete { count } => count as f64,
        };
        assert!(
            (total - expected).abs() < 1e-9 * expected,
            "{domain:?}: measure {total}"
        );
        // Equal bins by construction (but for the ring beyond a cap; a lobe's bins are equal
        // in D cos, below).
        let equal = match domain {
            Domain::Sphere { n_cos, n_phi, .. } => n_cos * n_phi,
            Domain::Lobe { .. } => 0,
            _ => domain.bin_count(),
        };
        let first = measure[0];
        if let Domain::Lobe {
            alpha,
            n_rings,
            n_phi,
            ..
        } = domain
        {
            // D(h) cos theta_h integrates to 1 / (n_rings n_phi) over each upper bin (the
            // adaptive rule; the lower bins hold none of it).
            let d_cos = |p: [f32; 4]| {
                let h = p.map(f64::from);
                ggx_d_f64([h[0], h[1], h[2]], alpha) * h[2].max(0.0)
            };
            let bins = integrate_bins(&domain, |batch| {
                batch.iter().map(|p| d_cos(domain.value(*p))).collect()
            });
            let share = 1.0 / (n_rings * n_phi) as f64;
            for (bin, p) in bins.probability.iter().enumerate() {
                let expected = if bin < n_rings * n_phi { share } else { 0.0 };
                assert!(
                    (p - expected).abs() < 1e-6 * share,
                    "{domain:?}: bin {bin} holds {p} of D cos, not {expected}"
                );
            }
            assert_eq!(bins.unconverged, 0, "{domain:?}: {bins:?}");
        }
        assert!(
            measure[..equal]
                .iter()
                .all(|m| (m - first).abs() < 1e-9 * first),
            "{domain:?}"
        );
    }
}
