//! Long renders end to end (`sppm render --checkpoint`, `--resume`): a render killed at any
//! point and resumed gives the bits of one that never stopped; a checkpoint that does not fit
//! the render is refused with its reason; a failing device or allocation (injected through
//! `SPPM_TEST_FAULT`, src/gpu/faults.rs) gives an error naming the work or buffer, and leaves
//! the last checkpoint whole.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::cli::{scene_arg as scene, stderr};
use common::{checkpoint_iterations, TempDir};
use sppm::output::{read_exr, read_exr_layer, read_exr_metadata, Checkpoint};

fn text(path: &Path) -> String {
    path.to_str().expect("utf-8 path").to_string()
}

/// `sppm render SCENE -o OUT --width W --height W --photons P --seed 7` and `extra`.
fn render_command(scene: &str, out: &Path, size: u32, photons: u32, extra: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sppm"));
    command.args(["render", scene, "-o", &text(out), "--seed", "7"]);
    let (size, photons) = (size.to_string(), photons.to_string());
    command.args(["--width", &size, "--height", &size, "--photons", &photons]);
    command.args(extra);
    command
}

fn run(mut command: Command) -> Output {
    command.output().expect("sppm runs")
}

/// The iteration count and the bits of the image and of every layer the render wrote.
fn exr_bits(path: &Path) -> Vec<u32> {
    let metadata = read_exr_metadata(path).expect("metadata");
    let iterations = metadata
        .iter()
        .find(|(n, _)| n == "iterations")
        .map(|(_, v)| v.parse::<u32>().unwrap_or(u32::MAX))
        .unwrap_or(u32::MAX);
    let mut bits = vec![iterations];
    bits.extend(common::exr_bits(path));
    bits
}

/// Stopping and resuming at iteration 9 gives the bits of 24 iterations in one go: SPPM with
/// the error estimate through glass, PPM's fixed hit points, and a moving scene.
#[test]
fn a_resumed_render_gives_the_bits_of_one_that_never_stopped() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("resume-bits");
    for (name, extra) in [
        ("cornell-spheres", &["--error"][..]),
        ("cornell", &["--mode", "ppm"][..]),
        ("motion-blur", &[][..]),
    ] {
        let (whole, part, resumed) = (
            dir.path("whole.exr"),
            dir.path("part.exr"),
            dir.path("r.exr"),
        );
        let checkpoint = text(&dir.path("state.ckpt"));
        let scene = scene(name);
        let out = run(render_command(
            &scene,
            &whole,
            24,
            576,
            &joined(extra, &["--iterations", "24"]),
        ));
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let out = run(render_command(
            &scene,
            &part,
            24,
            576,
            &joined(extra, &["--iterations", "9", "--checkpoint", &checkpoint]),
        ));
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        assert_eq!(checkpoint_iterations(Path::new(&checkpoint)), Some(9));
        let out = run(render_command(
            &scene,
            &resumed,
            24,
            576,
            &joined(extra, &["--iterations", "24", "--resume", &checkpoint]),
        ));
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        assert!(stderr(&out).contains("resuming"), "{}", stderr(&out));
        assert!(exr_bits(&whole) == exr_bits(&resumed), "{name}: other bits");
        assert!(
            exr_bits(&whole) != exr_bits(&part),
            "{name}: 9 iterations are not 24"
        );
    }
}

fn joined<'a>(first: &[&'a str], then: &[&'a str]) -> Vec<&'a str> {
    [first, then].concat()
}

/// A small splitmix64: the kill points are random but the same every run.
struct KillPoints(u64);

impl KillPoints {
    fn next_ms(&mut self, below: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % below
    }
}

fn sigkill(child: &mut std::process::Child) {
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("reaped");
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9),
        "the render ended before it was killed ({status})"
    );
}

/// Waits until the checkpoint holds more than `done` iterations (a write since the start).
fn wait_for_checkpoint_past(path: &Path, done: u32, child: &mut std::process::Child) -> u32 {
    let start = Instant::now();
    loop {
        if let Some(n) = checkpoint_iterations(path).filter(|n| *n > done) {
            return n;
        }
        if let Some(status) = child.try_wait().expect("child status") {
            panic!("the render ended ({status}) before writing a checkpoint past {done}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint in 120 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// SIGKILL at random points of a render that checkpoints every 50 ms, once in the middle of a
/// checkpoint write; each time the render is resumed from what is left. The end result has the
/// bits of the render that was never killed.
#[test]
fn killed_at_random_points_and_resumed_the_bits_are_those_of_one_uninterrupted_render() {
    if common::device().is_none() {
        return;
    }
    // Far more than the kills leave time for: every kill lands in a running render.
    const ITERATIONS: &str = "2000";
    let dir = TempDir::new("sigkill");
    let scene = scene("cornell");
    let (whole, out) = (dir.path("whole.exr"), dir.path("out.exr"));
    let checkpoint = dir.path("state.ckpt");
    let uninterrupted = run(render_command(
        &scene,
        &whole,
        32,
        1024,
        &["--iterations", ITERATIONS],
    ));
    assert!(uninterrupted.status.success(), "{}", stderr(&uninterrupted));
    let ckpt = text(&checkpoint);
    let resumable = |pause_ms: Option<u64>| {
        let mut extra = vec!["--iterations", ITERATIONS, "--checkpoint", &ckpt];
        extra.extend(["--checkpoint-every", "0.05"]);
        if checkpoint.exists() {
            extra.extend(["--resume", &ckpt]);
        }
        let mut command = render_command(&scene, &out, 32, 1024, &extra);
        if let Some(ms) = pause_ms {
            command.env("SPPM_TEST_CHECKPOINT_PAUSE_MS", ms.to_string());
        }
        command.stdout(Stdio::null()).stderr(Stdio::null());
        command.spawn().expect("sppm starts")
    };
    let mut points = KillPoints(0x5eed);
    let mut done = 0;
    for _ in 0..4 {
        let mut child = resumable(None);
        let seen = wait_for_checkpoint_past(&checkpoint, done, &mut child);
        std::thread::sleep(Duration::from_millis(points.next_ms(200)));
        sigkill(&mut child);
        done = checkpoint_iterations(&checkpoint).expect("the last checkpoint is whole");
        assert!(done >= seen, "{done} iterations after {seen}");
    }
    // Killed while the temporary file is half written: the last checkpoint stays whole.
    let mut child = resumable(Some(5_000));
    let temporary = || {
        dir.entries()
            .into_iter()
            .any(|name| name.starts_with("state.") && name.contains(".tmp."))
    };
    let start = Instant::now();
    while !temporary() {
        assert!(
            child.try_wait().expect("status").is_none(),
            "the render ended"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint write in 120 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    sigkill(&mut child);
    let left = checkpoint_iterations(&checkpoint).expect("the last checkpoint is whole");
    assert!(
        left >= done && left < 2000,
        "{left} iterations left after {done}"
    );
    let mut last = resumable(None);
    assert!(last.wait().expect("the last run ends").success());
    assert!(
        exr_bits(&whole) == exr_bits(&out),
        "other bits after the kills"
    );
}

/// SIGTERM writes the checkpoint with the image: both of the same iterations, and the render
/// resumes from it.
#[test]
fn sigterm_writes_the_checkpoint_too() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("sigterm");
    let scene = scene("cornell");
    let (exr, checkpoint) = (dir.path("out.exr"), dir.path("state.ckpt"));
    let ckpt = text(&checkpoint);
    let mut command = render_command(
        &scene,
        &exr,
        32,
        1024,
        &["--time", "60", "--checkpoint", &ckpt],
    );
    let mut child = command.stderr(Stdio::null()).spawn().expect("sppm starts");
    std::thread::sleep(Duration::from_secs(3));
    // SAFETY: kill(2) on the child's pid, which has not been waited for, so is not reused.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) },
        0
    );
    let status = child.wait().expect("sppm ends");
    assert_eq!(status.code(), Some(143));
    let saved = checkpoint_iterations(&checkpoint).expect("a whole checkpoint");
    assert!(saved >= 1);
    assert_eq!(
        exr_bits(&exr)[0],
        saved,
        "the image and checkpoint of one iteration count"
    );
    let total = (saved + 3).to_string();
    let out = run(render_command(
        &scene,
        &exr,
        32,
        1024,
        &["--iterations", &total, "--resume", &ckpt],
    ));
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(exr_bits(&exr)[0], saved + 3);
}

/// Each checkpoint a render cannot continue is refused, with the reason, and writes nothing.
#[test]
fn a_checkpoint_that_does_not_fit_is_refused_with_its_reason() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("refusals");
    // A copy of the scene, so that its content can change.
    let copy = dir.path("scene");
    std::fs::create_dir(&copy).expect("folder");
    for file in ["scene.gltf", "scene.bin"] {
        std::fs::copy(common::scene_path("cornell").join(file), copy.join(file)).expect("copy");
    }
    let copied = text(&copy.join("scene.gltf"));
    let checkpoint = dir.path("state.ckpt");
    let ckpt = text(&checkpoint);
    let first = dir.path("first.exr");
    let out = run(render_command(
        &copied,
        &first,
        16,
        256,
        &["--iterations", "3", "--checkpoint", &ckpt],
    ));
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&checkpoint).expect("checkpoint");
    let resume = |scene: &str, from: &Path, extra: &[&str]| {
        let output = dir.path("resumed.exr");
        let from = text(from);
        let args = joined(&["--iterations", "6", "--resume", &from], extra);
        let out = run(render_command(scene, &output, 16, 256, &args));
        assert!(
            !out.status.success(),
            "resumed from a checkpoint that does not fit"
        );
        assert!(!output.exists(), "a refused resume wrote an image");
        stderr(&out)
    };
    let variant = |name: &str, change: &dyn Fn(&mut Vec<u8>)| {
        let mut changed = bytes.clone();
        change(&mut changed);
        let path = dir.path(name);
        std::fs::write(&path, changed).expect("write");
        path
    };
    let cases: Vec<(String, &str)> = vec![
        (
            resume(&copied, &checkpoint, &["--max-depth", "8"]),
            "rendered with --max-depth 32, this render has --max-depth 8",
        ),
        (
            resume(&copied, &checkpoint, &["--error"]),
            "rendered with --error off, this render has --error on",
        ),
        (
            resume(&scene("mirror"), &checkpoint, &[]),
            "rendered from another scene",
        ),
        (
            resume(&copied, &variant("version.ckpt", &|b| b[8] = 2), &[]),
            "format version 2; this sppm reads version 1 only",
        ),
        (
            resume(
                &copied,
                &variant("flipped.ckpt", &|b| {
                    let middle = b.len() / 2;
                    b[middle] ^= 0x10
                }),
                &[],
            ),
            "torn or corrupted (its SHA-256 does not match its contents)",
        ),
        (
            resume(
                &copied,
                &variant("torn.ckpt", &|b| b.truncate(b.len() - 100)),
                &[],
            ),
            "torn or corrupted",
        ),
        (resume(&copied, &first, &[]), "not an sppm checkpoint"),
    ];
    for (err, expected) in &cases {
        assert!(err.contains(expected), "expected {expected:?} in {err}");
    }
    // The scene's buffer changes one byte: its content is no longer the checkpoint's.
    let bin = copy.join("scene.bin");
    let mut data = std::fs::read(&bin).expect("bin");
    data[0] ^= 1;
    std::fs::write(&bin, data).expect("bin");
    let err = resume(&copied, &checkpoint, &[]);
    assert!(
        err.contains("changed since the checkpoint was written"),
        "{err}"
    );
}

/// Every allocation of a render, made to fail in turn, gives an error naming the buffer or
/// image and its size, exit status 1 (no panic) and no image.
#[test]
fn every_failed_allocation_names_its_buffer_and_size() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("allocation-faults");
    let exr = dir.path("out.exr");
    let scene = scene("cornell");
    let mut failed = 0;
    for n in 1..=200 {
        let mut command = render_command(&scene, &exr, 16, 256, &["--iterations", "2"]);
        command.env("SPPM_TEST_FAULT", format!("allocation:{n}"));
        let out = run(command);
        if out.status.success() {
            break;
        }
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "allocation {n}: {err}");
        assert!(
            err.contains("bytes for buffer") || err.contains("bytes for image"),
            "allocation {n}: {err}"
        );
        assert!(
            !exr.exists(),
            "allocation {n} failed and an image was written"
        );
        failed += 1;
    }
    // Every buffer of the plan, its staging and the readbacks: more than 20.
    assert!(
        failed > 20,
        "only {failed} allocations before the render succeeded"
    );
    assert!(failed < 200, "the render never succeeded");
}

/// A device lost in the middle of a checkpointing render: the error names the work that was
/// lost and says the checkpoint is intact; it is, and resuming from it gives the bits of the
/// render that never failed.
#[test]
fn a_lost_device_leaves_the_checkpoint_whole_and_says_so() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("device-lost");
    let scene = scene("cornell");
    let (whole, out) = (dir.path("whole.exr"), dir.path("out.exr"));
    let ckpt = text(&dir.path("state.ckpt"));
    let uninterrupted = run(render_command(
        &scene,
        &whole,
        32,
        1024,
        &["--iterations", "600"],
    ));
    assert!(uninterrupted.status.success(), "{}", stderr(&uninterrupted));
    let args = [
        "--iterations",
        "600",
        "--checkpoint",
        &ckpt,
        "--checkpoint-every",
        "0.0001",
    ];
    let mut command = render_command(&scene, &out, 32, 1024, &args);
    command.env("SPPM_TEST_FAULT", "device-lost:40");
    let failed = run(command);
    let err = stderr(&failed);
    assert_eq!(failed.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the device was lost (VK_ERROR_DEVICE_LOST)"),
        "{err}"
    );
    assert!(
        err.contains(&format!("the checkpoint {ckpt} is intact")),
        "{err}"
    );
    assert!(!out.exists(), "an image from a lost device");
    let saved = checkpoint_iterations(Path::new(&ckpt)).expect("a whole checkpoint");
    assert!(
        saved > 0 && saved < 600 && err.contains(&format!("with {saved} iterations")),
        "{saved} iterations: {err}"
    );
    let resumed = run(render_command(
        &scene,
        &out,
        32,
        1024,
        &["--iterations", "600", "--resume", &ckpt],
    ));
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert!(
        exr_bits(&whole) == exr_bits(&out),
        "other bits after the lost device"
    );
}

/// A submission that runs out of device memory says so and names the work; a malformed fault
/// switch is refused.
#[test]
fn out_of_device_memory_names_the_work() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("out-of-memory");
    let exr = dir.path("out.exr");
    let mut command = render_command(&scene("cornell"), &exr, 16, 256, &["--iterations", "50"]);
    command.env("SPPM_TEST_FAULT", "out-of-memory:12");
    let out = run(command);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("out of device memory (VK_ERROR_OUT_OF_DEVICE_MEMORY)"),
        "{err}"
    );
    assert!(
        err.contains("upload of") || err.contains("download of") || err.contains("iterations"),
        "{err}"
    );
    let mut command = render_command(&scene("cornell"), &exr, 16, 256, &["--iterations", "1"]);
    command.env("SPPM_TEST_FAULT", "sometimes");
    let err = stderr(&run(command));
    assert!(
        err.contains("expected device-lost:N, out-of-memory:N, allocation:N, storage-buffer-range:BYTES or hash-cells:N"),
        "{err}"
    );
}

/// SIGTERM in the middle of an iteration that takes seconds abandons it between two of its
/// stages: the render ends long before the iteration would have, with the iterations done
/// written, and status 143.
#[test]
fn sigterm_abandons_a_long_iteration() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("sigterm-long");
    let (exr, checkpoint) = (dir.path("out.exr"), dir.path("state.ckpt"));
    let ckpt = text(&checkpoint);
    // 1.8 s an iteration on lavapipe with 2 cores at a fast hour, several times that at a slow
    // one: more than three times a stage's 0.5 s (4 million paths, as many as 65535 workgroups
    // of 64 take at one path an invocation). Every iteration after the first runs in stages,
    // however fast the machine: with the default of 2 s, an hour at which 3 million paths took
    // 1.4 s an iteration ran none in stages, and the stop waited for the whole iteration.
    let args = [
        "--time",
        "300",
        "--checkpoint",
        &ckpt,
        "--checkpoint-every",
        "0.001",
        "--stage-iterations-over",
        "0",
    ];
    let mut command = render_command(&scene("cornell"), &exr, 128, 4_000_000, &args);
    let mut child = command.stderr(Stdio::null()).spawn().expect("sppm starts");
    let first = wait_for_checkpoint_past(&checkpoint, 0, &mut child);
    assert_eq!(first, 1);
    let iteration_seconds = Checkpoint::read(&checkpoint)
        .expect("checkpoint")
        .header
        .totals
        .elapsed_seconds;
    // Into the second iteration.
    std::thread::sleep(Duration::from_secs_f64(0.3 * iteration_seconds));
    let sent = Instant::now();
    // SAFETY: kill(2) on the child's pid, which has not been waited for, so is not reused.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) },
        0
    );
    let status = child.wait().expect("sppm ends");
    let waited = sent.elapsed().as_secs_f64();
    assert_eq!(status.code(), Some(143));
    assert!(
        waited < 0.5 * iteration_seconds,
        "stopped {waited:.2} s after SIGTERM, an iteration takes {iteration_seconds:.2} s"
    );
    assert_eq!(exr_bits(&exr)[0], 1, "the image of the one iteration done");
    assert_eq!(checkpoint_iterations(&checkpoint), Some(1));
}

/// `sppm merge` of two runs with other seeds: the photon-weighted mean of their images (the
/// merge resolves on the CPU what resolve.comp does on the device), in SPPM a noise bound within
/// 10% of 1/sqrt(2) times a single run's (PPM: no smaller), and refusals for runs that are not
/// independent or alike.
#[test]
fn merged_runs_are_the_photon_weighted_mean_with_the_noise_of_all_their_passes() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("merge");
    for (mode, extra) in [
        ("sppm", &["--error"][..]),
        ("ppm", &["--error", "--mode", "ppm"][..]),
    ] {
        let scene = scene("cornell");
        let mut runs = Vec::new();
        for seed in ["7", "8"] {
            let (exr, ckpt) = (
                dir.path(&format!("{mode}{seed}.exr")),
                dir.path(&format!("{mode}{seed}.ckpt")),
            );
            let ckpt_arg = text(&ckpt);
            let mut command = Command::new(env!("CARGO_BIN_EXE_sppm"));
            command.args(["render", &scene, "-o", &text(&exr), "--seed", seed]);
            command.args([
                "--width",
                "24",
                "--height",
                "24",
                "--photons",
                "2000",
                "--iterations",
                "24",
            ]);
            command.args(["--checkpoint", &ckpt_arg]).args(extra);
            let out = run(command);
            assert!(out.status.success(), "{}", stderr(&out));
            runs.push((exr, ckpt_arg));
        }
        let merged = dir.path(&format!("{mode}-merged.exr"));
        let mut command = Command::new(env!("CARGO_BIN_EXE_sppm"));
        command.args(["merge", &runs[0].1, &runs[1].1, "-o", &text(&merged)]);
        let out = run(command);
        assert!(out.status.success(), "{mode}: {}", stderr(&out));
        let image = |p: &Path| read_exr(p).expect("EXR");
        let (a, b, m) = (image(&runs[0].0), image(&runs[1].0), image(&merged));
        // Equal photon counts: the mean of the two.
        for ((pa, pb), pm) in a.pixels.iter().zip(&b.pixels).zip(&m.pixels) {
            for c in 0..3 {
                let mean = 0.5 * (pa[c] + pb[c]);
                assert!(
                    (pm[c] - mean).abs() <= 1e-5 * mean.abs().max(1e-3),
                    "{mode}: {pm:?} vs {pa:?}, {pb:?}"
                );
            }
        }
        let rms = |p: &Path| {
            let noise = read_exr_layer(p, "noise").expect("noise layer");
            let sum: f64 = noise.pixels.iter().map(|v| (v[0] as f64).powi(2)).sum();
            (sum / noise.pixels.len() as f64).sqrt()
        };
        let single = (0.5 * (rms(&runs[0].0).powi(2) + rms(&runs[1].0).powi(2))).sqrt();
        let ratio = rms(&merged) / single;
        let expected = std::f64::consts::FRAC_1_SQRT_2;
        if mode == "sppm" {
            assert!(
                (ratio - expected).abs() <= 0.1 * expected,
                "{mode}: merged noise {ratio:.3} x a single run's"
            );
        } else {
            // PPM: each run converges to its own fixed hit points; the merged Welford
            // statistics see the spread between the runs, which one run's cannot.
            assert!(
                ratio > 0.9 * expected,
                "{mode}: merged noise {ratio:.3} x a single run's"
            );
        }
    }
    let merge_error = |a: &str, b: &str| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_sppm"));
        command.args(["merge", a, b, "-o", &text(&dir.path("refused.exr"))]);
        let out = run(command);
        assert!(!out.status.success());
        assert!(!dir.path("refused.exr").exists());
        stderr(&out)
    };
    let (s7, p7) = (text(&dir.path("sppm7.ckpt")), text(&dir.path("ppm7.ckpt")));
    assert!(merge_error(&s7, &s7).contains("its --seed 7 is another run's"));
    assert!(merge_error(&s7, &p7).contains("it was rendered with --mode ppm, the first with sppm"));
}
