//! The environment map's EXR, read block by block (DESIGN.md §5).
//!
//! The header is checked before any pixel is read: the data window must be the display window
//! (as for references, `output::read_exr`), each side within `MAX_ENVIRONMENT_MAP_SIDE`, R, G
//! and B present and not subsampled, and one block at most [`MAX_BLOCK_BYTES`]. Rows of texels
//! are then allocated as their blocks arrive, so memory follows the pixel data the file holds,
//! never the size its header claims (the exr crate's image reader allocates the whole image
//! first: 34 GB for a 25 KB file whose data window was edited).

use std::io::{Cursor, Read, Seek};
use std::path::Path;

use exr::block::reader::{ChunksReader, Reader};
use exr::meta::attribute::SampleType;
use exr::meta::header::Header;
use exr::meta::BlockDescription;
use exr::prelude::f16;

use crate::scene::{EnvironmentMap, MAX_ENVIRONMENT_MAP_SIDE};

/// Largest uncompressed block (lines or tile times bytes per pixel) accepted; DWAB's 256 lines
/// of an 8192-wide RGB float map are 25 MB.
const MAX_BLOCK_BYTES: usize = 64 << 20;

/// Reads the R, G and B channels of the first layer's full-resolution level; also returns the
/// file's bytes (the scene's content hash).
pub(in crate::scene) fn read(path: &Path) -> Result<(EnvironmentMap, Vec<u8>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let reader = exr::block::read(Cursor::new(bytes.as_slice()), false).map_err(not_exr)?;
    let header = reader
        .headers()
        .first()
        .ok_or("the file has no header")?
        .clone();
    let rgb = check_header(&header)?;
    let (width, height) = (header.layer_size.width(), header.layer_size.height());
    let rows = read_rows(reader, &header, rgb)?;
    let map = EnvironmentMap {
        width: width as u32,
        height: height as u32,
        texels: rows.concat(),
    };
    Ok((map, bytes))
}

fn not_exr(e: exr::error::Error) -> String {
    format!("not a readable EXR file: {e}")
}

/// Checks the header before any pixel is read; returns the indices of the R, G and B channels.
fn check_header(header: &Header) -> Result<[usize; 3], String> {
    if header.deep {
        return Err("deep data is not supported".into());
    }
    let display = header.shared_attributes.display_window;
    let position = header.own_attributes.layer_position;
    if position != display.position || header.layer_size != display.size {
        return Err(format!(
            "data window {position:?}+{:?} differs from display window {:?}+{:?}; cropped or \
             overscan EXRs are not supported",
            header.layer_size, display.position, display.size
        ));
    }
    let (width, height) = (header.layer_size.width(), header.layer_size.height());
    let side = MAX_ENVIRONMENT_MAP_SIDE as usize;
    if width == 0 || height == 0 || width > side || height > side {
        return Err(format!(
            "is {width}x{height}; each side must be in 1..={side}"
        ));
    }
    let channels = &header.channels.list;
    let find = |name: &str| {
        let index = channels
            .iter()
            .position(|c| c.name.eq(name))
            .ok_or_else(|| {
                let found: Vec<String> = channels.iter().map(|c| c.name.to_string()).collect();
                format!(
                    "no channel {name} in the first part (channels: {})",
                    found.join(", ")
                )
            })?;
        if channels[index].sampling != exr::math::Vec2(1, 1) {
            return Err(format!("channel {name} is subsampled; not supported"));
        }
        Ok(index)
    };
    let rgb = [find("R")?, find("G")?, find("B")?];
    let block_pixels = match header.blocks {
        BlockDescription::ScanLines => {
            width.saturating_mul(header.compression.scan_lines_per_block())
        }
        BlockDescription::Tiles(tiles) => tiles.tile_size.area(),
    };
    let block_bytes = block_pixels.saturating_mul(header.channels.bytes_per_pixel);
    if block_bytes > MAX_BLOCK_BYTES {
        return Err(format!(
            "one block holds {block_bytes} bytes of pixels, more than the {} MiB accepted",
            MAX_BLOCK_BYTES >> 20
        ));
    }
    Ok(rgb)
}

/// The texel rows of the channels `rgb` (R, G, B), each allocated when its first block arrives;
/// every sample must arrive exactly once.
fn read_rows<R: Read + Seek>(
    reader: Reader<R>,
    header: &Header,
    rgb: [usize; 3],
) -> Result<Vec<Vec<[f32; 3]>>, String> {
    let (width, height) = (header.layer_size.width(), header.layer_size.height());
    let channels = &header.channels.list;
    // rows[y]: the row's texels once a block has reached it; filled[y]: samples written per channel.
    let mut rows: Vec<Vec<[f32; 3]>> = vec![Vec::new(); height];
    let mut filled = vec![[0usize; 3]; height];
    let mut decompressor = reader
        .all_chunks(false)
        .map_err(not_exr)?
        .sequential_decompressor(false);
    while let Some(block) = decompressor.decompress_next_block() {
        let block = block.map_err(not_exr)?;
        if block.index.layer != 0 || block.index.level != exr::math::Vec2(0, 0) {
            continue;
        }
        for line in block.lines(&header.channels) {
            let location = line.location;
            let Some(component) = rgb.iter().position(|&c| c == location.channel) else {
                continue;
            };
            let (x0, y) = (location.position.x(), location.position.y());
            let (Some(row), Some(count)) = (rows.get_mut(y), filled.get_mut(y)) else {
                return Err(format!("a block holds row {y}, outside the {height} rows"));
            };
            if x0 + location.sample_count > width {
                return Err(format!("a block holds row {y} beyond its width {width}"));
            }
            if row.is_empty() {
                row.resize(width, [0.0; 3]);
            }
            let values: exr::error::Result<Vec<f32>> = match channels[location.channel].sample_type
            {
                SampleType::F16 => line
                    .read_samples::<f16>()
                    .map(|v| v.map(f16::to_f32))
                    .collect(),
                SampleType::F32 => line.read_samples::<f32>().collect(),
                SampleType::U32 => line
                    .read_samples::<u32>()
                    .map(|v| v.map(|u| u as f32))
                    .collect(),
            };
            for (texel, value) in row[x0..].iter_mut().zip(values.map_err(not_exr)?) {
                texel[component] = value;
            }
            count[component] += location.sample_count;
        }
    }
    if let Some(y) = filled.iter().position(|f| f.iter().any(|&n| n != width)) {
        return Err(format!(
            "row {y} has {:?} of its {width} R, G, B samples (missing or repeated blocks)",
            filled[y]
        ));
    }
    Ok(rows)
}
