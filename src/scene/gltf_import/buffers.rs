//! The files a scene refers to: its buffers (the GLB binary chunk, files inside the scene's
//! folder, base64 `data:` URIs), each cut to its `byteLength`, and the rules every URI follows
//! (images and the environment map too): `data:` URIs decoded, relative paths %-decoded and kept
//! inside the scene's folder.

use std::fs;
use std::path::{Path, PathBuf};

use base64::Engine;
use gltf::buffer::Source;
use gltf::Document;

use super::ContentHash;
use crate::scene::SceneError;

/// Loads every buffer, cut to its declared `byteLength`.
pub(super) fn load_buffers(
    file: &Path,
    document: &Document,
    blob: Option<Vec<u8>>,
    content: &ContentHash,
) -> Result<Vec<Vec<u8>>, SceneError> {
    let folder = file.parent().unwrap_or(Path::new(""));
    let mut blob = blob;
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let index = buffer.index();
        let (element, data) = match buffer.source() {
            Source::Bin => {
                let element = format!("buffers[{index}]");
                let data = blob.take().ok_or_else(|| {
                    SceneError::new(
                        file,
                        &element,
                        "refers to the GLB binary chunk, but the file has none \
                         (or another buffer already uses it)",
                    )
                })?;
                (element, data)
            }
            Source::Uri(uri) => {
                if let Some(data_uri) = uri.strip_prefix("data:") {
                    let element = format!("buffers[{index}] data: URI");
                    let data = decode_data_uri(data_uri)
                        .map_err(|message| SceneError::new(file, &element, message))?;
                    (element, data)
                } else {
                    let shown: String = uri.chars().take(200).collect();
                    let element = format!("buffers[{index}] uri {shown:?}");
                    let relative = relative_path(uri)
                        .map_err(|message| SceneError::new(file, &element, message))?;
                    let path = folder.join(relative);
                    let data = fs::read(&path).map_err(|e| {
                        let message = format!("cannot read {}: {e}", path.display());
                        SceneError::new(file, &element, message)
                    })?;
                    content.add(&data);
                    (element, data)
                }
            }
        };
        let declared = buffer.length();
        if data.len() < declared {
            return Err(SceneError::new(
                file,
                element,
                format!(
                    "has {} bytes, shorter than its byteLength {declared}",
                    data.len()
                ),
            ));
        }
        let mut data = data;
        data.truncate(declared);
        buffers.push(data);
    }
    Ok(buffers)
}

/// `data:[<media type>];base64,<payload>` (the part after `data:`).
pub(super) fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (header, payload) = uri
        .split_once(',')
        .ok_or("data: URI has no ',' before its payload")?;
    if !header.ends_with(";base64") {
        return Err("only base64 data: URIs are supported".into());
    }
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    engine
        .decode(payload.trim())
        .map_err(|e| format!("invalid base64 payload: {e}"))
}

/// A buffer URI as a path relative to the scene's folder; anything that could leave the folder
/// (other schemes, absolute paths, `..` above the folder) is refused.
pub(super) fn relative_path(uri: &str) -> Result<PathBuf, String> {
    const ONLY: &str = "buffers must be files inside the scene's folder or base64 data: URIs";
    if uri.is_empty() {
        return Err("empty URI".into());
    }
    // RFC 3986 scheme: a letter, then letters, digits, '+', '-', '.', then ':' (also catches `C:`).
    if let Some((scheme, _)) = uri.split_once(':') {
        let mut chars = scheme.chars();
        let is_scheme = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c));
        if is_scheme {
            return Err(format!("URI scheme \"{scheme}:\" is not supported; {ONLY}"));
        }
    }
    let decoded = percent_decode(uri)?;
    if decoded.starts_with(['/', '\\']) {
        return Err(format!("absolute paths are not allowed; {ONLY}"));
    }
    let mut path = PathBuf::new();
    let mut depth = 0usize;
    for part in decoded.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                depth = depth
                    .checked_sub(1)
                    .ok_or_else(|| format!("the path leaves the scene's folder; {ONLY}"))?;
                path.pop();
            }
            part if part.contains('\0') => return Err("the path contains a NUL byte".into()),
            part => {
                depth += 1;
                path.push(part);
            }
        }
    }
    if depth == 0 {
        return Err("the path names the scene's folder, not a file".into());
    }
    Ok(path)
}

/// Decodes `%XX` escapes of a URI into UTF-8 text.
fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&byte) = bytes.get(i) {
        if byte == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or("invalid %-escape in URI")?;
            out.push(hex);
            i += 3;
        } else {
            out.push(byte);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "URI is not UTF-8 after %-decoding".into())
}
