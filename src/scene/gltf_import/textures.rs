//! Textures: each glTF texture's image found (a bufferView, a file inside the scene's folder or a
//! `data:` URI; told PNG or JPEG by its signature in `images.rs`, so no mimeType is needed),
//! decoded once however many materials sample it, with its sampler's wrap modes.

use std::collections::HashMap;
use std::fs;
use std::path::Path;

use super::buffers::{decode_data_uri, relative_path};
use super::{images, named, Importer};
use crate::scene::{SceneError, Texture, Wrap};

/// Largest accepted texture side (texels); the atlas holds every texture at full resolution.
const MAX_TEXTURE_SIDE: u32 = 8192;

/// Textures decoded so far, by glTF texture index.
#[derive(Default)]
pub(super) struct TextureCache {
    pub textures: Vec<Texture>,
    by_gltf_index: HashMap<usize, usize>,
}

impl Importer<'_> {
    /// Decodes `texture`'s image (once per glTF texture) and returns its index in the cache.
    /// `slot` names the material and its texture slot in errors.
    pub(super) fn texture(
        &self,
        texture: &gltf::Texture,
        slot: &str,
        cache: &mut TextureCache,
    ) -> Result<usize, SceneError> {
        if let Some(&index) = cache.by_gltf_index.get(&texture.index()) {
            return Ok(index);
        }
        let image = texture.source();
        let element = format!(
            "{slot}: {} image {}",
            named("textures", texture.index(), texture.name()),
            named("images", image.index(), image.name())
        );
        let bytes = self.image_bytes(&image, &element)?;
        let (width, height, texels) =
            images::decode_image(&bytes, MAX_TEXTURE_SIDE).map_err(|m| self.err(&element, m))?;
        let sampler = texture.sampler();
        let wrap = |mode: gltf::texture::WrappingMode| match mode {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        cache.textures.push(Texture {
            name: named("textures", texture.index(), texture.name()),
            width,
            height,
            texels,
            wrap_s: wrap(sampler.wrap_s()),
            wrap_t: wrap(sampler.wrap_t()),
        });
        let index = cache.textures.len() - 1;
        cache.by_gltf_index.insert(texture.index(), index);
        Ok(index)
    }

    /// The encoded bytes of `image` (named `element`): its bufferView's, or its URI's.
    fn image_bytes(&self, image: &gltf::Image, element: &str) -> Result<Vec<u8>, SceneError> {
        // Read from the JSON: the gltf crate's `Image::source` unwraps a missing uri, and a
        // missing mimeType next to a bufferView. The format is told by its signature, so a
        // mimeType is not needed.
        let image_json = self.document.as_json().images.get(image.index());
        let view_index = image_json.and_then(|j| j.buffer_view).map(|v| v.value());
        let uri = image_json.and_then(|j| j.uri.as_deref());
        Ok(match (view_index, uri) {
            (Some(view_index), _) => {
                let view = self.document.views().nth(view_index).ok_or_else(|| {
                    self.err(element, format!("bufferView {view_index} does not exist"))
                })?;
                let buffer = self.buffers.get(view.buffer().index());
                let end = view.offset().checked_add(view.length());
                match (buffer, end) {
                    (Some(buffer), Some(end)) if end <= buffer.len() => {
                        buffer[view.offset()..end].to_vec()
                    }
                    _ => {
                        return Err(self.err(
                            element,
                            format!(
                                "bufferView {} (bytes {}..{}) exceeds its buffer",
                                view.index(),
                                view.offset(),
                                end.map_or("overflow".into(), |e| e.to_string())
                            ),
                        ))
                    }
                }
            }
            (None, Some(uri)) => {
                if let Some(data_uri) = uri.strip_prefix("data:") {
                    decode_data_uri(data_uri).map_err(|m| self.err(element, m))?
                } else {
                    let relative = relative_path(uri).map_err(|m| self.err(element, m))?;
                    let path = self.file.parent().unwrap_or(Path::new("")).join(relative);
                    let bytes = fs::read(&path).map_err(|e| {
                        self.err(element, format!("cannot read {}: {e}", path.display()))
                    })?;
                    self.content.add(&bytes);
                    bytes
                }
            }
            (None, None) => return Err(self.err(element, "has neither a uri nor a bufferView")),
        })
    }
}
