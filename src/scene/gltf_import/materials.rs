//! Materials: each glTF material's factors checked and turned into a [`MaterialKind`] (glass when
//! fully transmissive, else Lambert, mirror or metallic-roughness), with its textures, texture
//! coordinates, alpha and volume, and whether it uses something the renderer approximates
//! (counted in `ImportStats::approximated_materials`). Primitives without a material get the glTF
//! default one, added on first use.

use glam::Vec3;

use super::textures::TextureCache;
use super::{named, Importer};
use crate::scene::{ImportStats, Material, MaterialKind, MaterialTextures, SceneError};

/// The scene's materials in the file's order, then the default material once a primitive needs
/// it, with the textures they sample.
#[derive(Default)]
pub(super) struct Materials {
    pub list: Vec<Material>,
    pub textures: TextureCache,
    /// Index of the default material in `list`, once added.
    default: Option<u32>,
}

/// A material's factors, each checked to be finite and in its range.
struct Factors {
    base_color: Vec3,
    emission: Vec3,
    metallic: f32,
    roughness: f32,
    transmission: f32,
    ior: f32,
}

impl Importer<'_> {
    /// Every material of the file, in its order.
    pub(super) fn materials(&self, stats: &mut ImportStats) -> Result<Materials, SceneError> {
        let mut materials = Materials::default();
        for material in self.document.materials() {
            let (material, approximated) = self.material(&material, &mut materials.textures)?;
            stats.approximated_materials += approximated as usize;
            materials.list.push(material);
        }
        Ok(materials)
    }

    /// The index of `primitive`'s material; the glTF default material is added on first use.
    pub(super) fn primitive_material(
        &self,
        primitive: &gltf::Primitive,
        materials: &mut Materials,
        stats: &mut ImportStats,
    ) -> Result<u32, SceneError> {
        Ok(match (primitive.material().index(), materials.default) {
            (Some(index), _) => index as u32,
            (None, Some(index)) => index,
            (None, None) => {
                let (mut material, approximated) =
                    self.material(&primitive.material(), &mut materials.textures)?;
                material.name = "default".into();
                stats.approximated_materials += approximated as usize;
                materials.list.push(material);
                let index = materials.list.len() as u32 - 1;
                materials.default = Some(index);
                index
            }
        })
    }

    /// Returns the material and whether it uses something the renderer approximates.
    fn material(
        &self,
        material: &gltf::Material,
        textures: &mut TextureCache,
    ) -> Result<(Material, bool), SceneError> {
        let element = match material.index() {
            Some(index) => named("materials", index, material.name()),
            None => "default material".into(),
        };
        let factors = self.material_factors(material, &element)?;
        let material_textures = self.material_textures(material, &element, textures)?;
        let normal_scale = material.normal_texture().map_or(1.0, |t| t.scale());
        self.check_factor(&element, "normalTexture scale", normal_scale.is_finite())?;
        // The normal map is read on TEXCOORD_0 untransformed: another set is approximated.
        let mut approximated = material
            .normal_texture()
            .is_some_and(|t| t.tex_coord() != 0);
        let mr_textured = material_textures.metallic_roughness.is_some();
        let (kind, kind_approximated) = material_kind(material, &factors, mr_textured);
        approximated |= kind_approximated;
        let name = material
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| element.clone());
        let texture_coordinates = self.material_texture_coordinates(material, &element)?;
        let (alpha, alpha_mode, alpha_approximated) =
            self.alpha(material, &element, factors.emission.max_element() > 0.0)?;
        approximated |= alpha_approximated;
        let absorption = self.volume_absorption(material, &element, kind)?;
        let material = Material {
            name,
            kind,
            base_color: factors.base_color,
            emission: factors.emission,
            textures: material_textures,
            texture_coordinates,
            alpha,
            alpha_mode,
            normal_scale,
            absorption,
        };
        Ok((material, approximated))
    }

    /// An error naming `what` of the material `element` unless `ok`.
    fn check_factor(&self, element: &str, what: &str, ok: bool) -> Result<(), SceneError> {
        if ok {
            Ok(())
        } else {
            Err(self.err(element, format!("{what} is out of range or not finite")))
        }
    }

    /// The factors of `material` (named `element`), each checked.
    fn material_factors(
        &self,
        material: &gltf::Material,
        element: &str,
    ) -> Result<Factors, SceneError> {
        let pbr = material.pbr_metallic_roughness();
        let [r, g, b, _alpha] = pbr.base_color_factor();
        let base_color = Vec3::new(r, g, b);
        let emission =
            Vec3::from(material.emissive_factor()) * material.emissive_strength().unwrap_or(1.0);
        let metallic = pbr.metallic_factor();
        let roughness = pbr.roughness_factor();
        let transmission = material
            .transmission()
            .map_or(0.0, |t| t.transmission_factor());
        let ior = material.ior().unwrap_or(1.5);

        let check = |what: &str, ok: bool| self.check_factor(element, what, ok);
        // glTF limits baseColorFactor to [0, 1]; above 1 a surface would create energy (and
        // break the fixed-point headroom, which relies on flux never growing along a path).
        check(
            "baseColorFactor (must be within [0, 1])",
            base_color.is_finite()
                && base_color.min_element() >= 0.0
                && base_color.max_element() <= 1.0,
        )?;
        check(
            "emission",
            emission.is_finite() && emission.min_element() >= 0.0,
        )?;
        check("metallicFactor", (0.0..=1.0).contains(&metallic))?;
        check("roughnessFactor", (0.0..=1.0).contains(&roughness))?;
        check("transmissionFactor", (0.0..=1.0).contains(&transmission))?;
        check("ior (must be >= 1)", ior.is_finite() && ior >= 1.0)?;
        Ok(Factors {
            base_color,
            emission,
            metallic,
            roughness,
            transmission,
            ior,
        })
    }

    /// The textures of `material`'s four slots, decoded into `textures` (once per glTF texture).
    fn material_textures(
        &self,
        material: &gltf::Material,
        element: &str,
        textures: &mut TextureCache,
    ) -> Result<MaterialTextures, SceneError> {
        let pbr = material.pbr_metallic_roughness();
        let mut texture = |info: Option<(gltf::Texture, u32)>, slot: &str| match info {
            Some((texture, _)) => {
                let slot_element = format!("{element} {slot}");
                self.texture(&texture, &slot_element, textures).map(Some)
            }
            None => Ok(None),
        };
        Ok(MaterialTextures {
            base_color: texture(
                pbr.base_color_texture()
                    .map(|t| (t.texture(), t.tex_coord())),
                "baseColorTexture",
            )?,
            metallic_roughness: texture(
                pbr.metallic_roughness_texture()
                    .map(|t| (t.texture(), t.tex_coord())),
                "metallicRoughnessTexture",
            )?,
            emissive: texture(
                material
                    .emissive_texture()
                    .map(|t| (t.texture(), t.tex_coord())),
                "emissiveTexture",
            )?,
            normal: texture(
                material
                    .normal_texture()
                    .map(|t| (t.texture(), t.tex_coord())),
                "normalTexture",
            )?,
        })
    }
}

/// The kind a material is rendered as, and whether that approximates it: fully transmissive is
/// glass (metallic transmission and transmission textures are not modelled), partial transmission
/// is rendered opaque.
fn material_kind(
    material: &gltf::Material,
    factors: &Factors,
    mr_textured: bool,
) -> (MaterialKind, bool) {
    let Factors {
        metallic,
        roughness,
        transmission,
        ior,
        ..
    } = *factors;
    if transmission == 1.0 {
        // Metallic transmission and transmission textures are not modelled: glass it is.
        let approximated = metallic != 0.0
            || material
                .transmission()
                .is_some_and(|t| t.transmission_texture().is_some());
        let kind = if roughness == 0.0 {
            MaterialKind::Dielectric { ior }
        } else {
            MaterialKind::RoughDielectric { ior, roughness }
        };
        (kind, approximated)
    } else {
        // Partial transmission is rendered opaque.
        let approximated = transmission > 0.0;
        let kind = if !mr_textured && metallic == 0.0 && roughness == 1.0 {
            MaterialKind::Lambert
        } else if !mr_textured && metallic == 1.0 && roughness == 0.0 {
            MaterialKind::Mirror
        } else {
            MaterialKind::MetallicRoughness {
                metallic,
                roughness,
            }
        };
        (kind, approximated)
    }
}
