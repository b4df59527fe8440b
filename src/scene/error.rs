//! The error of scene import, [`SceneError`]: the file, the glTF element at fault (named as the
//! importer names every element) and what is wrong with it.

use std::fmt;
use std::path::{Path, PathBuf};

/// A scene file that cannot be imported: which file, which glTF element, and what is wrong.
/// Displays as `"{file}: {element}: {message}"`, e.g.
/// `scenes/x/scene.gltf: meshes[2] "floor" primitives[0] accessor 5 (POSITION): vertex 3 is NaN`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub file: PathBuf,
    /// The glTF element at fault, e.g. `buffers[0] uri "../x.bin"`, `materials[3]`, `camera`.
    pub element: String,
    pub message: String,
}

impl SceneError {
    pub fn new(file: &Path, element: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            element: element.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {}: {}",
            self.file.display(),
            self.element,
            self.message
        )
    }
}

impl std::error::Error for SceneError {}
