//! The `--checkpoint` file: the render state the next iteration needs, loaded whole or refused.
//!
//! Format version 1 (`CHECKPOINT_VERSION`); integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SPPMCKPT` |
//! | 4 | format version, u32 |
//! | 8 | header length H, u64 |
//! | H | header, UTF-8 JSON: [`CheckpointHeader`] |
//! | sum of `buffers[].bytes` | each state buffer's bytes, in the header's order |
//! | 32 | SHA-256 of every byte before it |
//!
//! A file is loaded only when its length is what its header says and the checksum matches, so
//! a torn or corrupted file is detected, never loaded. Files are written to a temporary file
//! and renamed (atomic_file.rs): a crash mid-write leaves the previous checkpoint whole.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::atomic_file::write_atomically;
use super::{Operation, OutputError};

pub const CHECKPOINT_MAGIC: &[u8; 8] = b"SPPMCKPT";
pub const CHECKPOINT_VERSION: u32 = 1;
/// Magic, version and header length.
const PREAMBLE_BYTES: usize = 20;
const CHECKSUM_BYTES: usize = 32;
/// A header is a few kilobytes; anything longer is not one.
const MAX_HEADER_BYTES: u64 = 1 << 20;

/// Everything but the buffers' bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    /// The scene file as the render was given it (for the messages only).
    pub scene: String,
    /// `Scene::content_hash`: the scene file and every file it references.
    pub scene_hash: String,
    /// The device that rendered it; resuming elsewhere works but gives other bits.
    pub device: String,
    /// Every setting the state depends on, as (command-line name, value).
    pub settings: Vec<(String, String)>,
    pub totals: RenderTotals,
    pub buffers: Vec<BufferHeader>,
}

/// The render's running totals (`RenderStats` less the pass timings).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RenderTotals {
    pub iterations: u32,
    pub photons_emitted: u64,
    pub camera_rays: u64,
    pub photon_rays: u64,
    pub grid_entries: u64,
    pub grid_entries_scanned: u64,
    pub camera_paths_cut: u64,
    pub photon_paths_cut: u64,
    pub photon_flux_cut: f64,
    /// Render time so far: `--time` counts it.
    pub elapsed_seconds: f64,
    /// Room in the photon buffers, the grid's entries and its hash buckets (`PhotonCapacity`):
    /// a resumed render starts with the same buffers, so it grows them where the uninterrupted
    /// render would.
    pub photon_capacity: u32,
    pub grid_entry_capacity: u32,
    pub hash_cells: u32,
}

/// One state buffer: its binding (src/interface.rs), name and length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BufferHeader {
    pub binding: u32,
    pub name: String,
    pub bytes: u64,
}

pub struct Checkpoint {
    pub header: CheckpointHeader,
    /// The bytes of each of `header.buffers`, in order.
    pub buffers: Vec<Vec<u8>>,
}

/// Writes every byte through the checksum.
struct HashingWriter<'a, W: Write> {
    inner: &'a mut W,
    hasher: Sha256,
}

impl<W: Write> HashingWriter<'_, W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.hasher.update(bytes);
        self.inner.write_all(bytes)
    }
}

impl Checkpoint {
    /// Writes the checkpoint atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        self.write_with_pause(path, None)
    }

    /// `write`, sleeping halfway through the temporary file for `pause` (the crash tests kill
    /// the process there, see `tests/long_renders_device.rs`).
    pub fn write_with_pause(
        &self,
        path: &Path,
        pause: Option<std::time::Duration>,
    ) -> Result<(), OutputError> {
        let operation = Operation::WriteCheckpoint;
        let invalid = |message: String| OutputError::Invalid {
            operation,
            path: path.to_path_buf(),
            message,
        };
        if self.buffers.len() != self.header.buffers.len()
            || self
                .buffers
                .iter()
                .zip(&self.header.buffers)
                .any(|(b, h)| b.len() as u64 != h.bytes)
        {
            return Err(invalid("the buffers do not match their headers".into()));
        }
        let header = serde_json::to_vec(&self.header).map_err(|source| OutputError::Json {
            operation,
            path: path.to_path_buf(),
            source,
        })?;
        write_atomically(path, operation, |file| {
            let io_error = |source| OutputError::Io {
                operation,
                path: path.to_path_buf(),
                source,
            };
            let mut out = HashingWriter {
                inner: file,
                hasher: Sha256::new(),
            };
            out.put(CHECKPOINT_MAGIC).map_err(io_error)?;
            out.put(&CHECKPOINT_VERSION.to_le_bytes())
                .map_err(io_error)?;
            out.put(&(header.len() as u64).to_le_bytes())
                .map_err(io_error)?;
            out.put(&header).map_err(io_error)?;
            for (i, buffer) in self.buffers.iter().enumerate() {
                if i == self.buffers.len() / 2 {
                    if let Some(pause) = pause {
                        out.inner.flush().map_err(io_error)?;
                        std::thread::sleep(pause);
                    }
                }
                out.put(buffer).map_err(io_error)?;
            }
            let checksum = out.hasher.finalize();
            out.inner.write_all(&checksum).map_err(io_error)
        })
    }

    /// Reads a checkpoint, refusing a file that is not one, has another format version, or
    /// whose length or checksum says it is torn or corrupted.
    pub fn read(path: &Path) -> Result<Checkpoint, OutputError> {
        let operation = Operation::ReadCheckpoint;
        let invalid = |message: String| OutputError::Invalid {
            operation,
            path: path.to_path_buf(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|source| OutputError::Io {
            operation,
            path: path.to_path_buf(),
            source,
        })?;
        if bytes.len() < PREAMBLE_BYTES || &bytes[..8] != CHECKPOINT_MAGIC {
            return Err(invalid(
                "not an sppm checkpoint (it does not start with SPPMCKPT)".into(),
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != CHECKPOINT_VERSION {
            return Err(invalid(format!(
                "format version {version}; this sppm reads version {CHECKPOINT_VERSION} only"
            )));
        }
        let torn = |what: String| {
            invalid(format!(
                "torn or corrupted ({what}); it is not loaded, resume from another checkpoint \
                 or render afresh"
            ))
        };
        let header_bytes = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        if bytes.len() < PREAMBLE_BYTES + CHECKSUM_BYTES {
            return Err(torn(format!("{} bytes, shorter than any", bytes.len())));
        }
        let body = bytes.len() - CHECKSUM_BYTES;
        if header_bytes > MAX_HEADER_BYTES || PREAMBLE_BYTES as u64 + header_bytes > body as u64 {
            return Err(torn(format!(
                "a header of {header_bytes} bytes in a file of {} bytes",
                bytes.len()
            )));
        }
        let header_end = PREAMBLE_BYTES + header_bytes as usize;
        let header: Option<CheckpointHeader> =
            serde_json::from_slice(&bytes[PREAMBLE_BYTES..header_end]).ok();
        if let Some(header) = &header {
            let declared = header
                .buffers
                .iter()
                .try_fold(header_end as u64, |total, b| total.checked_add(b.bytes));
            if declared != Some(body as u64) {
                return Err(torn(format!(
                    "{} bytes where its header declares {}",
                    bytes.len(),
                    declared.map_or("more than 2^64".into(), |d| (d + CHECKSUM_BYTES as u64)
                        .to_string())
                )));
            }
        }
        let checksum = Sha256::digest(&bytes[..body]);
        if checksum[..] != bytes[body..] {
            return Err(torn("its SHA-256 does not match its contents".into()));
        }
        let header = header.ok_or_else(|| torn("its header is not a checkpoint header".into()))?;
        let mut buffers = Vec::with_capacity(header.buffers.len());
        let mut offset = header_end;
        for buffer in &header.buffers {
            let end = offset + buffer.bytes as usize;
            buffers.push(bytes[offset..end].to_vec());
            offset = end;
        }
        Ok(Checkpoint { header, buffers })
    }

    /// Why this checkpoint cannot be resumed by a render of the scene `scene` (content hash
    /// `scene_hash`) with `settings`, or None when it can.
    pub fn refusal(
        &self,
        scene: &str,
        scene_hash: &str,
        settings: &[(String, String)],
    ) -> Option<ResumeRefusal> {
        let header = &self.header;
        if header.scene_hash != scene_hash {
            let resolved = |s: &str| std::fs::canonicalize(s).ok();
            let same_file = header.scene == scene
                || resolved(&header.scene).is_some_and(|p| Some(p) == resolved(scene));
            let scene = scene.to_string();
            return Some(if same_file {
                ResumeRefusal::SceneChanged { scene }
            } else {
                ResumeRefusal::OtherScene {
                    saved: header.scene.clone(),
                    scene,
                }
            });
        }
        for (name, value) in settings {
            match header.settings.iter().find(|(n, _)| n == name) {
                Some((_, saved)) if saved == value => {}
                Some((_, saved)) => {
                    return Some(ResumeRefusal::SettingDiffers {
                        name: name.clone(),
                        saved: saved.clone(),
                        value: value.clone(),
                    })
                }
                None => return Some(ResumeRefusal::SettingMissing { name: name.clone() }),
            }
        }
        None
    }
}

/// Why a checkpoint cannot continue a render: its scene, settings or state do not match.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResumeRefusal {
    #[error("the content of {scene} (or of a file it references) changed since the checkpoint was written")]
    SceneChanged { scene: String },
    #[error("it was rendered from another scene, {saved}, not {scene}")]
    OtherScene { saved: String, scene: String },
    #[error("it was rendered with {name} {saved}, this render has {name} {value}")]
    SettingDiffers {
        name: String,
        saved: String,
        value: String,
    },
    #[error("it does not record the setting {name}")]
    SettingMissing { name: String },
    #[error("it holds the buffers of bindings {listed:?}, this render keeps {kept:?}")]
    Buffers { listed: Vec<u32>, kept: Vec<u32> },
    #[error("its {name} buffer has {saved} bytes, this render's {live}")]
    BufferSize { name: String, saved: u64, live: u64 },
    #[error("its photon buffers ({photons} photons, {entries} grid entries, {hash_cells} hash cells) do not fit this device")]
    PhotonBuffers {
        photons: u32,
        entries: u32,
        hash_cells: u32,
    },
    #[error("its render time {seconds} s is not a duration")]
    RenderTime { seconds: f64 },
}
