//! The scene file itself: JSON or GLB parsed, its required extensions checked against those the
//! renderer implements, and the gltf crate's validation run, after the references that
//! validation leaves unchecked (and its accessors would unwrap) have been checked here.

use std::path::Path;

use gltf::json;
use gltf::{Document, Gltf};

use super::named;
use crate::scene::SceneError;

/// Extensions whose meaning the renderer implements (DESIGN.md §5); a file may require only these.
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_volume",
];

/// Parses JSON or GLB, rejects unsupported required extensions, then runs the gltf crate's
/// validation (indices in range, required properties present).
pub(super) fn parse(file: &Path, bytes: &[u8]) -> Result<(Document, Option<Vec<u8>>), SceneError> {
    let err = |element: &str, message: String| SceneError::new(file, element, message);
    // The gltf crate subtracts the header size from the GLB length unchecked.
    let glb_length = bytes
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .and_then(|b| <[u8; 4]>::try_from(b).ok())
        .map(u32::from_le_bytes);
    if let Some(length) = glb_length {
        if length < 12 {
            return Err(err(
                "GLB",
                format!("header length {length} is below 12 bytes"),
            ));
        }
    }
    let gltf = Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) => err("JSON", format!("not valid glTF JSON: {e}")),
        gltf::Error::Binary(e) => err("GLB", format!("not a valid binary glTF file: {e}")),
        e => err("file", format!("cannot parse: {e}")),
    })?;
    let Gltf { document, blob } = gltf;
    let mut root = document.into_json();
    if !root.asset.version.starts_with("2.") {
        return Err(err(
            "asset.version",
            format!("glTF {} is not supported (only 2.x)", root.asset.version),
        ));
    }

    for (i, extension) in root.extensions_required.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&extension.as_str()) {
            return Err(err(
                &format!("extensionsRequired[{i}]"),
                format!(
                    "required extension {extension} is not supported (supported: {})",
                    SUPPORTED_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    check_unvalidated_references(file, &root)?;
    // The gltf crate validates required extensions against its own features, and has none for
    // KHR_mesh_quantization: checked above, implemented in accessors.rs.
    root.extensions_required
        .retain(|extension| extension != "KHR_mesh_quantization");

    let document = Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(problems) => {
            let mut problems = problems
                .iter()
                .map(|(path, e)| (path.as_str(), e.to_string()));
            let (element, first) = problems.next().unwrap_or(("file", "invalid glTF".into()));
            let rest: Vec<String> = problems.map(|(p, e)| format!("{p}: {e}")).collect();
            let message = if rest.is_empty() {
                first
            } else {
                format!("{first} (and {} more: {})", rest.len(), rest.join("; "))
            };
            err(element, message)
        }
        e => err("file", format!("invalid glTF: {e}")),
    })?;
    Ok((document, blob))
}

/// What the gltf crate's validation leaves unchecked and its accessors then unwrap: it indexes
/// `accessors` with the POSITION index unchecked, and never checks an animation channel's target
/// (`Channel::target().node()` and `.property()` panic on a bad node index or path). Checked here
/// first so a bad reference is an error, not a panic.
fn check_unvalidated_references(file: &Path, root: &json::Root) -> Result<(), SceneError> {
    for (animation_index, animation) in root.animations.iter().enumerate() {
        for (channel_index, channel) in animation.channels.iter().enumerate() {
            let element = format!(
                "{} channels[{channel_index}] target",
                named("animations", animation_index, animation.name.as_deref())
            );
            let node = channel.target.node.value();
            if node >= root.nodes.len() {
                return Err(SceneError::new(
                    file,
                    element,
                    format!(
                        "node {node} does not exist (the file has {})",
                        root.nodes.len()
                    ),
                ));
            }
            if channel.target.path == json::validation::Checked::Invalid {
                return Err(SceneError::new(
                    file,
                    element,
                    "path must be \"translation\", \"rotation\", \"scale\" or \"weights\"",
                ));
            }
        }
    }
    let accessor_count = root.accessors.len();
    for (mesh_index, mesh) in root.meshes.iter().enumerate() {
        for (prim_index, primitive) in mesh.primitives.iter().enumerate() {
            let attributes = primitive.attributes.iter().map(|(semantic, index)| {
                let semantic = match semantic {
                    json::validation::Checked::Valid(s) => s.to_string(),
                    json::validation::Checked::Invalid => "attribute".to_string(),
                };
                (semantic, index.value())
            });
            let indices = primitive
                .indices
                .map(|i| ("indices".to_string(), i.value()));
            for (what, index) in attributes.chain(indices) {
                if index >= accessor_count {
                    let element = format!(
                        "{} primitives[{prim_index}] {what}",
                        named("meshes", mesh_index, mesh.name.as_deref())
                    );
                    return Err(SceneError::new(
                        file,
                        element,
                        format!("accessor {index} does not exist (the file has {accessor_count})"),
                    ));
                }
            }
        }
    }
    Ok(())
}
