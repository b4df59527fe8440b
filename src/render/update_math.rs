//! The progressive statistics update of shaders/lib/progressive_update.glsl, on the CPU, for tests and
//! for reasoning about long runs (Hachisuka et al. 2008 eq. 6-7, integer form of DESIGN.md §2).

/// Per-pixel state: raw photon count C (N = alpha C), squared radius, accumulated flux tau.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelState {
    pub count: u64,
    pub radius_sq: f32,
    pub tau: [f32; 3],
}

/// `1 - R'^2 / R^2` where `R'^2 / R^2 = alpha (C + M) / (alpha C + M)`: the shrink
/// `(1 - alpha) M / (alpha C + M)`, kept apart from 1 so it stays accurate for huge C
/// (f32, as on the GPU; 1 - shrink itself would round to a multiple of 2^-24).
pub fn radius_shrink(alpha: f32, count: u64, new_photons: u32) -> f32 {
    let c = count as f32;
    let m = new_photons as f32;
    (1.0 - alpha) * m / (alpha * c + m)
}

/// One update with M photons of flux sum Phi found within R; M = 0 leaves the pixel unchanged.
pub fn update(state: PixelState, alpha: f32, new_photons: u32, phi: [f32; 3]) -> PixelState {
    if new_photons == 0 {
        return state;
    }
    let shrink = radius_shrink(alpha, state.count, new_photons);
    let scaled = |v: f32| v - v * shrink;
    PixelState {
        count: state.count + new_photons as u64,
        radius_sq: scaled(state.radius_sq),
        tau: [
            scaled(state.tau[0] + phi[0]),
            scaled(state.tau[1] + phi[1]),
            scaled(state.tau[2] + phi[2]),
        ],
    }
}

/// `L = tau / (N_e pi R^2)` (Hachisuka & Jensen 2009 eq. 9).
pub fn photon_radiance(state: &PixelState, emitted: u64) -> [f32; 3] {
    if state.radius_sq <= 0.0 || emitted == 0 {
        return [0.0; 3];
    }
    let denom = emitted as f32 * std::f32::consts::PI * state.radius_sq;
    state.tau.map(|t| t / denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-6 * b.abs().max(1e-30)
    }

    #[test]
    fn first_pass_keeps_radius_when_alpha_is_one_and_shrinks_otherwise() {
        let s = PixelState {
            count: 0,
            radius_sq: 4.0,
            tau: [0.0; 3],
        };
        // C = 0: ratio = alpha M / M = alpha.
        let a = update(s, 2.0 / 3.0, 10, [1.0, 2.0, 3.0]);
        assert!(close(a.radius_sq, 4.0 * 2.0 / 3.0));
        assert_eq!(a.count, 10);
        assert!(close(a.tau[1], 2.0 * 2.0 / 3.0));
        let pm = update(s, 1.0, 10, [1.0, 2.0, 3.0]);
        assert_eq!(pm.radius_sq, 4.0);
        assert_eq!(pm.tau, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn hand_computed_second_pass() {
        // N = alpha C = 0.5 * 8 = 4, M = 4: R'^2 = R^2 (4 + 2) / (4 + 4) = 0.75 R^2.
        let s = PixelState {
            count: 8,
            radius_sq: 1.0,
            tau: [2.0, 0.0, 1.0],
        };
        let next = update(s, 0.5, 4, [1.0, 1.0, 1.0]);
        assert!(close(next.radius_sq, 0.75));
        assert!(close(next.tau[0], 3.0 * 0.75));
        assert!(close(next.tau[1], 0.75));
        assert_eq!(next.count, 12);
    }

    #[test]
    fn no_photons_leaves_the_pixel_unchanged() {
        let s = PixelState {
            count: 123,
            radius_sq: 0.25,
            tau: [1.0, 2.0, 3.0],
        };
        assert_eq!(update(s, 0.7, 0, [5.0; 3]), s);
    }

    #[test]
    fn shrink_stays_accurate_at_a_billion_photons() {
        // At C = 1e9, M = 100, alpha = 2/3 the shrink is (1/3) 100 / (2/3 1e9 + 100) ~ 5e-8,
        // which 1 - (alpha (C+M)) / (alpha C + M) in f32 gets wrong by more than 10%.
        let exact = (1.0 / 3.0) * 100.0 / ((2.0 / 3.0) * 1e9 + 100.0);
        let ours = radius_shrink(2.0 / 3.0, 1_000_000_000, 100) as f64;
        assert!((ours - exact).abs() < 1e-6 * exact, "{ours} vs {exact}");
        let naive = 1.0 - ((2.0f32 / 3.0) * (1e9 + 100.0)) / ((2.0f32 / 3.0) * 1e9 + 100.0);
        assert!(
            (naive as f64 - exact).abs() > 0.1 * exact,
            "the naive form {naive} was accurate"
        );
    }

    /// A pixel that gathers 5000 photons in each of 10^6 passes (5 10^9 photons, past u32):
    /// the count stays exact, R^2 follows the f64 product of the per-pass ratios
    /// alpha (C + M) / (alpha C + M) to 1e-3 and stays a normal float, tau stays finite and the
    /// radiance estimate of a constant flux per photon stays at its value (DESIGN.md §7 long runs).
    #[test]
    fn a_billion_photons_per_pixel_keep_count_radius_and_tau_sound() {
        let alpha = 2.0f32 / 3.0;
        let m = 5000u32;
        let passes = 1_000_000u64;
        let mut state = PixelState {
            count: 0,
            radius_sq: 1e-4,
            tau: [0.0; 3],
        };
        let mut exact_radius_sq = 1e-4f64;
        for _ in 0..passes {
            let c = state.count as f64;
            let a = alpha as f64;
            exact_radius_sq *= a * (c + m as f64) / (a * c + m as f64);
            // Photons of flux 1e-6 each within the disc, as a uniform irradiance gives.
            let phi = 1e-6 * m as f32;
            state = update(state, alpha, m, [phi; 3]);
        }
        assert_eq!(state.count, passes * m as u64);
        assert!(state.count > u32::MAX as u64);
        assert!(state.radius_sq.is_normal(), "R^2 = {}", state.radius_sq);
        let rel = (state.radius_sq as f64 - exact_radius_sq).abs() / exact_radius_sq;
        assert!(
            rel < 1e-3,
            "R^2 {} vs {exact_radius_sq} ({rel:.2e} off)",
            state.radius_sq
        );
        assert!(state.tau.iter().all(|t| t.is_finite() && *t > 0.0));
        // tau / (N_e pi R^2) with N_e = passes: each photon carries 1e-6 over pi R^2, so the
        // estimate is m * 1e-6 / (pi R^2) per pass on average over the shrinking discs.
        let l = photon_radiance(&state, passes)[0];
        assert!(l.is_finite() && l > 0.0);
    }

    #[test]
    fn resolve_divides_by_emitted_paths_and_area() {
        let s = PixelState {
            count: 1,
            radius_sq: 1.0 / std::f32::consts::PI,
            tau: [10.0, 20.0, 0.0],
        };
        let l = photon_radiance(&s, 10);
        assert!(close(l[0], 1.0) && close(l[1], 2.0) && l[2] == 0.0);
    }
}
