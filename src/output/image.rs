//! A linear RGB float image, the currency of the output module.

use super::OutputError;

/// Linear RGB radiance, `f32` per channel, row-major with row 0 at the TOP of the picture (the EXR
/// and PNG convention): pixel `(x, y)` is `pixels[y * width + x]`.
///
/// The fields are public; functions that take an `Image` check that `pixels.len()` is
/// `width * height` and return an error otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// A black image of `width x height` pixels.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            pixels: vec![[0.0; 3]; pixel_count(width, height)],
        }
    }

    /// Wraps `pixels` (row-major, top row first), checking that there are `width * height` of them.
    pub fn from_pixels(
        width: u32,
        height: u32,
        pixels: Vec<[f32; 3]>,
    ) -> Result<Image, OutputError> {
        let image = Image {
            width,
            height,
            pixels,
        };
        image.check_len("making an image")?;
        Ok(image)
    }

    /// The pixel at column `x`, row `y` (row 0 at the top). Panics if out of bounds, like indexing.
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[self.index(x, y)]
    }

    /// Sets the pixel at column `x`, row `y`. Panics if out of bounds, like indexing.
    pub fn set(&mut self, x: u32, y: u32, value: [f32; 3]) {
        let index = self.index(x, y);
        self.pixels[index] = value;
    }

    /// Mean of each channel over all pixels, accumulated in f64 (NaN for an empty image).
    pub fn mean(&self) -> [f64; 3] {
        let mut sum = [0.0f64; 3];
        for pixel in &self.pixels {
            for (s, &v) in sum.iter_mut().zip(pixel) {
                *s += f64::from(v);
            }
        }
        let n = self.pixels.len() as f64;
        sum.map(|s| s / n)
    }

    /// Mean over all pixels and channels, accumulated in f64 (NaN for an empty image). This is the
    /// `mean(ref)` of scenes/README.md's relative RMSE and the `"mean"` of scenes/*/meta.json.
    pub fn mean_all(&self) -> f64 {
        let [r, g, b] = self.mean();
        (r + g + b) / 3.0
    }

    /// Number of pixels with at least one NaN or infinite channel.
    pub fn non_finite_count(&self) -> usize {
        self.pixels
            .iter()
            .filter(|pixel| !pixel.iter().all(|v| v.is_finite()))
            .count()
    }

    /// `(x, y)` of the first pixel (in row-major order) with a non-finite channel.
    pub fn first_non_finite(&self) -> Option<(u32, u32)> {
        let index = self
            .pixels
            .iter()
            .position(|pixel| !pixel.iter().all(|v| v.is_finite()))?;
        let width = self.width.max(1) as usize;
        Some(((index % width) as u32, (index / width) as u32))
    }

    /// Error unless `pixels.len() == width * height`; `operation` starts the message.
    pub(crate) fn check_len(&self, operation: &str) -> Result<(), OutputError> {
        let expected = pixel_count(self.width, self.height);
        if self.pixels.len() == expected {
            Ok(())
        } else {
            Err(OutputError::Image {
                operation: operation.to_string(),
                message: format!(
                    "a {}x{} image needs {expected} pixels but has {}",
                    self.width,
                    self.height,
                    self.pixels.len()
                ),
            })
        }
    }

    fn index(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside a {}x{} image",
            self.width,
            self.height
        );
        y as usize * self.width as usize + x as usize
    }
}

fn pixel_count(width: u32, height: u32) -> usize {
    width as usize * height as usize
}
