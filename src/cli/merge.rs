//! `sppm merge`: the checkpoints of independent runs of one scene (other seeds) into one EXR.

use std::path::PathBuf;

use clap::Args;

use sppm::output::{write_exr, write_png, Checkpoint, Image};
use sppm::render::merge::{merge as merge_runs, BoundSettings};

use super::common_args::check_output_folders;
use super::render::output_layers;
use super::{BoundArgs, CliError, CliResult};

#[derive(Args)]
pub(crate) struct MergeArgs {
    /// Checkpoints (`render --checkpoint`) of one scene and settings, each with its own --seed.
    #[arg(required = true, num_args = 2..)]
    pub(crate) checkpoints: Vec<PathBuf>,
    /// Output EXR path.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Also write a tone-mapped sRGB PNG preview here.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0)]
    pub(crate) exposure: f32,
    #[command(flatten)]
    pub(crate) bound: BoundArgs,
}

pub(crate) fn merge(args: &MergeArgs) -> CliResult {
    check_output_folders(std::iter::once(&args.output).chain(&args.png))?;
    if !(args.bound.confidence > 0.0 && args.bound.confidence < 1.0) {
        return Err(CliError::flag(
            "--confidence",
            format!("{} must be in (0, 1)", args.bound.confidence),
        )
        .into());
    }
    let checkpoints = args
        .checkpoints
        .iter()
        .map(|path| Checkpoint::read(path))
        .collect::<Result<Vec<_>, _>>()?;
    let bound = BoundSettings {
        confidence: args.bound.confidence,
        pooling: args.bound.variance_pooling,
        min_passes: args.bound.min_passes,
    };
    let merged = merge_runs(&checkpoints, bound).map_err(|e| {
        let names: Vec<String> = args
            .checkpoints
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        format!("merging {}: {e}", names.join(", "))
    })?;
    let layers = output_layers(&merged.output);
    let layer_refs: Vec<(&str, &Image)> = layers.iter().map(|(n, i)| (*n, i)).collect();
    let header = &checkpoints[0].header;
    let metadata = [
        ("scene", header.scene.clone()),
        ("mergedRuns", checkpoints.len().to_string()),
        ("seeds", merged.seeds.join(",")),
        ("iterations", merged.iterations.to_string()),
        ("photons", merged.photons.to_string()),
        ("confidence", args.bound.confidence.to_string()),
        ("device", header.device.clone()),
    ];
    write_exr(&args.output, &merged.output.image, &layer_refs, &metadata)?;
    if let Some(png) = &args.png {
        write_png(png, &merged.output.image, args.exposure)?;
    }
    eprintln!(
        "wrote {} ({} runs, {} iterations, {:.3e} photon paths in all)",
        args.output.display(),
        checkpoints.len(),
        merged.iterations,
        merged.photons as f64
    );
    Ok(())
}
