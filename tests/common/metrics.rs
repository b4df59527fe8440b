//! Image error measures the device tests compare renders with (computed here in f64, independent
//! of `sppm::output::compare`).

use sppm::output::Image;

/// `sqrt(mean((a - r)^2)) / mean(r)` over the (value, reference) pairs: scenes/README.md's
/// relative RMSE.
pub fn relative_rmse_of(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    let (mut sum_sq, mut sum_reference, mut n) = (0.0f64, 0.0f64, 0usize);
    for (a, r) in pairs {
        sum_sq += (a - r).powi(2);
        sum_reference += r;
        n += 1;
    }
    (sum_sq / n as f64).sqrt() / (sum_reference / n as f64)
}

/// Every channel of the pixels where `keep` holds, paired with the reference's.
fn kept_channels<'a>(
    image: &'a Image,
    reference: &'a Image,
    keep: &'a [bool],
) -> impl Iterator<Item = (f64, f64)> + 'a {
    image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .zip(keep)
        .filter(|(_, k)| **k)
        .flat_map(|((a, r), _)| (0..3).map(move |c| (f64::from(a[c]), f64::from(r[c]))))
}

/// Relative RMSE of `image` against `reference` over the channels of the pixels `keep` marks.
pub fn relative_rmse_where(image: &Image, reference: &Image, keep: &[bool]) -> f64 {
    relative_rmse_of(kept_channels(image, reference, keep))
}

/// Relative RMSE of every channel of every pixel against the constant `expected`.
pub fn relative_rmse_to(image: &Image, expected: f64) -> f64 {
    relative_rmse_of(
        image
            .pixels
            .iter()
            .flatten()
            .map(|&v| (f64::from(v), expected)),
    )
}

/// mean(image) / mean(reference) over the pixels `keep` marks.
pub fn mean_ratio_where(image: &Image, reference: &Image, keep: &[bool]) -> f64 {
    let (a, r) =
        kept_channels(image, reference, keep).fold((0.0, 0.0), |(sa, sr), (a, r)| (sa + a, sr + r));
    a / r
}
