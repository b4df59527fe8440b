//! Images out (and references in): EXR, PNG preview, error metrics (DESIGN.md §6).
//!
//! - [`Image`]: linear RGB `f32`, row 0 at the top;
//! - [`write_exr`] / [`read_exr`] / [`read_exr_layer`] / [`read_exr_metadata`]: float32 EXR with
//!   optional layers and string metadata, written through a temporary file and a rename;
//! - [`read_reference`]: a reference EXR fitted to the render size by box downsampling;
//! - [`write_png`]: tone-mapped 8-bit sRGB preview, also written atomically;
//! - [`box_downsample`], [`downsample_to`], [`compare`]: the comparison of scenes/README.md.
//! - [`Report`], [`ReportSample`], [`LogSchedule`]: the convergence report as JSON or CSV.
//! - [`plot_reports`]: error against run time, log-log, as SVG or PNG.
//! - [`Trace`]: the `--profile` Chrome trace-event JSON of passes and host steps.
//! - [`Checkpoint`]: the `--checkpoint` file of a render's state, checksummed and versioned.
//!
//! Nothing here writes a NaN or infinity: the writers refuse images that contain one.

mod atomic_file;
mod checkpoint;
mod error;
mod exr_io;
mod image;
mod metrics;
mod plot;
mod png_preview;
mod report;
mod trace;

pub use checkpoint::{
    BufferHeader, Checkpoint, CheckpointHeader, RenderTotals, ResumeRefusal, CHECKPOINT_MAGIC,
    CHECKPOINT_VERSION,
};
pub use error::{Operation, OutputError};
pub use exr_io::{read_exr, read_exr_layer, read_exr_metadata, read_reference, write_exr};
pub use image::Image;
pub use metrics::{
    box_downsample, compare, downsample_to, pixel_squared_errors, worst_pixels_error_share,
    Metrics, REL_MSE_EPSILON,
};
pub use plot::{plot_reports, PlotMetric, PLOT_SIZE};
pub use png_preview::{encode_srgb8, write_png};
pub use report::{ActualError, ErrorSummary, LogSchedule, Report, ReportSample, CSV_COLUMNS};
pub use trace::{Span, Trace, Track};
