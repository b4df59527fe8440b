//! PNG preview (DESIGN.md §6): 8-bit sRGB, for looking at, never for measuring.
//!
//! Tone mapping is deliberately the simplest that keeps radiometry readable: scale by
//! `2^exposure`, clamp to [0, 1] (no Reinhard, so a mid-grey 0.5 at exposure 0 stays 0.5 and
//! brightness steps of one stop are one `exposure` step), then the exact piecewise sRGB transfer
//! function (IEC 61966-2-1) and rounding to the nearest 8-bit code. The file carries an `sRGB`
//! chunk. Row 0 of the image is the top row of the PNG.

use std::path::Path;

use super::atomic_file::write_atomically;
use super::{Image, Operation, OutputError};

/// Writes `image` as an 8-bit RGB PNG through a temporary file renamed over `path`.
/// Refuses non-finite pixels and a non-finite `exposure`, like [`write_exr`](super::write_exr).
pub fn write_png(path: &Path, image: &Image, exposure: f32) -> Result<(), OutputError> {
    let operation = Operation::WritePng;
    let invalid = |message: String| OutputError::Invalid {
        operation,
        path: path.to_path_buf(),
        message,
    };
    image
        .check_len("image")
        .map_err(|e| invalid(e.to_string()))?;
    if image.width == 0 || image.height == 0 {
        return Err(invalid(format!(
            "the image is empty ({}x{})",
            image.width, image.height
        )));
    }
    if !exposure.is_finite() {
        return Err(invalid(format!("exposure {exposure} is not finite")));
    }
    if let Some((x, y)) = image.first_non_finite() {
        return Err(invalid(format!(
            "refusing to write {} non-finite pixels (NaN or infinity), the first at ({x}, {y})",
            image.non_finite_count()
        )));
    }

    let scale = exposure.exp2();
    let bytes: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|pixel| pixel.map(|v| encode_srgb8(v * scale)))
        .collect();

    let png_error = |source| OutputError::Png {
        operation,
        path: path.to_path_buf(),
        source,
    };
    write_atomically(path, operation, |writer| {
        let mut encoder = png::Encoder::new(writer, image.width, image.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut png_writer = encoder.write_header().map_err(png_error)?;
        png_writer.write_image_data(&bytes).map_err(png_error)?;
        png_writer.finish().map_err(png_error)
    })
}

/// Linear value → 8-bit sRGB code: clamp to [0, 1], sRGB transfer function, round to nearest.
pub fn encode_srgb8(linear: f32) -> u8 {
    let x = f64::from(linear.clamp(0.0, 1.0));
    let encoded = if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (encoded * 255.0).round().clamp(0.0, 255.0) as u8
}
