//! The GPU's progressive update (shaders/lib/progressive_update.glsl, run by photon_gather) held
//! against its CPU mirror src/render/update_math.rs on the same states and pass sums, from the
//! first pass to photon counts past 2^32. Device tier.

mod common;

use bytemuck::Zeroable;
use common::kernel::{run_kernel, KernelBuffer};
use sppm::gpu::GpuContext;
use sppm::interface::*;
use sppm::render::update_math::{update, PixelState};

/// Runs update_test.comp once over `states` with `passes` (M, Phi) at `alpha`; the states after.
fn gpu_update(
    ctx: &GpuContext,
    alpha: f32,
    states: &[PixelState],
    passes: &[(u32, [f32; 3])],
) -> Vec<PixelState> {
    let mut frame = FrameConstants::zeroed();
    frame.alpha = alpha;
    let stats: Vec<PixelStats> = states
        .iter()
        .map(|s| PixelStats {
            tau: s.tau,
            radius_sq: s.radius_sq,
            photon_count_lo: s.count as u32,
            photon_count_hi: (s.count >> 32) as u32,
            ..PixelStats::default()
        })
        .collect();
    let sums: Vec<[f32; 4]> = passes
        .iter()
        .map(|(m, phi)| [f32::from_bits(*m), phi[0], phi[1], phi[2]])
        .collect();
    // The error-estimation buffers are read only with ERROR_ESTIMATE, off here, but the kernel
    // names them: they are bound, zeroed.
    let direct = vec![DirectAccum::zeroed(); states.len()];
    let error = vec![ErrorStats::zeroed(); states.len()];
    let buffer = |binding, name, bytes| KernelBuffer {
        binding,
        name,
        bytes,
    };
    let buffers = [
        buffer(
            BINDING_FRAME,
            "update test frame",
            bytemuck::bytes_of(&frame),
        ),
        buffer(
            BINDING_PIXEL_STATS,
            "update test pixel stats",
            bytemuck::cast_slice(&stats),
        ),
        buffer(
            BINDING_ERROR_OUTPUT,
            "update test pass sums",
            bytemuck::cast_slice(&sums),
        ),
        buffer(
            BINDING_DIRECT_ACCUM,
            "update test direct sums",
            bytemuck::cast_slice(&direct),
        ),
        buffer(
            BINDING_ERROR_STATS,
            "update test error stats",
            bytemuck::cast_slice(&error),
        ),
    ];
    let push = PushConstants {
        emitted_lo: states.len() as u32,
        ..PushConstants::default()
    };
    let after = run_kernel(
        ctx,
        ("update_test", sppm::shaders::UPDATE_TEST),
        &[],
        &buffers,
        &push,
        states.len() as u32,
    );
    bytemuck::cast_slice::<u8, PixelStats>(&after[1])
        .iter()
        .map(|p| PixelState {
            count: p.photon_count(),
            radius_sq: p.radius_sq,
            tau: p.tau,
        })
        .collect()
}

/// Relative difference, with `floor` as the scale below which values count as equal.
fn relative(a: f32, b: f32, floor: f32) -> f32 {
    (a - b).abs() / b.abs().max(floor)
}

/// Every state, from an untouched pixel to counts of 2^40 (a long render's), with passes of 0 to
/// 10^6 photons, at alpha 0.05, 2/3 and 1: the count exactly as the CPU's, R^2 and tau to 4e-7
/// relative (0 on lavapipe; another device may fuse a multiply-add, divide to its own precision
/// or round a count above 2^32 in two steps where the CPU rounds it once; a wrong formula is off
/// by far more).
#[test]
fn gpu_update_matches_the_cpu_mirror() {
    let Some(ctx) = common::device() else { return };
    let counts = [
        0u64,
        1,
        7,
        1000,
        1 << 24,
        (1 << 24) + 3,
        123_456_789,
        1 << 32,
        (1 << 40) + 12_345,
    ];
    let photons = [0u32, 1, 3, 100, 65_536, 1_000_000];
    let mut states = Vec::new();
    let mut passes = Vec::new();
    for (i, &count) in counts.iter().enumerate() {
        for (j, &m) in photons.iter().enumerate() {
            let k = (i * photons.len() + j) as f32;
            states.push(PixelState {
                count,
                radius_sq: 0.25 + 0.01 * k,
                tau: [1.5 + k, 0.5 * k, 1e-3 * k],
            });
            passes.push((m, [0.75 * m as f32, 2.0, 1e-4 * k]));
        }
    }
    for alpha in [0.05f32, 2.0 / 3.0, 1.0] {
        let gpu = gpu_update(&ctx, alpha, &states, &passes);
        let mut worst = 0.0f32;
        for ((state, &(m, phi)), got) in states.iter().zip(&passes).zip(&gpu) {
            let want = update(*state, alpha, m, phi);
            assert_eq!(
                got.count, want.count,
                "alpha {alpha}, {state:?} + {m} photons"
            );
            worst = worst.max(relative(got.radius_sq, want.radius_sq, 1e-30));
            for c in 0..3 {
                worst = worst.max(relative(got.tau[c], want.tau[c], 1e-30));
            }
        }
        eprintln!("alpha {alpha}: GPU against CPU update, worst relative difference {worst:.2e}");
        assert!(
            worst <= 4e-7,
            "alpha {alpha}: GPU and CPU updates differ by {worst:.2e}"
        );
    }
    common::assert_no_validation_messages(&ctx);
}
