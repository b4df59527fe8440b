//! Host memory over a long render (device tier): the process must not grow with the iteration
//! count. On lavapipe (Mesa 22.3) the frame constants in a uniform buffer made it grow by about
//! 650 KB an iteration (the driver re-inlined their values into the camera pass at every bind and
//! kept each copy until the pipeline was destroyed), which ended a 10^5-iteration run out of
//! memory. Its own test binary, so no other test's allocations share the process.

mod common;

use sppm::render::Renderer;

/// Iterations before the first reading: pipelines compiled, pools and caches filled.
const WARM_UP: u32 = 50;
/// Iterations between the two readings.
const MEASURED: u32 = 300;
/// Growth allowed over `MEASURED` iterations: 80 KB an iteration, an eighth of the 650 KB the
/// uniform-buffer leak cost (195 MB here), well above the allocator noise of a flat run.
const MAX_GROWTH_BYTES: u64 = 24 << 20;

/// Resident set size of this process (VmRSS), or None where /proc is missing.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[test]
fn resident_memory_does_not_grow_with_iterations() {
    let Some(ctx) = common::device() else {
        return;
    };
    if resident_bytes().is_none() {
        eprintln!("skipping: no /proc/self/status to read the resident set from");
        return;
    }
    let scene = common::load("cornell");
    let mut renderer = Renderer::new(&ctx, &scene, common::settings(16, 16, 64)).expect("renderer");
    renderer
        .render(Some(WARM_UP), None, |_| Ok(false))
        .expect("warm-up iterations");
    let before = resident_bytes().expect("VmRSS");
    renderer
        .render(Some(WARM_UP + MEASURED), None, |_| Ok(false))
        .expect("measured iterations");
    let after = resident_bytes().expect("VmRSS");
    assert_eq!(renderer.stats.iterations, WARM_UP + MEASURED);
    let growth = after.saturating_sub(before);
    assert!(
        growth < MAX_GROWTH_BYTES,
        "resident memory grew by {:.1} MB over {MEASURED} iterations ({:.0} KB an iteration; at most {} MB allowed): {} -> {} MB",
        growth as f64 / 1e6,
        growth as f64 / 1e3 / MEASURED as f64,
        MAX_GROWTH_BYTES >> 20,
        before >> 20,
        after >> 20
    );
    common::assert_no_validation_messages(&ctx);
}
