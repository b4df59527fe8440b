//! The command line's own errors: a flag's value out of its range or flags that do not go
//! together, a missing output folder, a checkpoint refused for a resume, a failure after which
//! the checkpoint is intact. The layers below (scene, GPU, render, output) report through their
//! own error types, which reach `main` unchanged.

use std::path::PathBuf;

use sppm::output::ResumeRefusal;
use sppm::render::RenderError;

#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// `flag`'s value, or its company, refused: `problem` says why (with the value).
    #[error("{flag} {problem}")]
    Flag { flag: &'static str, problem: String },
    #[error("output folder {} of {} does not exist", .dir.display(), .target.display())]
    OutputFolder { dir: PathBuf, target: PathBuf },
    #[error("cannot resume from {}: {why}", .path.display())]
    Resume { path: PathBuf, why: ResumeRefusal },
    /// A render failed after it wrote a checkpoint: the error and how to go on from it.
    #[error(
        "{error}\nthe checkpoint {} is intact, with {iterations} iterations: continue with \
         --resume {}",
        .path.display(),
        .path.display()
    )]
    CheckpointIntact {
        error: Box<dyn std::error::Error>,
        path: PathBuf,
        iterations: u32,
    },
    #[cfg(not(feature = "mpi"))]
    #[error(
        "started by an MPI launcher as one of {processes} processes, but this sppm was built \
         without the `mpi` feature: build it with `cargo build --release --features mpi`"
    )]
    MpiNotBuiltIn { processes: String },
    #[error("give at least one report")]
    NoReports,
    /// The render refused or failed to take the state of the checkpoint at `path`.
    #[error("{}: {error}", .path.display())]
    ResumeFailed { path: PathBuf, error: RenderError },
    #[error("installing the SIGINT/SIGTERM handlers: {0}")]
    SignalHandlers(std::io::Error),
}

impl CliError {
    /// `flag` refused for `problem`.
    pub(crate) fn flag(flag: &'static str, problem: impl Into<String>) -> CliError {
        CliError::Flag {
            flag,
            problem: problem.into(),
        }
    }
}
