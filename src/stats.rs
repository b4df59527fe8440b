//! Numerics of the progressive error estimate (Hachisuka, Jarosz & Jensen 2010, DESIGN.md §2):
//! per-pixel error = |bias estimate| + noise bound.
//!
//! - noise: [`two_sided_t`] gives `t_{1-beta/2, i-1}` for the bound `t * sqrt(V / i)`
//!   ([`noise_bound`]), from [`student_t_quantile`] and its `dof -> inf` limit [`normal_quantile`];
//! - bias: [`bias_estimate`] `B ~= (R^2 / 2) * k2 * Laplacian(L)`, with the smooth radial
//!   [`Kernel`]s (weight, second moment `k2`, Laplacian);
//! - what the passes have not shown: [`pooled_variance`] over neighbouring pixels,
//!   [`unseen_branch_variance`] for a Fresnel branch never drawn ([`BranchEvidence`]), and the
//!   minimum evidence before a pixel counts as bounded ([`MIN_BOUNDED_PASSES`]);
//! - sampling tests: [`chi_square_survival`], the p-value of Pearson's chi-square statistic.
//!
//! Everything is implemented here from first principles (incomplete beta and gamma functions by
//! continued fractions, a bracketed Newton root finder): no panics, invalid input gives NaN/None.

use std::f64::consts::{FRAC_1_PI, PI};

/// Convergence test of the series and continued fractions: a step changes the value by less
/// than one ulp.
const EPS: f64 = f64::EPSILON;
/// Lentz's guard against division by zero (Numerical Recipes §5.2).
const FPMIN: f64 = 1e-300;
/// Iteration cap of the continued fractions; measured counts stay far below it for dof <= 1e9.
const MAX_CF_ITER: usize = 100_000;

// ---------------------------------------------------------------------------------------------
// Special functions
// ---------------------------------------------------------------------------------------------

/// Stirling-series remainder `ln Gamma(z) - [(z - 1/2) ln z - z + ln(2 pi) / 2]` for z >= 10:
/// `sum_k B_2k / (2k (2k - 1) z^(2k-1))`, k = 1..8 (truncation < 2e-18 at z = 10).
fn stirling_remainder(z: f64) -> f64 {
    const C: [f64; 8] = [
        1.0 / 12.0,
        -1.0 / 360.0,
        1.0 / 1260.0,
        -1.0 / 1680.0,
        1.0 / 1188.0,
        -691.0 / 360_360.0,
        1.0 / 156.0,
        -3617.0 / 122_400.0,
    ];
    let w = 1.0 / (z * z);
    let mut sum = 0.0;
    for c in C.iter().rev() {
        sum = sum * w + c;
    }
    sum / z
}

/// `ln Gamma(z)` for z > 0: Stirling's series, shifted up with `Gamma(z) = Gamma(z + 1) / z`
/// below 10.
fn ln_gamma(z: f64) -> f64 {
    let mut z = z;
    let mut prod = 1.0;
    while z < 10.0 {
        prod *= z;
        z += 1.0;
    }
    (z - 0.5) * z.ln() - z + 0.5 * (2.0 * PI).ln() + stirling_remainder(z) - prod.ln()
}

/// `ln B(a, b) = ln Gamma(a) + ln Gamma(b) - ln Gamma(a + b)`. When the larger argument `l` is
/// at least 10, `ln Gamma(l) - ln Gamma(l + s)` comes from the Stirling series in the
/// cancellation-free form `-(l - 1/2) ln1p(s / l) - s ln(l + s) + s + r(l) - r(l + s)` (r the
/// [`stirling_remainder`]; needed for dof up to 1e9).
fn ln_beta(a: f64, b: f64) -> f64 {
    let (s, l) = if a < b { (a, b) } else { (b, a) };
    if l < 10.0 {
        ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
    } else {
        let ratio = -(l - 0.5) * (s / l).ln_1p() - s * (l + s).ln() + s + stirling_remainder(l)
            - stirling_remainder(l + s);
        ln_gamma(s) + ratio
    }
}

/// Continued fraction of the incomplete beta function (Numerical Recipes §6.4):
/// `I_x(a, b) = x^a (1 - x)^b / (a B(a, b)) * 1 / (1 + d1 / (1 + d2 / (1 + ...)))`, with
/// `d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1))`,
/// `d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m))`; converges fast for `x < (a + 1) / (a + b + 2)`.
///
/// Evaluated in its contraction to the odd approximants,
/// `1 / (B_0 + A_1 / (B_1 + A_2 / (B_2 + ...)))`,
/// `A_m = -d_{2m-1} d_{2m}`, `B_0 = 1 + d_1 = ((1 - b) + (a + b) y) / (a + 1)` and
/// `B_m = 1 + d_{2m} + d_{2m+1}
///      = [(a - 1)(1 - b) + 2m (a + m) + y ((a - 1)(a + b) + 2m (a + m))] / ((a + 2m - 1)(a + 2m + 1))`
/// written with `y = 1 - x`: for large a and x near 1 (dof up to 1e9) each `B_m` is O(1/a), and
/// `1 + d_{2m} + d_{2m+1}` in x would cancel away most digits; the x form is kept where the y form
/// cancels instead (small a, large b). Modified Lentz (NR §5.2).
fn beta_cf(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let clamp = |v: f64| if v.abs() < FPMIN { FPMIN } else { v };
    // B_0 = 1 - (a + b) x / (a + 1) = ((1 - b) + (a + b) y) / (a + 1), the same choice as B_m.
    let b0 = if (1.0 - b).abs() + (a + b) * y <= (a + 1.0) + (a + b) * x {
        ((1.0 - b) + (a + b) * y) / (a + 1.0)
    } else {
        1.0 - (a + b) * x / (a + 1.0)
    };
    let mut h = clamp(b0);
    let mut c = h;
    let mut d = 0.0;
    for m in 1..=MAX_CF_ITER {
        let m = m as f64;
        let am = m * (a + m);
        let den = (a + 2.0 * m - 1.0) * (a + 2.0 * m + 1.0);
        let (p, q) = (
            (a - 1.0) * (1.0 - b) + 2.0 * am,
            (a - 1.0) * (a + b) + 2.0 * am,
        );
        // p + q = den: take whichever of (p + y q) and (den - x q) rounds less.
        let bm = if p.abs() + (y * q).abs() <= den.abs() + (x * q).abs() {
            (p + y * q) / den
        } else {
            1.0 - x * q / den
        };
        let num = (a + m - 1.0) * (a + b + m - 1.0) * m * (b - m) * x * x
            / ((a + 2.0 * m - 2.0) * (a + 2.0 * m - 1.0) * (a + 2.0 * m - 1.0) * (a + 2.0 * m));
        d = 1.0 / clamp(bm + num * d);
        c = clamp(bm + num / c);
        let del = c * d;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    1.0 / h
}

/// Regularized incomplete beta `(I_x(a, b), 1 - I_x(a, b))`, given `x`, `y = 1 - x` and their
/// logarithms, all computed accurately by the caller (`1 - x` and `ln x` lose digits when x is
/// near 1). Uses `I_x(a, b) = 1 - I_y(b, a)` beyond `x > (a + 1) / (a + b + 2)` (tested as
/// `y (a + b + 2) < b + 1`, which stays exact when x rounds to 1); the side computed directly keeps
/// full relative precision however small it is.
fn beta_inc(a: f64, b: f64, x: f64, y: f64, ln_x: f64, ln_y: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    if y <= 0.0 {
        return (1.0, 0.0);
    }
    let front = (a * ln_x + b * ln_y - ln_beta(a, b)).exp();
    if y * (a + b + 2.0) < b + 1.0 {
        let ic = front * beta_cf(b, a, y, x) / b;
        (1.0 - ic, ic)
    } else {
        let i = front * beta_cf(a, b, x, y) / a;
        (i, 1.0 - i)
    }
}

/// Regularized incomplete gamma `(P(a, x), Q(a, x) = 1 - P)`, `Q = Gamma(a, x) / Gamma(a)`, x >= 0
/// (Numerical Recipes §6.2), the side computed directly at full relative precision: series for
/// `P` when `x < a + 1`,
/// `P(a, x) = e^-x x^a / Gamma(a) * sum_n x^n / (a (a + 1) ... (a + n))`, else the Lentz continued
/// fraction `Q(a, x) = e^-x x^a / Gamma(a) * 1 / (x + 1 - a - 1 (1 - a) / (x + 3 - a - ...))`.
fn gamma_pq(a: f64, x: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    let ln_front = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..MAX_CF_ITER {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * EPS {
                break;
            }
        }
        let p = sum * ln_front.exp();
        (p, 1.0 - p)
    } else {
        let clamp = |v: f64| if v.abs() < FPMIN { FPMIN } else { v };
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / FPMIN;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..=MAX_CF_ITER {
            let i = i as f64;
            let an = -i * (i - a);
            b += 2.0;
            d = 1.0 / clamp(an * d + b);
            c = clamp(b + an / c);
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < EPS {
                break;
            }
        }
        let q = ln_front.exp() * h;
        (1.0 - q, q)
    }
}

/// Standard normal `(P(Z > z), P(0 < Z < z))` for z >= 0, each at full relative precision:
/// `P(Z > z) = erfc(z / sqrt 2) / 2`, `P(0 < Z < z) = erf(z / sqrt 2) / 2`, with
/// `erf(w) = P(1/2, w^2)` and `erfc(w) = Q(1/2, w^2)`.
fn normal_tail_and_central(z: f64) -> (f64, f64) {
    let (p, q) = gamma_pq(0.5, 0.5 * z * z);
    (0.5 * q, 0.5 * p)
}

// ---------------------------------------------------------------------------------------------
// Quantiles
// ---------------------------------------------------------------------------------------------

/// Lower-tail normal quantile for q in (0, 0.5] by Acklam's rational approximation
/// (relative error < 1.15e-9), before refinement.
fn acklam(q: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    if q < 0.02425 {
        let r = (-2.0 * q.ln()).sqrt();
        (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
            / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
    } else {
        let u = q - 0.5;
        let r = u * u;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * u
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The p-quantile `z` of the standard normal distribution, `Phi(z) = p`.
///
/// Acklam's approximation refined by Halley steps on `Phi` (computed from `erfc` via the
/// incomplete gamma function): `e = Phi(x) - p`, `u = e sqrt(2 pi) e^(x^2/2)`,
/// `x <- x - u / (1 + x u / 2)`; accurate to about 1e-15 relative. Symmetric: the upper half is
/// `-z(1 - p)`, so both tails keep full relative precision.
///
/// Returns `-inf` / `+inf` for p = 0 / 1, and NaN for p NaN or outside [0, 1].
pub fn normal_quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    // q = 1 - p is exact for p in [0.5, 1] (Sterbenz).
    let upper = p > 0.5;
    let q = if upper { 1.0 - p } else { p };
    let mut x = acklam(q);
    for _ in 0..3 {
        // e = Phi(x) - q (x <= 0), from the side accurate near the root (1/2 - q is exact).
        let (tail, central) = normal_tail_and_central(-x);
        let e = if q > 0.25 {
            (0.5 - q) - central
        } else {
            tail - q
        };
        let u = e * (2.0 * PI).sqrt() * (0.5 * x * x).exp();
        let next = x - u / (1.0 + 0.5 * x * u);
        if !next.is_finite() {
            break; // deep subnormal tail: e^(x^2/2) overflows; keep the approximation
        }
        let done = (next - x).abs() <= 1e-15 * next.abs();
        x = next;
        if done {
            break;
        }
    }
    if upper {
        -x
    } else {
        x
    }
}

/// Upper tail `P(T > t)`, central part `P(0 < T < t) = 1/2 - P(T > t)` and density `f(t)` of
/// Student's t with `dof` degrees of freedom, t >= 0; the two probabilities are each accurate to
/// their own magnitude (the central part matters for p near 1/2).
///
/// For t > 0 (Abramowitz & Stegun 26.7.1, Numerical Recipes 6.14.9):
/// `CDF(t) = 1 - 0.5 * I_{dof/(dof+t^2)}(dof/2, 1/2)`, so `P(T > t) = 0.5 * I_x(dof/2, 1/2)`;
/// `f(t) = (1 + t^2/dof)^(-(dof+1)/2) / (sqrt(dof) B(dof/2, 1/2))`.
/// With `r2 = t^2/dof`: `x = 1/(1+r2)`, `1 - x = r2/(1+r2)`, `ln x = -ln1p(r2)`, taken in forms
/// that neither cancel (x near 1, dof huge) nor overflow (t near f64::MAX).
fn t_tail_and_pdf(t: f64, dof: f64) -> (f64, f64, f64) {
    let r = t / dof.sqrt();
    let (x, y, ln_x, ln_y) = if r > 1e150 {
        let inv = 1.0 / (r * r);
        let ln_y = -inv.ln_1p();
        let ln_x = -2.0 * r.ln() + ln_y;
        (ln_x.exp(), ln_y.exp(), ln_x, ln_y)
    } else {
        let r2 = r * r;
        let ln_x = -r2.ln_1p();
        let ln_y = if r2 > 1.0 {
            -(1.0 / r2).ln_1p()
        } else {
            r2.ln() + ln_x
        };
        (1.0 / (1.0 + r2), r2 / (1.0 + r2), ln_x, ln_y)
    };
    let a = 0.5 * dof;
    let lnb = ln_beta(a, 0.5);
    let (i, ic) = beta_inc(a, 0.5, x, y, ln_x, ln_y);
    let pdf = ((a + 0.5) * ln_x - 0.5 * dof.ln() - lnb).exp();
    (0.5 * i, 0.5 * ic, pdf)
}

/// Above this dof the quantile comes from the expansion in 1/dof ([`t_upper_expansion`]), whose
/// truncation error there is below 1e-20 relative, instead of the incomplete beta function (whose
/// continued fraction would overflow in `a^2` long before dof reaches f64::MAX).
const LARGE_DOF: f64 = 1e10;

/// Cornish-Fisher expansion of the t quantile in 1/dof around the normal quantile z
/// (Abramowitz & Stegun 26.7.5): `t = z + g1/n + g2/n^2 + g3/n^3 + g4/n^4`,
/// `g1 = (z^3 + z) / 4`, `g2 = (5z^5 + 16z^3 + 3z) / 96`, `g3 = (3z^7 + 19z^5 + 17z^3 - 15z) / 384`,
/// `g4 = (79z^9 + 776z^7 + 1482z^5 - 1920z^3 - 945z) / 92160`.
fn t_upper_expansion(q: f64, dof: f64) -> f64 {
    let z = -normal_quantile(q);
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    let w = 1.0 / dof;
    z + w * (g1 + w * (g2 + w * (g3 + w * g4)))
}

/// The t >= 0 with `P(T > t) = q`, q in (0, 0.5], dof > 0 (not NaN).
fn t_upper_quantile(q: f64, dof: f64) -> f64 {
    if q >= 0.5 {
        0.0
    } else if dof > LARGE_DOF {
        t_upper_expansion(q, dof)
    } else {
        t_upper_quantile_beta(q, dof)
    }
}

/// [`t_upper_quantile`] from the incomplete beta function, dof finite: bracket by doubling, then
/// Newton steps (`d P(T > t) / dt = -f(t)`) that fall back to bisection when they leave the
/// bracket.
fn t_upper_quantile_beta(q: f64, dof: f64) -> f64 {
    // Start from the first two terms of the expansion, z + (z^3 + z) / (4 dof).
    let z = -normal_quantile(q);
    let guess = z + (z * z * z + z) / (4.0 * dof);
    let mut lo = 0.0;
    let mut hi = guess.max(1.0);
    loop {
        let (tail, _, _) = t_tail_and_pdf(hi, dof);
        if tail <= q {
            break;
        }
        lo = hi;
        hi *= 2.0;
        if !hi.is_finite() {
            return f64::INFINITY;
        }
    }
    let mut t = if guess >= lo && guess <= hi {
        guess
    } else {
        0.5 * (lo + hi)
    };
    for _ in 0..500 {
        let (tail, central, pdf) = t_tail_and_pdf(t, dof);
        // Newton step on the side that is accurate near the root: for q > 1/4 on
        // `P(0 < T < t) = 1/2 - q` (1/2 - q is exact), else on `ln P(T > t) = ln q` in `ln t`,
        // exact in one step for power-law tails: `ln t <- ln t + ln(P / q) P / (t f(t))`.
        let (above, next) = if q > 0.25 {
            let f = (0.5 - q) - central;
            (f > 0.0, t + f / pdf)
        } else {
            let g = (tail / q).ln();
            (g > 0.0, t * (g * tail / (t * pdf)).exp())
        };
        if next == t {
            return t;
        }
        if above {
            lo = t;
        } else {
            hi = t;
        }
        if (next - t).abs() <= 1e-14 * t {
            return next; // quadratic convergence: the step after this one is below rounding
        }
        t = if next >= lo && next <= hi {
            next
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            return t;
        }
    }
    t
}

/// The p-quantile of Student's t distribution with `dof` degrees of freedom: `P(T <= t) = p`.
///
/// Exact up to floating point (within 1e-14 relative of 60-digit references for dof in
/// [0.5, 1e9], p in [1e-14, 1 - 1e-9]): the CDF `1 - 0.5 * I_{dof/(dof+t^2)}(dof/2, 1/2)` (t > 0)
/// from the continued fraction of the regularized incomplete beta function, inverted by a
/// bracketed Newton iteration. Real-valued `dof` is allowed (`dof > 0`); above 1e10 the
/// expansion in 1/dof around [`normal_quantile`] (A&S 26.7.5) takes over, and `dof = +inf`
/// gives [`normal_quantile`] itself. Symmetric:
/// `q(1 - p) = -q(p)`, and each half is solved in its own tail, so small tails keep full
/// relative precision.
///
/// Returns `-inf` / `+inf` for p = 0 / 1, and NaN when p is NaN or outside [0, 1], or dof is NaN
/// or <= 0.
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) || dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    if p > 0.5 {
        t_upper_quantile(1.0 - p, dof)
    } else {
        -t_upper_quantile(p, dof)
    }
}

/// The two-sided Student's t factor `t_{1-beta/2, samples-1}` at `confidence = 1 - beta`
/// (e.g. 0.9 gives `t_{0.95, n-1}`): `|mean - mu| <= t * s / sqrt(n)` with probability
/// `confidence`. None when `samples < 2` or `confidence` is not in (0, 1).
pub fn two_sided_t(confidence: f64, samples: u32) -> Option<f64> {
    if samples < 2 || !(confidence > 0.0 && confidence < 1.0) {
        return None;
    }
    // beta/2 directly: 1 - confidence is exact for confidence in [0.5, 1), unlike 1 - (1 + c) / 2.
    Some(t_upper_quantile(
        0.5 * (1.0 - confidence),
        f64::from(samples - 1),
    ))
}

/// Noise bound of HJJ 2010 after `samples` passes: `t_{1-beta/2, i-1} * sqrt(V / i)`, with `V`
/// the sample variance of the per-pass estimates and `confidence = 1 - beta`. None where
/// [`two_sided_t`] is None, or `variance` is negative or NaN.
pub fn noise_bound(confidence: f64, samples: u32, variance: f64) -> Option<f64> {
    if variance.is_nan() || variance < 0.0 {
        return None;
    }
    let t = two_sided_t(confidence, samples)?;
    Some(t * (variance / f64::from(samples)).sqrt())
}

// ---------------------------------------------------------------------------------------------
// What the passes have not shown yet (rare branches, issue "a bound that never claims more than
// it knows")
// ---------------------------------------------------------------------------------------------

/// Exposure at which a branch never drawn counts as absent rather than unseen: with `E` the sum
/// over passes of its probability, `P(no draw) = prod (1 - m_i) <= exp(-E)`, 5% at `E = 3` (the
/// rule of three: zero events in exposure 3 bound the rate at 95%).
pub const ABSENT_BRANCH_EXPOSURE: f64 = 3.0;

/// Passes a pixel needs before its bound counts toward `--target-error`: the Student-t factor
/// of the noise bound is within 10% of its limit from 16 passes on at 90% (1.753 against 1.645),
/// and a sample variance of fewer passes is itself too noisy to stop on.
pub const MIN_BOUNDED_PASSES: u32 = 16;

/// Default window radius (pixels) of [`pooled_variance`] for pixels whose camera paths branch:
/// on the rare-event scenes (tests/rare_events.rs) radius 0 leaves 19 of 4096 pixels off by more
/// than 5x their 90% bound after 200 passes, radius 1 none (docs/validation.md).
pub const POOLING_RADIUS: u32 = 1;

/// A pixel's evidence of its camera paths' discrete choices (Fresnel's reflect-or-refract at
/// glass, `ErrorStats.branches`), per level: the first branching vertex of the path, and the
/// later ones together. `exposure` is the sum over passes of the probability that the level
/// takes its less likely branch, `draws` the passes that did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchEvidence {
    pub exposure: [f64; 2],
    pub draws: [f64; 2],
}

impl BranchEvidence {
    /// From `ErrorStats.branches`: `[exposure_0, draws_0, exposure_1, draws_1]`.
    pub fn from_branches(b: [f32; 4]) -> BranchEvidence {
        BranchEvidence {
            exposure: [b[0] as f64, b[2] as f64],
            draws: [b[1] as f64, b[3] as f64],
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

/// Bias estimate of a kernel density estimate of radius `radius` (HJJ 2010, DESIGN.md §2):
/// `B ~= (R^2 / 2) * k2 * Laplacian(L)`, with `k2` = [`Kernel::second_moment`] of the density
/// kernel and `laplacian` the estimated `Laplacian(L)` (world units). Signed; the error uses |B|.
pub fn bias_estimate(kernel: Kernel, radius: f64, laplacian: f64) -> f64 {
    0.5 * radius * radius * kernel.second_moment() * laplacian
}

// ---------------------------------------------------------------------------------------------
// Kernels
// ---------------------------------------------------------------------------------------------

/// Radial 2D density-estimation kernels `K(t)`, `t = d / R`, supported on the unit disc and
/// normalized so that `integral_disc K(|u|) du = 1`; in world units the weight of a photon at
/// distance d is `K(d / R) / R^2`, and its Laplacian w.r.t. the lookup point
/// `laplacian(d / R) / R^4`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// `K = 1/pi`: the box of plain (S)PPM, `1 / (pi R^2)` in world units.
    Box,
    /// `K = 3/pi (1 - t^2)^2`, the 2D biweight (C^1: `K(1) = K'(1) = 0`).
    Biweight,
}

impl Kernel {
    /// `K(t)` in f64; 0 outside the unit disc (and for NaN). Even in t.
    fn weight_f64(self, t: f64) -> f64 {
        if t.is_nan() || t.abs() > 1.0 {
            return 0.0;
        }
        match self {
            Kernel::Box => FRAC_1_PI,
            Kernel::Biweight => {
                let s = 1.0 - t * t;
                3.0 * FRAC_1_PI * s * s
            }
        }
    }

    /// 2D Laplacian of `K(|u|)` at `|u| = t`, f64; see [`Kernel::laplacian`].
    fn laplacian_f64(self, t: f64) -> Option<f64> {
        match self {
            Kernel::Box => None,
            Kernel::Biweight if t.is_nan() || t.abs() > 1.0 => Some(0.0),
            Kernel::Biweight => Some(24.0 * FRAC_1_PI * (2.0 * t * t - 1.0)),
        }
    }

    /// The kernel value `K(t)`: Box `1/pi`, Biweight `3/pi (1 - t^2)^2`; 0 for `|t| > 1` or NaN.
    pub fn weight(&self, t: f32) -> f32 {
        self.weight_f64(f64::from(t)) as f32
    }

    /// `k2 = integral_disc K(|u|) u_x^2 du`. In polar coordinates, with
    /// `integral_0^2pi cos^2 = pi`: `k2 = pi * integral_0^1 K(r) r^3 dr`, so
    /// Box: `pi * (1/pi) * 1/4 = 1/4`;
    /// Biweight: `3 * integral_0^1 r^3 (1 - r^2)^2 dr = (3/2) * integral_0^1 s (1 - s)^2 ds
    /// = (3/2) B(2, 3) = (3/2)(1/12) = 1/8`.
    pub fn second_moment(&self) -> f64 {
        match self {
            Kernel::Box => 0.25,
            Kernel::Biweight => 0.125,
        }
    }

    /// The 2D Laplacian of `K(|u|)` w.r.t. u at `|u| = t`: for a radial function
    /// `Laplacian = K'' + K'/t`. Biweight: `K' = -(12/pi) t (1 - t^2)`,
    /// `K'' = -(12/pi)(1 - 3 t^2)`, so `Laplacian = (24/pi)(2 t^2 - 1)` (0 for `|t| > 1`; it jumps
    /// at t = 1, where the biweight is only C^1).
    ///
    /// None for Box: its Laplacian is not a function (a ring of delta derivatives at t = 1). Use
    /// [`Kernel::laplacian_for_bias`] to estimate `Laplacian(L)` whatever the density kernel.
    pub fn laplacian(&self, t: f32) -> Option<f32> {
        self.laplacian_f64(f64::from(t)).map(|v| v as f32)
    }

    /// The kernel Laplacian to accumulate for the progressive estimate of `Laplacian(L)`: the
    /// kernel's own where it has one, else (Box) the biweight's. Any smooth kernel estimates the
    /// density's derivatives; the bias formula then takes `k2` of the density kernel
    /// ([`bias_estimate`]), so a box density estimate gets its bias from `k2 = 1/4` and a
    /// biweight-estimated Laplacian.
    pub fn laplacian_for_bias(&self, t: f32) -> f32 {
        self.laplacian(t)
            .or_else(|| Kernel::Biweight.laplacian(t))
            .unwrap_or(0.0)
    }
}

/// Chi-square survival function `P(X > x)` for `dof` degrees of freedom: the regularized upper
/// incomplete gamma function `Q(dof / 2, x / 2)` (Abramowitz & Stegun 26.4.19), the p-value of
/// Pearson's chi-square statistic `x`. 1 for `x <= 0`; NaN for NaN input or `dof <= 0`.
pub fn chi_square_survival(x: f64, dof: f64) -> f64 {
    if x.is_nan() || dof.is_nan() || dof <= 0.0 || dof.is_infinite() {
        return f64::NAN;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    gamma_pq(0.5 * dof, 0.5 * x).1.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_1_SQRT_2;

    /// Upper-tail critical values of the chi-square table (6 decimals): the survival function
    /// gives back the tail probability, rel 2e-6 (the table's rounding).
    #[test]
    fn chi_square_survival_table_values() {
        let table = [
            (3.841459, 1.0, 0.05),
            (6.634897, 1.0, 0.01),
            (10.827566, 1.0, 0.001),
            (11.070498, 5.0, 0.05),
            (20.515006, 5.0, 0.001),
            (18.307038, 10.0, 0.05),
            (23.209251, 10.0, 0.01),
            (43.772972, 30.0, 0.05),
            (124.342113, 100.0, 0.05),
            (149.449252, 100.0, 0.001),
        ];
        for (x, dof, want) in table {
            let got = chi_square_survival(x, dof);
            assert!(rel(got, want) < 2e-6, "Q({x}; {dof}) = {got}, table {want}");
        }
    }

    /// Even dof = 2k: `Q = e^(-x/2) sum_{i<k} (x/2)^i / i!` (A&S 26.4.21), rel 1e-12, on both
    /// sides of `x = dof` (series and continued fraction) and deep in the tail.
    #[test]
    fn chi_square_survival_even_dof_closed_form() {
        let closed = |x: f64, k: u32| {
            let y = 0.5 * x;
            let (mut term, mut sum) = (1.0, 0.0);
            for i in 0..k {
                if i > 0 {
                    term *= y / i as f64;
                }
                sum += term;
            }
            (-y).exp() * sum
        };
        for (x, k) in [
            (4.0, 1),
            (0.5, 2),
            (7.0, 2),
            (15.0, 10),
            (30.0, 10),
            (80.0, 10),
        ] {
            let (got, want) = (chi_square_survival(x, 2.0 * k as f64), closed(x, k));
            assert!(
                rel(got, want) < 1e-12,
                "Q({x}; {}) = {got}, closed form {want}",
                2 * k
            );
        }
        for (x, k) in [(150.0, 100), (250.0, 100), (400.0, 100)] {
            let (got, want) = (chi_square_survival(x, 2.0 * k as f64), closed(x, k));
            assert!(
                rel(got, want) < 1e-10,
                "Q({x}; {}) = {got}, closed form {want}",
                2 * k
            );
        }
    }

    #[test]
    fn chi_square_survival_edges_and_bad_input() {
        assert_eq!(chi_square_survival(0.0, 3.0), 1.0);
        assert_eq!(chi_square_survival(-1.0, 3.0), 1.0);
        assert_eq!(chi_square_survival(f64::INFINITY, 3.0), 0.0);
        for (x, dof) in [(f64::NAN, 3.0), (1.0, 0.0), (1.0, -2.0), (1.0, f64::NAN)] {
            assert!(chi_square_survival(x, dof).is_nan(), "Q({x}; {dof})");
        }
        let values: Vec<f64> = (1..50)
            .map(|i| chi_square_survival(i as f64, 10.0))
            .collect();
        assert!(
            values.windows(2).all(|w| w[1] < w[0]),
            "not decreasing in x"
        );
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Textbook table values (6 decimals), rel 1e-6.
    #[test]
    fn t_quantile_table_values() {
        let table = [
            (0.95, 1.0, 6.313752),
            (0.95, 2.0, 2.919986),
            (0.975, 5.0, 2.570582),
            (0.95, 10.0, 1.812461),
            (0.975, 30.0, 2.042272),
            (0.995, 100.0, 2.625891),
            (0.75, 10.0, 0.699812),
            (0.9, 1000.0, 1.282399),
        ];
        for (p, dof, want) in table {
            let got = student_t_quantile(p, dof);
            assert!(rel(got, want) < 1e-6, "t({p}, {dof}) = {got}, table {want}");
        }
    }

    /// 20-digit values from mpmath (bisection on `betainc` at 80 digits), rel 1e-12: covers
    /// fractional dof, deep tails, p next to 1/2 and dof up to 1e9.
    #[test]
    fn t_quantile_high_precision() {
        let reference = [
            (0.95, 1.0, 6.313_751_514_675_038),
            (0.95, 2.0, 2.919_985_580_353_724_2),
            (0.975, 5.0, 2.570_581_835_636_314_8),
            (0.95, 10.0, 1.812_461_122_811_675_9),
            (0.975, 30.0, 2.042_272_456_301_237_9),
            (0.995, 100.0, 2.625_890_521_438_017_6),
            (0.75, 10.0, 0.699_812_061_312_431_7),
            (0.9, 1000.0, 1.282_398_721_460_924_6),
            (0.999, 3.0, 10.214_531_852_407_383),
            (0.9999, 1.0, 3_183.098_757_118_501_5),
            (0.9, 0.5, 10.270_324_410_234_511),
            (0.99, 2.5, 5.353_111_173_030_872_3),
            (0.95, 1e6, 1.644_855_150_722_040_1),
            (0.975, 1e9, 1.959_963_986_912_325),
            (1.0 - 1e-12, 1.0, 318_316_927_901.779_65),
            (1.0 - 1e-12, 7.0, 104.022_158_190_370_55),
            (0.500_000_1, 10.0, 2.569_978_033_577_800_6e-7),
            (0.5 + 1e-12, 33.0, 2.525_631_197_392_973_3e-12),
            (0.5 + 1e-12, 1e9, 2.506_572_824_328_503_7e-12),
        ];
        for (p, dof, want) in reference {
            let got = student_t_quantile(p, dof);
            assert!(
                rel(got, want) < 1e-12,
                "t({p}, {dof}) = {got}, mpmath {want}"
            );
            let low = student_t_quantile(1.0 - p, dof);
            assert!(rel(low, -want) < 1e-12, "t({}, {dof}) = {low}", 1.0 - p);
        }
    }

    /// Closed forms: dof 1 `tan(pi (p - 1/2))`, dof 2 `(2p - 1) / sqrt(2 p (1 - p))`, dof 4
    /// `sign * 2 sqrt(cos(acos(sqrt a) / 3) / sqrt a - 1)`, `a = 4 p (1 - p)`.
    #[test]
    fn t_quantile_closed_forms() {
        for i in 1..200 {
            let p = f64::from(i) / 200.0;
            let t1 = (PI * (p - 0.5)).tan();
            let t2 = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            let a = 4.0 * p * (1.0 - p);
            let t4 =
                (p - 0.5).signum() * 2.0 * ((a.sqrt().acos() / 3.0).cos() / a.sqrt() - 1.0).sqrt();
            for (dof, want) in [(1.0, t1), (2.0, t2), (4.0, t4)] {
                let got = student_t_quantile(p, dof);
                let err = (got - want).abs();
                assert!(
                    err <= 1e-12 * want.abs().max(1.0),
                    "t({p}, {dof}) = {got}, exact {want}"
                );
            }
        }
    }

    #[test]
    fn t_quantile_roundtrips_through_cdf() {
        for dof in [0.3, 1.0, 1.5, 3.0, 17.0, 250.0, 1e4, 1e7, 1e9] {
            for q in [1e-15, 1e-9, 1e-4, 0.01, 0.1, 0.3, 0.49] {
                let t = t_upper_quantile(q, dof);
                let (tail, central, _) = t_tail_and_pdf(t, dof);
                assert!(
                    rel(central, 0.5 - q) < 1e-12,
                    "dof {dof}: P(0 < T < {t}) = {central}"
                );
                assert!(
                    rel(tail, q) < 1e-12,
                    "dof {dof}: P(T > {t}) = {tail}, want {q}"
                );
            }
        }
    }

    /// The expansion that serves dof > 1e10 agrees with the incomplete beta path where both are
    /// exact (and is already close at dof 1e3), and stays finite up to f64::MAX.
    #[test]
    fn t_quantile_large_dof_expansion() {
        for q in [1e-12, 1e-6, 0.001, 0.025, 0.1, 0.3, 0.45] {
            for dof in [1e8, 1e9, 1e10, 1e11] {
                let (a, b) = (t_upper_expansion(q, dof), t_upper_quantile_beta(q, dof));
                assert!(
                    rel(a, b) < 1e-13,
                    "q {q}, dof {dof}: expansion {a}, beta {b}"
                );
            }
            let (a, b) = (t_upper_expansion(q, 1e3), t_upper_quantile_beta(q, 1e3));
            assert!(rel(a, b) < 1e-9, "q {q}, dof 1e3: expansion {a}, beta {b}");
            let z = -normal_quantile(q);
            let t = student_t_quantile(q, 1e15);
            assert!(rel(t, -z) < 1e-13, "q {q}, dof 1e15: {t}");
            for dof in [1e100, f64::MAX] {
                assert_eq!(student_t_quantile(q, dof), -z, "q {q}, dof {dof}");
            }
        }
    }

    #[test]
    fn t_quantile_normal_limit() {
        for i in 1..100 {
            let p = f64::from(i) / 100.0;
            let z = normal_quantile(p);
            let t = student_t_quantile(p, 1e9);
            assert!(
                (t - z).abs() <= 1e-6 * z.abs().max(1e-3),
                "p {p}: t {t}, z {z}"
            );
            assert_eq!(student_t_quantile(p, f64::INFINITY), z);
        }
        for p in [1e-10, 1e-6, 1.0 - 1e-6] {
            let z = normal_quantile(p);
            assert!(rel(student_t_quantile(p, 1e9), z) < 1e-6);
        }
        // Converges towards the normal from above as dof grows.
        let mut last = f64::INFINITY;
        for dof in [1.0, 2.0, 5.0, 30.0, 1e3, 1e6, 1e9] {
            let t = student_t_quantile(0.975, dof);
            assert!(t < last && t > normal_quantile(0.975), "dof {dof}: {t}");
            last = t;
        }
    }

    #[test]
    fn t_quantile_symmetric_and_monotone() {
        for dof in [0.7, 1.0, 2.0, 9.0, 100.0, 1e5, 1e9] {
            assert_eq!(student_t_quantile(0.5, dof), 0.0);
            let mut last = f64::NEG_INFINITY;
            for i in 1..1000 {
                let p = f64::from(i) / 1000.0;
                let t = student_t_quantile(p, dof);
                assert!(t > last, "dof {dof}: t({p}) = {t} after {last}");
                last = t;
                let mirror = student_t_quantile(1.0 - p, dof);
                assert!(
                    (mirror + t).abs() <= 1e-12 * t.abs(),
                    "dof {dof}, p {p}: {mirror}"
                );
            }
        }
    }

    #[test]
    fn t_quantile_bad_input_is_nan() {
        for (p, dof) in [
            (f64::NAN, 3.0),
            (-0.1, 3.0),
            (1.5, 3.0),
            (0.9, 0.0),
            (0.9, -2.0),
            (0.9, f64::NAN),
            (0.9, f64::NEG_INFINITY),
        ] {
            assert!(student_t_quantile(p, dof).is_nan(), "p {p}, dof {dof}");
        }
        assert_eq!(student_t_quantile(0.0, 3.0), f64::NEG_INFINITY);
        assert_eq!(student_t_quantile(1.0, 3.0), f64::INFINITY);
        // Heavy tails of tiny dof: huge but never a panic.
        assert!(student_t_quantile(0.999, 0.01) > 1e100);
    }

    #[test]
    fn normal_quantile_values() {
        assert!(rel(normal_quantile(0.975), 1.959_963_984_540_054_2) < 1e-14);
        assert!(rel(normal_quantile(0.95), 1.644_853_626_951_472_7) < 1e-14);
        assert!(rel(normal_quantile(0.99), 2.326_347_874_040_841) < 1e-14);
        assert!(rel(normal_quantile(0.6), 0.253_347_103_135_799_8) < 1e-14);
        assert!(rel(normal_quantile(1e-10), -6.361_340_902_404_056) < 1e-14);
        assert!(rel(normal_quantile(1.0 - 1e-10), 6.361_340_902_404_056) < 1e-6);
        assert!(normal_quantile(0.5).abs() < 1e-16);
        for i in 1..1000 {
            let p = f64::from(i) / 1000.0;
            let z = normal_quantile(p);
            assert!((normal_quantile(1.0 - p) + z).abs() <= 1e-14 * z.abs());
            let (tail, central) = normal_tail_and_central(z.abs());
            let cdf = if z < 0.0 { tail } else { 0.5 + central };
            assert!(rel(cdf, p) < 1e-14, "p {p}: Phi({z}) = {cdf}");
        }
        let deep = normal_quantile(1e-300);
        let (tail, _) = normal_tail_and_central(-deep);
        assert!(deep.is_finite() && rel(tail, 1e-300) < 1e-12, "{deep}");
        // Next to 1/2: z = sqrt(2 pi) (p - 1/2) (1 + O((p - 1/2)^2)).
        let z = normal_quantile(0.5 + 1e-9);
        assert!(
            rel(z, (2.0 * PI).sqrt() * (0.5 + 1e-9 - 0.5)) < 1e-14,
            "{z}"
        );
        assert!(normal_quantile(1e-320).is_finite());
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
        for p in [f64::NAN, -1e-9, 1.0 + 1e-9] {
            assert!(normal_quantile(p).is_nan());
        }
    }

    #[test]
    fn two_sided_t_factor() {
        let t = two_sided_t(0.9, 11).unwrap();
        assert!(rel(t, 1.812_461_122_811_675_9) < 1e-12);
        let t = two_sided_t(0.95, 6).unwrap();
        assert!(rel(t, 2.570_581_835_636_314_8) < 1e-12);
        let t = two_sided_t(0.9, 2).unwrap();
        assert!(rel(t, 6.313_751_514_675_038) < 1e-12);
        assert!(rel(two_sided_t(0.9, u32::MAX).unwrap(), normal_quantile(0.95)) < 1e-9);
        for (c, n) in [
            (0.9, 1),
            (0.9, 0),
            (0.0, 10),
            (1.0, 10),
            (-0.5, 10),
            (f64::NAN, 10),
        ] {
            assert_eq!(two_sided_t(c, n), None, "confidence {c}, samples {n}");
        }
        let bound = noise_bound(0.9, 11, 4.0).unwrap();
        assert!(rel(bound, 1.812_461_122_811_675_9 * (4.0_f64 / 11.0).sqrt()) < 1e-12);
        assert_eq!(noise_bound(0.9, 11, -1.0), None);
        assert_eq!(noise_bound(0.9, 11, f64::NAN), None);
        assert_eq!(noise_bound(0.9, 1, 1.0), None);
        assert_eq!(
            bias_estimate(Kernel::Biweight, 2.0, 3.0),
            0.5 * 4.0 * 0.125 * 3.0
        );
        assert_eq!(
            bias_estimate(Kernel::Box, 2.0, -3.0),
            -0.5 * 4.0 * 0.25 * 3.0
        );
    }

    /// Polar midpoint rule over the unit disc of `g(r, theta)`.
    fn disc_integral(g: impl Fn(f64, f64) -> f64) -> f64 {
        let (nr, nt) = (4000, 64);
        let (dr, dt) = (1.0 / f64::from(nr), 2.0 * PI / f64::from(nt));
        let mut sum = 0.0;
        for i in 0..nr {
            let r = (f64::from(i) + 0.5) * dr;
            for j in 0..nt {
                let theta = (f64::from(j) + 0.5) * dt;
                sum += g(r, theta) * r * dr * dt;
            }
        }
        sum
    }

    #[test]
    fn kernels_normalized_with_stated_second_moment() {
        for k in [Kernel::Box, Kernel::Biweight] {
            let total = disc_integral(|r, _| k.weight_f64(r));
            assert!((total - 1.0).abs() < 1e-6, "{k:?}: integral {total}");
            let k2 = disc_integral(|r, th| k.weight_f64(r) * (r * th.cos()).powi(2));
            assert!((k2 - k.second_moment()).abs() < 1e-4, "{k:?}: k2 {k2}");
            let k2y = disc_integral(|r, th| k.weight_f64(r) * (r * th.sin()).powi(2));
            assert!(
                (k2y - k.second_moment()).abs() < 1e-4,
                "{k:?}: k2 (y) {k2y}"
            );
        }
    }

    #[test]
    fn kernel_weights() {
        assert_eq!(Kernel::Box.weight(0.3), std::f32::consts::FRAC_1_PI);
        assert!((Kernel::Biweight.weight(0.0) - 3.0 * std::f32::consts::FRAC_1_PI).abs() < 1e-6);
        for k in [Kernel::Box, Kernel::Biweight] {
            for t in [1.0001, 2.0, f32::INFINITY, f32::NAN] {
                assert_eq!(k.weight(t), 0.0, "{k:?} at {t}");
            }
            for i in 0..=100 {
                let t = i as f32 / 100.0;
                assert!((f64::from(k.weight(t)) - k.weight_f64(f64::from(t))).abs() < 1e-6);
            }
        }
        assert_eq!(Kernel::Biweight.weight(1.0), 0.0);
    }

    /// Five-point finite-difference Laplacian of `K(|u|)` at several radii and directions.
    #[test]
    fn biweight_laplacian_matches_finite_differences() {
        let k = Kernel::Biweight;
        let f = |x: f64, y: f64| k.weight_f64((x * x + y * y).sqrt());
        let h = 1e-4;
        for t in [0.05, 0.2, 0.4, 0.5, FRAC_1_SQRT_2, 0.8, 0.95] {
            for phi in [0.0, 0.7, 2.0, 4.5] {
                let (x, y) = (t * f64::cos(phi), t * f64::sin(phi));
                let fd = (f(x + h, y) + f(x - h, y) + f(x, y + h) + f(x, y - h) - 4.0 * f(x, y))
                    / (h * h);
                let exact = k.laplacian_f64(t).unwrap();
                assert!(
                    (fd - exact).abs() < 1e-5,
                    "t {t}, phi {phi}: fd {fd}, exact {exact}"
                );
                let single = f64::from(k.laplacian(t as f32).unwrap());
                assert!((single - exact).abs() < 1e-5);
            }
        }
        // Divergence theorem: integral of the Laplacian = 2 pi K'(1) = 0.
        let flux = disc_integral(|r, _| k.laplacian_f64(r).unwrap());
        assert!(flux.abs() < 1e-6, "{flux}");
        assert_eq!(k.laplacian(1.5), Some(0.0));
        assert_eq!(k.laplacian(f32::NAN), Some(0.0));
    }

    #[test]
    fn box_laplacian_falls_back_to_biweight() {
        assert_eq!(Kernel::Box.laplacian(0.3), None);
        for t in [0.0, 0.3, 0.9, 1.2] {
            assert_eq!(
                Kernel::Box.laplacian_for_bias(t),
                Kernel::Biweight.laplacian(t).unwrap()
            );
            assert_eq!(
                Kernel::Biweight.laplacian_for_bias(t),
                Kernel::Biweight.laplacian(t).unwrap()
            );
        }
    }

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
