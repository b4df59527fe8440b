//! The chi-square harness of the sampling tests (DESIGN.md §7; pbrt-v4's `bsdfs_test.cpp` does
//! the same): where samples live and how they are binned (`Domain`, `Coordinates`), the pdf
//! integrated over every bin (`integrate_bins`: adaptive Gauss-Lobatto quadrature for
//! directions, a fixed rule for the square and indices), bins merged until each expects
//! `MIN_EXPECTED` samples, and Pearson's statistic against the chi-square distribution
//! (`chi_square`, `ChiSquare::passes`). No device: tests/sampling_device.rs feeds it the
//! samples of the GLSL routines, tests/chi_square_harness.rs those of CPU samplers.

use std::f64::consts::PI;

use glam::Vec3;
use sppm::stats::chi_square_survival;

/// p-value below which a routine fails (per test).
pub const SIGNIFICANCE: f64 = 1e-3;
/// Bins expected to hold fewer samples are merged (the usual validity rule of Pearson's test).
pub const MIN_EXPECTED: f64 = 5.0;
/// Points per bin side of the fixed rule (`Domain::quadrature`: the square's bins, the rough
/// dielectric's moment test).
const QUADRATURE: usize = 8;
/// How far the integrated pdf may be from 1.
pub const INTEGRAL_TOLERANCE: f64 = 1e-3;

// ---- the harness: bins, quadrature, Pearson's test (no device) ----

/// Where the samples of a routine live and how they are binned.
#[derive(Clone, Copy, Debug)]
pub enum Domain {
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
    pub fn bin_count(&self) -> usize {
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
    pub fn bin_of(&self, x: [f32; 4]) -> Option<usize> {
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
    pub fn rings(&self) -> Vec<(f64, f64, usize)> {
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
    pub fn sectors(&self) -> usize {
        match *self {
            Domain::Sphere { n_phi, .. } | Domain::Lobe { n_phi, .. } => n_phi,
            _ => 0,
        }
    }

    /// Quadrature points (in domain coordinates: (s = 1 - cos theta, phi) for directions) with
    /// their bin and weight (the measure of the domain they stand for: solid angle, area, or 1
    /// for an index).
    pub fn quadrature(&self) -> Vec<([f64; 2], usize, f64)> {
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
    pub fn value(&self, point: [f64; 2]) -> [f32; 4] {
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
pub enum Coordinates {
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
    pub fn domain_point(&self, x: [f32; 4]) -> [f32; 4] {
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

    pub fn routine_value(&self, x: [f32; 4]) -> [f32; 4] {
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
    pub fn jacobian(&self, x: [f32; 4]) -> f64 {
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
pub struct ChiSquare {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// The pdf integrated over the whole domain.
    pub integral: f64,
    /// Samples outside the domain.
    pub outside: usize,
    /// Samples in bins whose probability is exactly 0 (for a discrete domain: an index that
    /// must never be drawn).
    pub in_zero_bins: u64,
    /// Points at which the pdf was evaluated to integrate it over the bins.
    pub evaluations: usize,
    /// Quadrature cells that did not converge (`integrate_bins`).
    pub unconverged: usize,
    /// The quadrature's error estimate (`BinIntegrals::error`).
    pub quadrature_error: f64,
}

impl ChiSquare {
    pub fn passes(&self) -> bool {
        self.outside == 0
            && self.quadrature_error <= QUADRATURE_TOLERANCE
            && (self.integral - 1.0).abs() <= INTEGRAL_TOLERANCE
            && self.p_value >= SIGNIFICANCE
    }
}

/// Pearson's test of `samples` against bin probabilities `probability` (the pdf integrated over
/// each bin), merging the least likely bins until every merged cell expects `MIN_EXPECTED`.
pub fn chi_square(domain: &Domain, samples: &[[f32; 4]], probability: &[f64]) -> ChiSquare {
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
pub fn chi_square_against(domain: &Domain, samples: &[[f32; 4]], bins: &BinIntegrals) -> ChiSquare {
    ChiSquare {
        evaluations: bins.evaluations,
        unconverged: bins.unconverged,
        quadrature_error: bins.error,
        ..chi_square(domain, samples, &bins.probability)
    }
}

/// The bins' probabilities from the pdf at every quadrature point (`pdf[k]` at point k).
pub fn bin_probabilities(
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
pub const QUADRATURE_TOLERANCE: f64 = 1e-4;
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
pub struct BinIntegrals {
    pub probability: Vec<f64>,
    /// Points at which the pdf was evaluated.
    pub evaluations: usize,
    /// Cells accepted without converging (at `MAX_DEPTH` or past `MAX_OPEN_CELLS`).
    pub unconverged: usize,
    /// The accepted cells' |halves - whole| summed: an upper estimate of the quadrature's
    /// error in probability.
    pub error: f64,
}

/// The bins' probabilities of `domain` from `density`, which gives the pdf over the domain at a
/// batch of domain points. Directions: adaptive Gauss-Lobatto quadrature per bin (a narrow
/// lobe's peak, a kink where the pdf is clipped, a jump, are refined until the bin's integral
/// converges); the square and indices: the fixed rule of `Domain::quadrature` (exact for the
/// piecewise-polynomial pdfs there).
pub fn integrate_bins(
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

// ---- domains and GGX references the device and CPU tests share ----

pub const SPHERE: Domain = Domain::Sphere {
    n_cos: 16,
    n_phi: 32,
    cos_min: -1.0,
};
/// 16 x 16 cells on the 18-degree cap about +z, one ring beyond.
pub const CAP: Domain = Domain::Sphere {
    n_cos: 16,
    n_phi: 16,
    cos_min: 0.95,
};
pub const SQUARE: Domain = Domain::UnitSquare { n: 16 };

/// The bins of a GGX lobe of roughness `alpha` about +z (`Domain::Lobe`): 16 rings equal in
/// the slope CDF above the horizon, 4 below, 16 sectors.
pub fn ggx_lobe(alpha: f64) -> Domain {
    Domain::Lobe {
        alpha,
        n_rings: 16,
        n_lower: 4,
        n_phi: 16,
    }
}

/// GGX D(h) in f64 (Walter et al. 2007 eq. 33), with 1 - cos^2 as the sine of the unit h.
pub fn ggx_d_f64(h: [f64; 3], alpha: f64) -> f64 {
    if h[2] <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = a2 * h[2] * h[2] + h[0] * h[0] + h[1] * h[1];
    a2 / (PI * d * d)
}

/// Heitz 2018 eq. 3 in f64: D_{w_o}(h) = G1(w_o) max(0, w_o . h) D(h) / w_o.z, with Smith's
/// G1 = 1 / (1 + Lambda) (Heitz 2014 eqs. 43, 86).
pub fn ggx_vndf_pdf_f64(w_o: [f64; 3], h: [f64; 3], alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let lambda = ((a2 + (1.0 - a2) * w_o[2] * w_o[2]).sqrt() / w_o[2] - 1.0) * 0.5;
    let cos_oh = w_o[0] * h[0] + w_o[1] * h[1] + w_o[2] * h[2];
    cos_oh.max(0.0) * ggx_d_f64(h, alpha) / ((1.0 + lambda) * w_o[2])
}

/// A view direction at `theta_degrees` from the normal (in the xz plane, tilted in y too).
pub fn view_at(theta_degrees: f32) -> Vec3 {
    let t = theta_degrees.to_radians();
    Vec3::new(t.sin() * 0.8, t.sin() * 0.6, t.cos()).normalize()
}

/// (alpha, view angle from the normal in degrees): the rough lobes.
pub const GGX_CASES: [(f32, f32); 3] = [(0.25, 30.0), (0.25, 87.0), (1.0, 60.0)];
/// The narrow lobes: alpha = MIN_GGX_ALPHA = 1e-3 head-on and grazing, 0.02 (glossy).
pub const NARROW_GGX_CASES: [(f32, f32); 3] = [(1e-3, 0.0), (1e-3, 85.0), (0.02, 40.0)];
