//! Errors of the output module. Every message names the operation and, where there is one, the
//! file: "writing EXR out/x.exr: ...", "reading reference scenes/cornell/reference.exr: ...".

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// What the module was doing with a file when it failed; the first words of every file error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operation {
    WriteExr,
    ReadExr,
    ReadExrMetadata,
    /// [`read_reference`](super::read_reference): reading an EXR and fitting it to the render size.
    ReadReference,
    WritePng,
}

impl fmt::Display for Operation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Operation::WriteExr => "writing EXR",
            Operation::ReadExr => "reading EXR",
            Operation::ReadExrMetadata => "reading EXR metadata",
            Operation::ReadReference => "reading reference",
            Operation::WritePng => "writing PNG",
        })
    }
}

#[derive(Debug, Error)]
pub enum OutputError {
    /// The file system refused (missing directory, permissions, disk full, rename failed).
    #[error("{operation} {}: {source}", path.display())]
    Io {
        operation: Operation,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The exr crate could not encode or decode the file.
    #[error("{operation} {}: {source}", path.display())]
    Exr {
        operation: Operation,
        path: PathBuf,
        #[source]
        source: exr::error::Error,
    },

    /// The png crate could not encode the file.
    #[error("{operation} {}: {source}", path.display())]
    Png {
        operation: Operation,
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },

    /// The file or the data to be written is well-formed but not acceptable: non-finite pixels,
    /// missing R,G,B channels, a bad layer or metadata name, a size that cannot be downsampled.
    #[error("{operation} {}: {message}", path.display())]
    Invalid {
        operation: Operation,
        path: PathBuf,
        message: String,
    },

    /// An image operation without a file (downsampling, comparing, constructing) got bad input.
    /// `operation` reads like "box-downsampling by 3" or "comparing image with reference".
    #[error("{operation}: {message}")]
    Image { operation: String, message: String },
}

impl OutputError {
    /// Attaches a file to an [`OutputError::Image`] error (used when a file-less step such as
    /// downsampling fails while handling a file); other variants already name theirs.
    pub(crate) fn in_file(self, operation: Operation, path: PathBuf) -> OutputError {
        match self {
            OutputError::Image {
                operation: step,
                message,
            } => OutputError::Invalid {
                operation,
                path,
                message: format!("{step}: {message}"),
            },
            other => other,
        }
    }
}
