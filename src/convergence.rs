//! Error against run time (DESIGN.md §2 error estimation, §6 convergence report): summaries of
//! the per-pixel error estimate and of the actual error against a reference, on the channel
//! mean of each pixel (the scalar the estimate is made for).

use crate::output::{compare, ActualError, ErrorSummary, Image, OutputError};
use crate::render::ErrorEstimate;

/// The channel mean of every pixel.
pub fn pixel_values(image: &Image) -> Vec<f32> {
    image
        .pixels
        .iter()
        .map(|p| (p[0] + p[1] + p[2]) / 3.0)
        .collect()
}

fn percentile(sorted: &[f32], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)] as f64
}

/// Mean and percentiles of the estimated bound, and the fraction of pixels
/// [bounded](ErrorEstimate::bounded) at `threshold` (without one: the pixels with the evidence
/// to count and a finite bound).
pub fn summarize(error: &ErrorEstimate, threshold: Option<f32>) -> ErrorSummary {
    let mut bounds: Vec<f32> = error
        .bound
        .iter()
        .map(|b| if b.is_finite() { *b } else { f32::MAX })
        .collect();
    bounds.sort_by(|a, b| a.total_cmp(b));
    let n = bounds.len().max(1) as f64;
    let mean = bounds.iter().map(|b| *b as f64).sum::<f64>() / n;
    let limit = threshold.unwrap_or(f32::MAX);
    let bounded = (0..error.bound.len())
        .filter(|&i| error.bounded(i, limit) && error.bound[i].is_finite())
        .count() as f64
        / n;
    ErrorSummary {
        mean,
        p50: percentile(&bounds, 0.5),
        p90: percentile(&bounds, 0.9),
        p99: percentile(&bounds, 0.99),
        bounded_fraction: bounded,
    }
}

/// Actual error of `image` against `reference` (same size), RGB metrics plus the mean absolute
/// error of the channel means.
pub fn actual_error(image: &Image, reference: &Image) -> Result<ActualError, OutputError> {
    let m = compare(image, reference)?;
    let (a, b) = (pixel_values(image), pixel_values(reference));
    let mean_abs_error = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() as f64)
        .sum::<f64>()
        / a.len().max(1) as f64;
    Ok(ActualError {
        rmse: m.rmse,
        rel_rmse: m.rel_rmse,
        rel_mse: m.rel_mse,
        mean_abs_error,
    })
}

/// Fraction of pixels whose actual error (channel mean) is within their estimated bound.
pub fn fraction_within_bound(image: &Image, reference: &Image, bound: &[f32]) -> f64 {
    let (a, b) = (pixel_values(image), pixel_values(reference));
    let inside = a
        .iter()
        .zip(&b)
        .zip(bound)
        .filter(|((x, y), e)| (*x - *y).abs() <= **e)
        .count();
    inside as f64 / a.len().max(1) as f64
}

/// The bounded-pixels picture of Hachisuka, Jarosz & Jensen 2010, figure 1: pixels
/// [bounded](ErrorEstimate::bounded) at `threshold` keep their colour, the others are red.
pub fn bounded_pixels_image(image: &Image, error: &ErrorEstimate, threshold: f32) -> Image {
    let mut out = Image::new(image.width, image.height);
    for (i, (dst, src)) in out.pixels.iter_mut().zip(&image.pixels).enumerate() {
        *dst = if error.bounded(i, threshold) {
            *src
        } else {
            [1.0, 0.0, 0.0]
        };
    }
    out
}
