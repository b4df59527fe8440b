//! The `sppm` command line: one module per subcommand, the arguments they share in
//! `common_args.rs`.

mod bench;
mod common_args;
mod compare;
mod devices;
mod error;
mod info;
mod merge;
mod plot;
mod render;
mod signals;

pub(crate) use bench::{bench, BenchArgs};
pub(crate) use common_args::{
    device_selectors, open_device, open_devices, settings_from, BoundArgs, CommonArgs, ModeArg,
};
pub(crate) use compare::compare_images;
pub(crate) use devices::devices;
pub(crate) use error::CliError;
pub(crate) use info::info;
pub(crate) use merge::{merge, MergeArgs};
pub(crate) use plot::plot;
pub(crate) use render::{render, RenderArgs};
pub(crate) use signals::Interrupted;

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(
    name = "sppm",
    version,
    about = "Stochastic progressive photon mapping on Vulkan compute"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Render a glTF scene to a linear EXR (and optionally a PNG preview).
    Render(Box<RenderArgs>),
    /// Print what the scene holds and the render plan chosen for it.
    Info {
        scene: PathBuf,
        /// Plan for a render that estimates its error (as render --error).
        #[arg(long)]
        error: bool,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// List the Vulkan devices (the index or a name substring goes to --device).
    Devices,
    /// Throughput benchmark: photon and camera paths per second, per-pass GPU times.
    Bench(BenchArgs),
    /// Error metrics of an image against a reference (box-downsampled to the image's size).
    Compare {
        image: PathBuf,
        reference: PathBuf,
        /// Also write the per-pixel squared error (summed over the channels) as an EXR here.
        #[arg(long)]
        error_image: Option<PathBuf>,
    },
    /// Combine the checkpoints of independent runs (other seeds) into one image, on the CPU.
    Merge(MergeArgs),
    /// Error against run time (log-log) of one or more --report files; estimated error dashed.
    Plot {
        reports: Vec<PathBuf>,
        /// Output .svg or .png.
        #[arg(short, long)]
        output: PathBuf,
        /// Relative RMSE (default) or RMSE on the y axis.
        #[arg(long, value_enum, default_value_t = MetricArg::RelRmse)]
        metric: MetricArg,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum MetricArg {
    RelRmse,
    Rmse,
}

pub(crate) type CliResult = Result<(), Box<dyn std::error::Error>>;
