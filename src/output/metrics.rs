//! Comparing a render with a reference (scenes/README.md, DESIGN.md §6 convergence report).
//!
//! To test at a smaller size the reference is box-downsampled by an integer factor `k` (the mean of
//! each `k x k` block) and the render made at `width/k x height/k` with the same camera. All sums
//! run in f64.

use super::{Image, OutputError};

/// The `epsilon` of [`Metrics::rel_mse`]: `(img - ref)^2 / (ref^2 + epsilon)`, in radiance squared.
/// It keeps near-black pixels from dominating the mean; 1e-2 means pixels darker than about 0.1
/// are weighted like absolute error over 1e-2.
pub const REL_MSE_EPSILON: f64 = 1e-2;

/// Error of an image against a reference; means and sums run over all pixels and channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// `sqrt(mean((img - ref)^2))`.
    pub rmse: f64,
    /// `rmse / mean(ref)` (scenes/README.md's "relative RMSE"); infinite if `mean(ref)` is 0.
    pub rel_rmse: f64,
    /// `mean((img - ref)^2 / (ref^2 + REL_MSE_EPSILON))`, the usual relative MSE.
    pub rel_mse: f64,
    /// `mean(img)`.
    pub mean_image: f64,
    /// `mean(ref)`.
    pub mean_reference: f64,
    /// `max |img - ref|`.
    pub max_abs_error: f64,
}

/// The mean of each `factor x factor` block: a `W x H` image becomes `W/factor x H/factor`.
/// Error if `factor` is 0 or does not divide both sides.
pub fn box_downsample(image: &Image, factor: u32) -> Result<Image, OutputError> {
    let operation = format!(
        "box-downsampling a {}x{} image by {factor}",
        image.width, image.height
    );
    image.check_len(&operation)?;
    if factor == 0 || image.width % factor != 0 || image.height % factor != 0 {
        return Err(OutputError::Image {
            operation,
            message: "the factor must be a positive divisor of both width and height".to_string(),
        });
    }
    let (width, height) = (image.width / factor, image.height / factor);
    let block_area = f64::from(factor) * f64::from(factor);
    let mut out = Image::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f64; 3];
            for dy in 0..factor {
                let row = (y * factor + dy) as usize * image.width as usize;
                let start = row + (x * factor) as usize;
                for pixel in &image.pixels[start..start + factor as usize] {
                    for (s, &v) in sum.iter_mut().zip(pixel) {
                        *s += f64::from(v);
                    }
                }
            }
            out.set(x, y, sum.map(|s| (s / block_area) as f32));
        }
    }
    Ok(out)
}

/// Fits `reference` to a `width x height` render: a copy if the sizes are equal, a box downsample
/// if the reference is the same integer multiple `k` of the size on both axes, an error otherwise.
pub fn downsample_to(reference: &Image, width: u32, height: u32) -> Result<Image, OutputError> {
    let operation = format!(
        "fitting a {}x{} reference to {width}x{height}",
        reference.width, reference.height
    );
    reference.check_len(&operation)?;
    if (reference.width, reference.height) == (width, height) {
        return Ok(reference.clone());
    }
    let factor = if width > 0 && height > 0 {
        reference.width / width
    } else {
        0
    };
    if factor == 0 || reference.width != factor * width || reference.height != factor * height {
        return Err(OutputError::Image {
            operation,
            message: "the reference must be the same integer multiple of the render size on both \
                      axes (render at width/k x height/k)"
                .to_string(),
        });
    }
    box_downsample(reference, factor)
}

/// RMSE, relative RMSE, relative MSE and means of `image` against `reference` (same size).
/// A non-finite pixel makes the sums, and so the metrics, non-finite.
pub fn compare(image: &Image, reference: &Image) -> Result<Metrics, OutputError> {
    let operation = || {
        format!(
            "comparing a {}x{} image with a {}x{} reference",
            image.width, image.height, reference.width, reference.height
        )
    };
    image.check_len(&operation())?;
    reference.check_len(&operation())?;
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(OutputError::Image {
            operation: operation(),
            message: "the sizes differ (downsample the reference first)".to_string(),
        });
    }
    if image.pixels.is_empty() {
        return Err(OutputError::Image {
            operation: operation(),
            message: "the images are empty".to_string(),
        });
    }

    let mut sum_sq = 0.0f64;
    let mut sum_rel_sq = 0.0f64;
    let mut sum_image = 0.0f64;
    let mut sum_reference = 0.0f64;
    let mut max_abs_error = 0.0f64;
    for (img, reference) in image.pixels.iter().zip(&reference.pixels) {
        for (&a, &b) in img.iter().zip(reference) {
            let (a, b) = (f64::from(a), f64::from(b));
            let d = a - b;
            sum_sq += d * d;
            sum_rel_sq += d * d / (b * b + REL_MSE_EPSILON);
            sum_image += a;
            sum_reference += b;
            // `f64::max` would drop a NaN; keep it visible instead.
            max_abs_error = if d.is_nan() || max_abs_error.is_nan() {
                f64::NAN
            } else {
                max_abs_error.max(d.abs())
            };
        }
    }
    let n = (image.pixels.len() * 3) as f64;
    let rmse = (sum_sq / n).sqrt();
    let mean_reference = sum_reference / n;
    Ok(Metrics {
        rmse,
        rel_rmse: rmse / mean_reference,
        rel_mse: sum_rel_sq / n,
        mean_image: sum_image / n,
        mean_reference,
        max_abs_error,
    })
}

/// How concentrated the squared error of `image` against `reference` (same size) is: the share of
/// the total squared error held by the `fraction` of pixels with the largest squared error (a
/// pixel's error summed over its channels). A share far above `fraction` means a few pixels
/// (fireflies, an aliased edge) make the RMSE. 0 when there is no error, NaN when a pixel is NaN;
/// an error on a size mismatch.
pub fn worst_pixels_error_share(
    image: &Image,
    reference: &Image,
    fraction: f64,
) -> Result<f64, OutputError> {
    let errors = pixel_squared_errors(image, reference)?;
    let mut sorted = errors
        .pixels
        .iter()
        .map(|p| f64::from(p[0]))
        .collect::<Vec<_>>();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let total: f64 = sorted.iter().sum();
    if total.is_nan() {
        return Ok(f64::NAN); // a NaN pixel stays visible, as in `compare`
    }
    if total <= 0.0 {
        return Ok(0.0);
    }
    let count = ((sorted.len() as f64 * fraction).ceil() as usize).clamp(1, sorted.len());
    Ok(sorted[..count].iter().sum::<f64>() / total)
}

/// Per pixel, the squared error summed over the channels, `sum_c (img_c - ref_c)^2`, in all three
/// channels of the result (a grey picture of where the error is).
pub fn pixel_squared_errors(image: &Image, reference: &Image) -> Result<Image, OutputError> {
    let operation = format!(
        "comparing a {}x{} image with a {}x{} reference",
        image.width, image.height, reference.width, reference.height
    );
    image.check_len(&operation)?;
    reference.check_len(&operation)?;
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(OutputError::Image {
            operation,
            message: "the sizes differ (downsample the reference first)".to_string(),
        });
    }
    let mut out = Image::new(image.width, image.height);
    for (o, (a, b)) in out
        .pixels
        .iter_mut()
        .zip(image.pixels.iter().zip(&reference.pixels))
    {
        let sq: f64 = a
            .iter()
            .zip(b)
            .map(|(&a, &b)| (f64::from(a) - f64::from(b)).powi(2))
            .sum();
        *o = [sq as f32; 3];
    }
    Ok(out)
}
