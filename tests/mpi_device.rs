//! One render across MPI processes (the `mpi` feature, src/cluster.rs), device tier: two ranks
//! under `mpirun -np 2` on this one machine, each on the default device, give the bits of one
//! process on `--device 0,0`; a rank killed mid-run ends the job naming it, and the last
//! checkpoint loads and resumes. Needs OpenMPI's mpirun (tools/setup.sh installs it): under
//! CI=true a missing one fails the test.
#![cfg(feature = "mpi")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::cli::{scene_arg, stderr};
use common::{checkpoint_iterations, exr_bits, TempDir};

/// `mpirun` with what running it here needs: as root (the CI machine's user) and with no more
/// slots than cores asked of.
fn mpirun(ranks: u32) -> Option<Command> {
    let found = Command::new("mpirun")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("CI=true and no mpirun: tools/setup.sh installs OpenMPI");
        }
        eprintln!("skipping: no mpirun");
        return None;
    }
    let mut command = Command::new("mpirun");
    command
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .args(["--oversubscribe", "-np", &ranks.to_string()])
        .arg(env!("CARGO_BIN_EXE_sppm"));
    Some(command)
}

fn sppm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sppm"))
}

/// `render SCENE -o OUT` at 24x24 with 576 photon paths, seed 3, and `extra`.
fn render_args(scene: &str, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["render", scene, "-o", out.to_str().expect("utf-8 path")]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for a in [
        "--width",
        "24",
        "--height",
        "24",
        "--photons",
        "576",
        "--seed",
        "3",
    ] {
        args.push(a.into());
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn run(mut command: Command) -> Output {
    command.output().expect("the command runs")
}

/// Two ranks give the bits of one process on two logical devices (and so of one device):
/// SPPM with the error estimate, and PPM. Rank 0 alone writes the image and reports the split.
#[test]
fn two_ranks_give_the_bits_of_one_process() {
    if common::device().is_none() {
        return;
    }
    let Some(_) = mpirun(2) else { return };
    let dir = TempDir::new("mpi-bits");
    for (name, extra) in [
        ("cornell-spheres", &["--error", "--iterations", "6"][..]),
        ("cornell", &["--mode", "ppm", "--iterations", "6"][..]),
    ] {
        let scene = scene_arg(name);
        let (alone, ranked) = (dir.path("alone.exr"), dir.path("ranked.exr"));
        let mut one = sppm();
        one.args(render_args(&scene, &alone, extra))
            .args(["--device", "0,0"]);
        let out = run(one);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let mut two = mpirun(2).expect("mpirun");
        two.args(render_args(&scene, &ranked, extra));
        let out = run(two);
        let said = stderr(&out);
        assert!(out.status.success(), "{name}: {said}");
        assert!(said.contains("rank 0 of 2"), "{name}: {said}");
        assert!(
            said.contains("rank 1"),
            "{name}: the split names no rank 1: {said}"
        );
        assert!(exr_bits(&alone) == exr_bits(&ranked), "{name}: other bits");
    }
}

/// Processes whose command line holds `marker` and whose environment says MPI rank `rank`.
fn pids_of_rank(marker: &str, rank: u32) -> Vec<u32> {
    let wanted = format!("OMPI_COMM_WORLD_RANK={rank}");
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            let read =
                |file: &str| std::fs::read(format!("/proc/{pid}/{file}")).unwrap_or_default();
            let cmdline = String::from_utf8_lossy(&read("cmdline")).into_owned();
            let environ = read("environ");
            cmdline.contains(marker)
                && environ
                    .split(|b| *b == 0)
                    .any(|var| var == wanted.as_bytes())
        })
        .collect()
}

/// Rank 1 killed with SIGKILL after a checkpoint: mpirun ends the job with an error naming the
/// rank, the checkpoint loads, and one process resumes it to the end.
#[test]
fn a_killed_rank_ends_the_job_naming_it_and_the_checkpoint_resumes() {
    if common::device().is_none() {
        return;
    }
    let Some(mut job) = mpirun(2) else { return };
    let dir = TempDir::new("mpi-kill");
    let checkpoint: PathBuf = dir.path("state.ckpt");
    let checkpoint_arg = checkpoint.to_str().expect("utf-8 path").to_string();
    let scene = scene_arg("cornell");
    let out = dir.path("killed.exr");
    let extra = [
        "--iterations",
        "100000",
        "--checkpoint",
        &checkpoint_arg,
        "--checkpoint-every",
        "0.2",
    ];
    job.args(render_args(&scene, &out, &extra))
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let child = job.spawn().expect("mpirun starts");
    let start = Instant::now();
    while checkpoint_iterations(&checkpoint).unwrap_or(0) < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint of 2 iterations in 120 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let rank1 = pids_of_rank(&checkpoint_arg, 1);
    assert_eq!(rank1.len(), 1, "rank 1's process: {rank1:?}");
    let killed = Command::new("kill")
        .args(["-9", &rank1[0].to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let ended = child.wait_with_output().expect("mpirun ends");
    let said = stderr(&ended);
    assert!(!ended.status.success(), "the job went on without rank 1");
    assert!(said.contains("rank 1"), "the error names no rank 1: {said}");
    assert!(!out.exists(), "the killed job wrote an image");
    let saved = checkpoint_iterations(&checkpoint).expect("the checkpoint loads");
    let mut resume = sppm();
    let until = (saved + 2).to_string();
    resume.args(render_args(
        &scene,
        &dir.path("resumed.exr"),
        &["--iterations", &until, "--resume", &checkpoint_arg],
    ));
    let resumed = run(resume);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert!(
        stderr(&resumed).contains("resuming"),
        "{}",
        stderr(&resumed)
    );
}
