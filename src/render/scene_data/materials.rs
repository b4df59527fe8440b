//! Materials as the shaders read them (`GpuMaterial`: kind, factors, texture slots,
//! KHR_texture_transform rows, alpha) and the texture atlas the slots point into.

use crate::interface::*;
use crate::scene::{AlphaMode, Material, MaterialKind, Scene, Texture, TextureCoordinates, Wrap};

/// Every texture's texels one after the other, when some triangle's material samples one.
pub(super) struct TextureAtlas {
    /// Whether a triangle's material samples a texture: only then are the textures here.
    pub textured: bool,
    /// `SceneData::atlas_texels`.
    pub texels: Vec<u32>,
    /// Where each texture of the scene starts in `texels` (empty when not `textured`).
    first_texels: Vec<u32>,
}

impl TextureAtlas {
    pub fn new(scene: &Scene) -> TextureAtlas {
        // Textures go into the atlas only when a triangle's material samples one.
        let textured = scene.triangles.iter().any(|t| {
            scene
                .materials
                .get(t.material as usize)
                .is_some_and(|m| m.textures.any())
        });
        let mut texels = Vec::new();
        let mut first_texels = Vec::with_capacity(scene.textures.len());
        if textured {
            for texture in &scene.textures {
                first_texels.push(texels.len() as u32);
                texels.extend(texture.texels.iter().map(|t| u32::from_le_bytes(*t)));
            }
        }
        TextureAtlas {
            textured,
            texels,
            first_texels,
        }
    }

    /// The `GpuMaterial` slot of the scene's texture `index` (zero without one or without the
    /// atlas), decoded as sRGB when `srgb`, read with `uv`'s TEXCOORD set.
    fn slot(
        &self,
        scene: &Scene,
        index: Option<usize>,
        srgb: bool,
        uv: TextureCoordinates,
    ) -> TextureSlot {
        match (index, self.textured) {
            (Some(i), true) => match (scene.textures.get(i), self.first_texels.get(i)) {
                (Some(t), Some(&first)) => texture_slot(t, first, srgb, uv.set),
                _ => TextureSlot::default(),
            },
            _ => TextureSlot::default(),
        }
    }
}

/// The scene's materials in index order, their texture slots in `atlas`.
pub(super) fn gpu_materials(scene: &Scene, atlas: &TextureAtlas) -> Vec<GpuMaterial> {
    scene
        .materials
        .iter()
        .map(|m| gpu_material(m, |index, srgb, uv| atlas.slot(scene, index, srgb, uv)))
        .collect()
}

/// Material `m` as `GpuMaterial`; `slot(texture, srgb, coordinates)`: a texture's slot.
fn gpu_material(
    m: &Material,
    slot: impl Fn(Option<usize>, bool, TextureCoordinates) -> TextureSlot,
) -> GpuMaterial {
    let (kind, ior, roughness, metallic) = match m.kind {
        MaterialKind::Lambert => (MATERIAL_LAMBERT, 1.0, 1.0, 0.0),
        MaterialKind::Mirror => (MATERIAL_MIRROR, 1.0, 0.0, 1.0),
        MaterialKind::Dielectric { ior } => (MATERIAL_DIELECTRIC, ior, 0.0, 0.0),
        MaterialKind::MetallicRoughness {
            metallic,
            roughness,
        } => (MATERIAL_METALLIC_ROUGHNESS, 1.5, roughness, metallic),
        MaterialKind::RoughDielectric { ior, roughness } => {
            (MATERIAL_ROUGH_DIELECTRIC, ior, roughness, 0.0)
        }
    };
    let textures = &m.textures;
    let coordinates = &m.texture_coordinates;
    GpuMaterial {
        base_color: m.base_color.to_array(),
        kind,
        emission: m.emission.to_array(),
        ior,
        roughness,
        metallic,
        base_color_texture: slot(textures.base_color, true, coordinates.base_color),
        metallic_roughness_texture: slot(
            textures.metallic_roughness,
            false,
            coordinates.metallic_roughness,
        ),
        emissive_texture: slot(textures.emissive, true, coordinates.emissive),
        // The normal map reads TEXCOORD_0 untransformed (its texCoord and
        // KHR_texture_transform are approximated, `sppm info` says so).
        normal_texture: slot(textures.normal, false, TextureCoordinates::default()),
        absorption: m.absorption.to_array(),
        normal_scale: m.normal_scale,
        ..texture_coordinates_and_alpha(m)
    }
}

/// The KHR_texture_transform rows, TEXCOORD sets and alpha of `m` (the rest zero), as
/// `GpuMaterial` holds them; an emissive material is opaque (`AlphaMode`).
fn texture_coordinates_and_alpha(m: &Material) -> GpuMaterial {
    let rows = |c: TextureCoordinates| {
        let [[a, b, c0], [d, e, f]] = c.transform;
        ([a, b, c0, 0.0], [d, e, f, 0.0])
    };
    let coordinates = &m.texture_coordinates;
    let (base_color_uv_u, base_color_uv_v) = rows(coordinates.base_color);
    let (metallic_roughness_uv_u, metallic_roughness_uv_v) = rows(coordinates.metallic_roughness);
    let (emissive_uv_u, emissive_uv_v) = rows(coordinates.emissive);
    let (mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (ALPHA_MODE_OPAQUE, 0.0),
        AlphaMode::Mask { cutoff } => (ALPHA_MODE_MASK, cutoff),
        AlphaMode::Blend => (ALPHA_MODE_BLEND, 0.0),
    };
    GpuMaterial {
        alpha_factor: m.alpha,
        alpha_cutoff: cutoff,
        alpha_mode: mode,
        base_color_uv_u,
        base_color_uv_v,
        metallic_roughness_uv_u,
        metallic_roughness_uv_v,
        emissive_uv_u,
        emissive_uv_v,
        ..GpuMaterial::default()
    }
}

/// A texture's `GpuMaterial` slot; `set`: the TEXCOORD set it reads (`TEXTURE_SET1_BIT`).
fn texture_slot(texture: &Texture, first_texel: u32, srgb: bool, set: u32) -> TextureSlot {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => TEXTURE_WRAP_REPEAT,
        Wrap::ClampToEdge => TEXTURE_WRAP_CLAMP,
        Wrap::MirroredRepeat => TEXTURE_WRAP_MIRROR,
    };
    let bits = wrap(texture.wrap_s)
        | wrap(texture.wrap_t) << 8
        | if srgb { TEXTURE_SRGB_BIT } else { 0 }
        | if set == 1 { TEXTURE_SET1_BIT } else { 0 };
    TextureSlot {
        first_texel,
        width: texture.width,
        height: texture.height,
        wrap_srgb: bits,
    }
}
