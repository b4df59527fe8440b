//! Write-to-temporary-then-rename, so a reader (or a crash) never sees a half-written file
//! (DESIGN.md §6).
//!
//! The temporary file sits in the target's directory (a rename is only atomic within one file
//! system) and is named `<stem>.<pid>-<n>.tmp.<ext>` (`out.4242-0.tmp.exr`, matched by the
//! repository's `.gitignore`). It is created with `create_new`, so two writers never share one, and
//! removed again on every failure, panics included. The data is `fsync`ed before the rename and,
//! on Unix, the directory after it (best effort) so the new name survives a power cut.

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::{Operation, OutputError};

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// `write_atomically` for a file that is one block of text (SVG, JSON, CSV).
pub(crate) fn write_text_atomically(
    path: &Path,
    operation: Operation,
    text: &str,
) -> Result<(), OutputError> {
    write_atomically(path, operation, |writer| {
        std::io::Write::write_all(writer, text.as_bytes()).map_err(|source| OutputError::Io {
            operation,
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Creates a temporary file next to `path`, lets `write` fill it, then renames it over `path`.
pub(crate) fn write_atomically<F>(
    path: &Path,
    operation: Operation,
    write: F,
) -> Result<(), OutputError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
{
    let io_error = |source| OutputError::Io {
        operation,
        path: path.to_path_buf(),
        source,
    };

    let temp_path = temp_path_for(path).ok_or_else(|| OutputError::Invalid {
        operation,
        path: path.to_path_buf(),
        message: "not a file name".to_string(),
    })?;

    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp_path)
        .map_err(io_error)?;
    let mut guard = RemoveOnDrop(Some(temp_path));

    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    let file = writer.into_inner().map_err(|e| io_error(e.into_error()))?;
    file.sync_all().map_err(io_error)?;
    drop(file);

    if let Some(temp_path) = guard.0.as_deref() {
        fs::rename(temp_path, path).map_err(io_error)?;
    }
    guard.0 = None;

    #[cfg(unix)]
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        // Best effort: some file systems do not support syncing a directory.
        if let Ok(dir) = File::open(dir) {
            let _ = dir.sync_all();
        }
    }
    Ok(())
}

/// `dir/out.exr` → `dir/out.<pid>-<n>.tmp.exr`; `None` if `path` has no file name.
fn temp_path_for(path: &Path) -> Option<PathBuf> {
    let stem = path.file_stem()?;
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut name = OsString::from(stem);
    name.push(format!(".{}-{n}.tmp", std::process::id()));
    if let Some(extension) = path.extension() {
        name.push(".");
        name.push(extension);
    }
    Some(path.with_file_name(name))
}

/// Removes the temporary file unless disarmed (set to `None`) after the rename.
struct RemoveOnDrop(Option<PathBuf>);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        if let Some(path) = self.0.take() {
            let _ = fs::remove_file(path);
        }
    }
}
