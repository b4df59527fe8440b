use super::*;
pub(super) fn load(path: &Path, _camera_name: Option<&str>) -> Result<Scene, SceneError> { Err(SceneError { file: path.to_path_buf(), element: "scene".into(), message: "stub".into() }) }
