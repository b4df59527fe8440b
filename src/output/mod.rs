//! Images out (and references in): EXR, PNG preview, error metrics (DESIGN.md §6).
//!
//! - [`Image`]: linear RGB `f32`, row 0 at the top;
//! - [`box_downsample`], [`downsample_to`], [`compare`]: the comparison of scenes/README.md.

mod error;
mod image;
mod metrics;

pub use error::{Operation, OutputError};
pub use image::Image;
pub use metrics::{box_downsample, compare, downsample_to, Metrics, REL_MSE_EPSILON};
