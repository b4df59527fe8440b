//! Texture coordinates, vertex colours and alpha: which TEXCOORD set and KHR_texture_transform
//! each textureInfo reads, a material's alphaMode (glTF 2.0 §3.9.4), and a primitive's
//! TEXCOORD_1 and COLOR_0 (§3.7.2.1). TEXCOORD_0 is read in `primitives.rs`.

use glam::{Vec2, Vec3, Vec4};
use gltf::mesh::Semantic;

use super::Importer;
use crate::scene::{CornerAttributes, Material, SceneError};

/// glTF 2.0 `material.alphaMode` (§3.9.4). Emissive materials are rendered `Opaque` whatever
/// they declare (an approximation counted in `ImportStats::approximated_materials`): light
/// sampling and photon emission cover the whole triangle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    #[default]
    Opaque,
    /// A cut-out: the surface is there where alpha >= `cutoff` (default 0.5).
    Mask { cutoff: f32 },
    /// Stochastic transparency: a ray meets the surface with probability alpha.
    Blend,
}

/// The TEXCOORD set a texture reads and its KHR_texture_transform, `T * R * S` as the two rows
/// of a 2x3 matrix: `uv' = (u_row . (u, v, 1), v_row . (u, v, 1))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureCoordinates {
    pub set: u32,
    pub transform: [[f32; 3]; 2],
}

/// TEXCOORD sets a texture may read: TEXCOORD_0 and TEXCOORD_1.
pub const TEXCOORD_SETS: u32 = 2;

impl Default for TextureCoordinates {
    fn default() -> Self {
        TextureCoordinates {
            set: 0,
            transform: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        }
    }
}

impl TextureCoordinates {
    /// KHR_texture_transform's matrix `T * R * S` for `offset`, `rotation` (radians) and `scale`.
    /// The rotation turns counter-clockwise in uv space, whose v axis points down: the matrix
    /// is [[cos, sin], [-sin, cos]], as the extension's example ("offset [0, 1], rotation pi/2,
    /// scale 0.5: the lower left quadrant, rotated clockwise") and its sample model
    /// TextureTransformTest require (the GLSL listing's transposed matrix is a known erratum,
    /// KhronosGroup/glTF#1563).
    pub fn from_transform(set: u32, offset: Vec2, rotation: f32, scale: Vec2) -> Self {
        let (sin, cos) = rotation.sin_cos();
        TextureCoordinates {
            set,
            transform: [
                [cos * scale.x, sin * scale.y, offset.x],
                [-sin * scale.x, cos * scale.y, offset.y],
            ],
        }
    }

    /// The coordinates the texture is looked up at for `uv` of its set.
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let uv1 = Vec3::new(uv.x, uv.y, 1.0);
        let [u_row, v_row] = self.transform;
        Vec2::new(Vec3::from(u_row).dot(uv1), Vec3::from(v_row).dot(uv1))
    }
}

/// The TEXCOORD sets a primitive must provide for its material.
#[derive(Clone, Debug, Default)]
pub(super) struct TexcoordUse {
    /// Some texture reads TEXCOORD_0.
    pub set0: bool,
    /// The first texture that reads TEXCOORD_1 (material and slot, for the error when the
    /// primitive lacks it).
    pub set1: Option<String>,
}

impl TexcoordUse {
    pub fn of(material: &Material) -> TexcoordUse {
        let t = &material.textures;
        let c = &material.texture_coordinates;
        let slots = [
            (t.base_color.is_some(), c.base_color.set, "baseColorTexture"),
            (
                t.metallic_roughness.is_some(),
                c.metallic_roughness.set,
                "metallicRoughnessTexture",
            ),
            (t.emissive.is_some(), c.emissive.set, "emissiveTexture"),
            // The normal map reads TEXCOORD_0 whatever its texCoord (approximated on import).
            (t.normal.is_some(), 0, "normalTexture"),
        ];
        TexcoordUse {
            set0: slots.iter().any(|&(used, set, _)| used && set == 0),
            set1: slots
                .iter()
                .find(|&&(used, set, _)| used && set == 1)
                .map(|(_, _, slot)| format!("material {:?} {slot}", material.name)),
        }
    }
}

/// TEXCOORD_1 and COLOR_0 of a primitive's vertices.
#[derive(Default)]
pub(super) struct VertexAttributes {
    texcoords1: Option<Vec<Vec2>>,
    colors: Option<Vec<Vec4>>,
}

impl VertexAttributes {
    /// The attributes of the corners `order` (vertex indices; out of range reads as zero).
    pub fn corners(&self, order: [usize; 3]) -> CornerAttributes {
        CornerAttributes {
            texcoords1: self
                .texcoords1
                .as_ref()
                .map(|uvs| order.map(|k| uvs.get(k).copied().unwrap_or(Vec2::ZERO))),
            colors: self
                .colors
                .as_ref()
                .map(|c| order.map(|k| c.get(k).copied().unwrap_or(Vec4::ONE))),
        }
    }
}

impl Importer<'_> {
    /// The TEXCOORD set and transform of the textureInfo `info` in `slot` ("materials[i]
    /// baseColorTexture"); a set past TEXCOORD_1 or a non-finite transform is an error.
    fn texture_coordinates(
        &self,
        info: Option<gltf::texture::Info>,
        slot: &str,
    ) -> Result<TextureCoordinates, SceneError> {
        let Some(info) = info else {
            return Ok(TextureCoordinates::default());
        };
        let transform = info.texture_transform();
        // KHR_texture_transform's texCoord overrides the textureInfo's.
        let set = transform
            .as_ref()
            .and_then(|t| t.tex_coord())
            .unwrap_or(info.tex_coord());
        if set >= TEXCOORD_SETS {
            return Err(self.err(
                slot,
                format!("texCoord {set} is not supported (only TEXCOORD_0 and TEXCOORD_1)"),
            ));
        }
        let Some(transform) = transform else {
            return Ok(TextureCoordinates {
                set,
                ..TextureCoordinates::default()
            });
        };
        let (offset, scale) = (
            Vec2::from(transform.offset()),
            Vec2::from(transform.scale()),
        );
        let rotation = transform.rotation();
        if !(offset.is_finite() && scale.is_finite() && rotation.is_finite()) {
            return Err(self.err(
                format!("{slot} KHR_texture_transform"),
                format!("offset {offset}, rotation {rotation} or scale {scale} is not finite"),
            ));
        }
        Ok(TextureCoordinates::from_transform(
            set, offset, rotation, scale,
        ))
    }

    /// The set and transform of each texture `material` (named `element`) samples.
    pub(super) fn material_texture_coordinates(
        &self,
        material: &gltf::Material,
        element: &str,
    ) -> Result<crate::scene::MaterialTextureCoordinates, SceneError> {
        let pbr = material.pbr_metallic_roughness();
        let slot = |name: &str| format!("{element} {name}");
        Ok(crate::scene::MaterialTextureCoordinates {
            base_color: self
                .texture_coordinates(pbr.base_color_texture(), &slot("baseColorTexture"))?,
            metallic_roughness: self.texture_coordinates(
                pbr.metallic_roughness_texture(),
                &slot("metallicRoughnessTexture"),
            )?,
            emissive: self
                .texture_coordinates(material.emissive_texture(), &slot("emissiveTexture"))?,
        })
    }

    /// baseColorFactor's alpha and the alpha mode of `material` (named `element`), and whether
    /// the mode was approximated: an emissive material is rendered opaque (`AlphaMode`).
    pub(super) fn alpha(
        &self,
        material: &gltf::Material,
        element: &str,
        emissive: bool,
    ) -> Result<(f32, AlphaMode, bool), SceneError> {
        let alpha = material.pbr_metallic_roughness().base_color_factor()[3];
        if !(0.0..=1.0).contains(&alpha) {
            return Err(self.err(
                element,
                format!("baseColorFactor alpha {alpha} is not within [0, 1]"),
            ));
        }
        let mode = match material.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            gltf::material::AlphaMode::Mask => {
                let cutoff = material.alpha_cutoff().unwrap_or(0.5);
                if !(cutoff.is_finite() && cutoff >= 0.0) {
                    return Err(self.err(
                        element,
                        format!("alphaCutoff {cutoff} is not a finite number >= 0"),
                    ));
                }
                AlphaMode::Mask { cutoff }
            }
        };
        match (emissive, mode) {
            (true, AlphaMode::Mask { .. } | AlphaMode::Blend) => {
                Ok((alpha, AlphaMode::Opaque, true))
            }
            _ => Ok((alpha, mode, false)),
        }
    }

    /// TEXCOORD_1 (read where `uses` says a texture needs it, which is then an error to lack)
    /// and COLOR_0 of a primitive with `vertex_count` vertices, named `element`.
    pub(super) fn vertex_attributes(
        &self,
        primitive: &gltf::Primitive,
        vertex_count: usize,
        uses: &TexcoordUse,
        element: &str,
    ) -> Result<VertexAttributes, SceneError> {
        let accessor_element = |accessor: &gltf::Accessor, what: &str| {
            format!("{element} accessor {} ({what})", accessor.index())
        };
        let texcoords1 = match (primitive.get(&Semantic::TexCoords(1)), &uses.set1) {
            (Some(accessor), Some(_)) => {
                let uv_element = accessor_element(&accessor, "TEXCOORD_1");
                let uvs = self.read_texcoords(&accessor, &uv_element, 1, vertex_count)?;
                if let Some(i) = uvs.iter().position(|uv| !uv.is_finite()) {
                    return Err(self.err(uv_element, format!("coordinate {i} is not finite")));
                }
                Some(uvs)
            }
            (None, Some(texture)) => {
                return Err(self.err(
                    element,
                    format!("{texture} reads TEXCOORD_1, which this primitive does not have"),
                ))
            }
            _ => None,
        };
        let colors = match primitive.get(&Semantic::Colors(0)) {
            Some(accessor) => {
                let color_element = accessor_element(&accessor, "COLOR_0");
                let colors = self.read_colors(&accessor, &color_element, vertex_count)?;
                // §3.7.2.1: linear multipliers; above 1 a surface would create energy.
                let bad =
                    |c: &Vec4| !(c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0);
                if let Some(i) = colors.iter().position(bad) {
                    return Err(self.err(
                        color_element,
                        format!("colour {i} ({}) is not within [0, 1]", colors[i]),
                    ));
                }
                Some(colors)
            }
            None => None,
        };
        Ok(VertexAttributes { texcoords1, colors })
    }
}
