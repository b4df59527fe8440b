#[derive(Debug)]
pub struct SceneError { pub file: std::path::PathBuf, pub element: String, pub message: String }
impl std::fmt::Display for SceneError { fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { write!(f, "{}: {}: {}", self.file.display(), self.element, self.message) } }
impl std::error::Error for SceneError {}
