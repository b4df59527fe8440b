//! The chi-square harness itself (tests/common/chi_square.rs), on the CPU: it passes correct
//! samplers and fails wrong ones, resolves narrow and GGX lobes, merges small bins, and its bins
//! and quadrature cover each domain once; and the GGX VNDF formula it tests the device against
//! integrates to 1.

mod common;

use std::f64::consts::PI;

use common::chi_square::*;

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
