//! EXR in and out (DESIGN.md §6): float32, linear, one part.
//!
//! Layout written by [`write_exr`]: one unnamed part (the plain single-part scan-line file every
//! EXR reader opens), ZIP compression in blocks of 16 lines (lossless, what Mitsuba writes too),
//! channels `R,G,B` for the image and `<layer>.R, <layer>.G, <layer>.B` for each extra layer (the
//! OpenEXR naming convention for layers inside one part, shown as layers by viewers). Metadata are
//! `string` attributes of the header; a `software` attribute says `sppm <version>`.
//!
//! The exr crate keeps custom attributes in a hash map, so their order in the header (and hence
//! the file's bytes) can differ between two runs that write the same pixels and metadata:
//! compare pixels, not file hashes.
//!
//! The bundled references (scenes/*/reference.exr, stderr.exr, plane-point/analytic.exr, written by
//! Mitsuba 3) are one unnamed part with channels `B,G,R` (stored sorted), float32, ZIP16, scan
//! lines in increasing order, data window equal to the display window at origin (0, 0) and no
//! custom attributes.

use std::collections::HashSet;
use std::path::Path;

use exr::meta::header::standard_names;
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Layer, LayerAttributes,
    MetaData, ReadChannels, ReadLayers, SmallVec, Text, WritableImage,
};

use super::atomic_file::write_atomically;
use super::metrics::downsample_to;
use super::{Image, Operation, OutputError};

/// Writes `image` (and each `(name, layer)` of `layers` as channels `name.R/.G/.B`) as a float32
/// EXR with `metadata` as string attributes, through a temporary file renamed over `path`.
///
/// Refused, with nothing written: any non-finite pixel in the image or a layer ("refusing to write
/// N non-finite pixels"), an empty image, a layer whose size differs from the image's, a layer name
/// that is empty, repeated, or not plain ASCII without `.`, and a metadata name that is empty,
/// repeated, longer than 255 bytes, or one of the standard EXR attribute names (`owner`,
/// `comments`, `software`, ...). Metadata values may be any UTF-8 text (stored as its bytes).
pub fn write_exr(
    path: &Path,
    image: &Image,
    layers: &[(&str, &Image)],
    metadata: &[(&str, String)],
) -> Result<(), OutputError> {
    let operation = Operation::WriteExr;
    let invalid = |message: String| OutputError::Invalid {
        operation,
        path: path.to_path_buf(),
        message,
    };

    check_writable(image, "image").map_err(invalid)?;
    let mut layer_names = HashSet::new();
    for &(name, layer) in layers {
        check_layer_name(name).map_err(invalid)?;
        if !layer_names.insert(name) {
            return Err(invalid(format!("layer \"{name}\" given twice")));
        }
        if (layer.width, layer.height) != (image.width, image.height) {
            return Err(invalid(format!(
                "layer \"{name}\" is {}x{} but the image is {}x{}",
                layer.width, layer.height, image.width, image.height
            )));
        }
        check_writable(layer, &format!("layer \"{name}\"")).map_err(invalid)?;
    }

    let mut attributes = LayerAttributes {
        software_name: Text::new_or_none(concat!("sppm ", env!("CARGO_PKG_VERSION"))),
        ..LayerAttributes::default()
    };
    for (key, value) in metadata {
        check_metadata_name(key).map_err(invalid)?;
        let value = AttributeValue::Text(Text::from_slice_unchecked(value.as_bytes()));
        if attributes
            .other
            .insert(Text::from_slice_unchecked(key.as_bytes()), value)
            .is_some()
        {
            return Err(invalid(format!("metadata \"{key}\" given twice")));
        }
    }

    let mut channels = SmallVec::new();
    push_rgb_channels(&mut channels, "", image).map_err(invalid)?;
    for &(name, layer) in layers {
        push_rgb_channels(&mut channels, &format!("{name}."), layer).map_err(invalid)?;
    }

    let exr_image = exr::prelude::Image::from_layer(Layer::new(
        (image.width as usize, image.height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    ));
    write_atomically(path, operation, |writer| {
        exr_image
            .write()
            .to_buffered(writer)
            .map_err(|source| OutputError::Exr {
                operation,
                path: path.to_path_buf(),
                source,
            })
    })
}

/// Reads channels `R,G,B` (float16, float32 or uint, returned as f32) of the first part of an EXR:
/// the bundled references, or the image of a file from [`write_exr`].
pub fn read_exr(path: &Path) -> Result<Image, OutputError> {
    read_rgb(path, Operation::ReadExr, "")
}

/// Reads the extra layer `layer` (channels `layer.R, layer.G, layer.B`) of a file from
/// [`write_exr`].
pub fn read_exr_layer(path: &Path, layer: &str) -> Result<Image, OutputError> {
    read_rgb(path, Operation::ReadExr, &format!("{layer}."))
}

/// Reads a reference EXR and fits it to a `width x height` render: identity if the sizes match,
/// a box downsample by `k` if the reference is exactly `k` times larger on both axes
/// (scenes/README.md), an error otherwise. Errors begin `reading reference <path>`.
pub fn read_reference(path: &Path, width: u32, height: u32) -> Result<Image, OutputError> {
    let operation = Operation::ReadReference;
    let reference = read_rgb(path, operation, "")?;
    downsample_to(&reference, width, height).map_err(|e| e.in_file(operation, path.to_path_buf()))
}

/// The string attributes of the first header (custom ones, as [`write_exr`] writes them), sorted by
/// name. Values are decoded as UTF-8, or as Latin-1 where they are not valid UTF-8.
pub fn read_exr_metadata(path: &Path) -> Result<Vec<(String, String)>, OutputError> {
    let operation = Operation::ReadExrMetadata;
    let meta = MetaData::read_from_file(path, false).map_err(|source| OutputError::Exr {
        operation,
        path: path.to_path_buf(),
        source,
    })?;
    let header = meta.headers.first().ok_or_else(|| OutputError::Invalid {
        operation,
        path: path.to_path_buf(),
        message: "the file has no header".to_string(),
    })?;
    let mut entries: Vec<(String, String)> = header
        .shared_attributes
        .other
        .iter()
        .chain(&header.own_attributes.other)
        .filter_map(|(name, value)| match value {
            AttributeValue::Text(text) => {
                Some((decode_text(name.bytes()), decode_text(text.bytes())))
            }
            _ => None,
        })
        .collect();
    entries.sort();
    Ok(entries)
}

/// The RGB channels under `prefix` of the EXR at `path`, each failure named with the file and
/// the channel (about 80 lines: the exr crate's reader set-up and one check per failure).
fn read_rgb(path: &Path, operation: Operation, prefix: &str) -> Result<Image, OutputError> {
    let invalid = |message: String| OutputError::Invalid {
        operation,
        path: path.to_path_buf(),
        message,
    };
    let file = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|source| OutputError::Exr {
            operation,
            path: path.to_path_buf(),
            source,
        })?;
    let layer = &file.layer_data;

    // A data window smaller or larger than the display window (crop, overscan) would shift every
    // pixel against the render; references must cover exactly the picture.
    let display = file.attributes.display_window;
    if layer.attributes.layer_position != display.position || layer.size != display.size {
        return Err(invalid(format!(
            "data window {:?}+{:?} differs from display window {:?}+{:?}; cropped or overscan \
             EXRs are not supported",
            layer.attributes.layer_position, layer.size, display.position, display.size
        )));
    }
    let (width, height) = (layer.size.width(), layer.size.height());
    let too_large = || invalid(format!("{width}x{height} pixels is too large"));
    let width_u32 = u32::try_from(width).map_err(|_| too_large())?;
    let height_u32 = u32::try_from(height).map_err(|_| too_large())?;
    let pixel_count = width.checked_mul(height).ok_or_else(too_large)?;

    let channel = |suffix: &str| -> Result<Vec<f32>, OutputError> {
        let name = format!("{prefix}{suffix}");
        let Some(channel) = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.eq(name.as_str()))
        else {
            let found: Vec<String> = layer
                .channel_data
                .list
                .iter()
                .map(|c| c.name.to_string())
                .collect();
            return Err(invalid(format!(
                "no channel {name} in the first part (channels: {})",
                found.join(", ")
            )));
        };
        if channel.sampling != exr::prelude::Vec2(1, 1) {
            return Err(invalid(format!(
                "channel {name} is subsampled; not supported"
            )));
        }
        let values: Vec<f32> = channel.sample_data.values_as_f32().collect();
        if values.len() != pixel_count {
            return Err(invalid(format!(
                "channel {name} has {} samples for {width}x{height} pixels",
                values.len()
            )));
        }
        Ok(values)
    };
    let (r, g, b) = (channel("R")?, channel("G")?, channel("B")?);
    let pixels = r
        .into_iter()
        .zip(g)
        .zip(b)
        .map(|((r, g), b)| [r, g, b])
        .collect();
    Ok(Image {
        width: width_u32,
        height: height_u32,
        pixels,
    })
}

/// Size and finiteness; `what` names the image in the message.
fn check_writable(image: &Image, what: &str) -> Result<(), String> {
    image.check_len(what).map_err(|e| e.to_string())?;
    if image.width == 0 || image.height == 0 {
        return Err(format!(
            "{what} is empty ({}x{})",
            image.width, image.height
        ));
    }
    let non_finite = image.non_finite_count();
    if let Some((x, y)) = image.first_non_finite() {
        return Err(format!(
            "refusing to write {non_finite} non-finite pixels (NaN or infinity) in the {what}, \
             the first at ({x}, {y})"
        ));
    }
    Ok(())
}

fn check_layer_name(name: &str) -> Result<(), String> {
    let plain = |c: char| c.is_ascii_graphic() && c != '.';
    if name.is_empty() || name.len() > 250 || !name.chars().all(plain) {
        return Err(format!(
            "layer name \"{name}\" must be 1 to 250 printable ASCII characters without '.' or spaces"
        ));
    }
    Ok(())
}

fn check_metadata_name(name: &str) -> Result<(), String> {
    if name.is_empty() || name.len() > 255 || name.contains('\0') {
        return Err(format!(
            "metadata name \"{name}\" must be 1 to 255 bytes without NUL"
        ));
    }
    if standard_names::ALL.contains(&name.as_bytes()) {
        return Err(format!(
            "metadata name \"{name}\" is a standard EXR attribute; choose another name"
        ));
    }
    Ok(())
}

fn push_rgb_channels(
    channels: &mut SmallVec<[AnyChannel<FlatSamples>; 4]>,
    prefix: &str,
    image: &Image,
) -> Result<(), String> {
    for (index, suffix) in ["R", "G", "B"].into_iter().enumerate() {
        let name = format!("{prefix}{suffix}");
        let text =
            Text::new_or_none(&name).ok_or_else(|| format!("channel name {name} is not ASCII"))?;
        let samples = image.pixels.iter().map(|pixel| pixel[index]).collect();
        channels.push(AnyChannel::new(text, FlatSamples::F32(samples)));
    }
    Ok(())
}

/// UTF-8 if valid (what `write_exr` stores), else Latin-1 (what the exr crate's own `Text` means).
fn decode_text(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(text) => text.to_string(),
        Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
    }
}
