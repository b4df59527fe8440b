//! Scene import: glTF 2.0 in, a flattened world-space triangle soup out (DESIGN.md §5).
//!
//! `load` reads the file, checks every element it uses, and returns a [`Scene`] whose triangles,
//! materials, lights and camera are all in world space (metres, +Y up). The BVH over the triangles
//! is built separately by [`bvh::build`], in the layout the shaders traverse.

pub mod bvh;
mod error;
mod gltf_import;

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec2, Vec3};

pub use error::SceneError;

/// How a surface scatters light (DESIGN.md §5). The exact special cases keep their own kinds;
/// every other metallic/roughness value is the glTF reference BRDF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaterialKind {
    /// `metallic 0, roughness 1` without a metallic-roughness texture: Lambert with albedo
    /// `base_color`.
    Lambert,
    /// `metallic 1, roughness 0` without a metallic-roughness texture: perfect mirror with
    /// constant reflectance `base_color`.
    Mirror,
    /// `KHR_materials_transmission` factor 1, roughness 0: smooth dielectric with index of
    /// refraction `ior`.
    Dielectric { ior: f32 },
    /// glTF 2.0 Appendix B: GGX (alpha = roughness²), height-correlated Smith, Schlick Fresnel,
    /// metal/dielectric mix by `metallic`. The texture, when present, scales both factors.
    MetallicRoughness { metallic: f32, roughness: f32 },
    /// `KHR_materials_transmission` factor 1 with roughness > 0: GGX rough dielectric
    /// (Walter et al. 2007).
    RoughDielectric { ior: f32, roughness: f32 },
}

/// Wrap mode of a glTF sampler axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// A decoded glTF texture: its image as RGBA8 texels (row by row from the top) and its sampler's
/// wrap modes. Filtering is always bilinear.
#[derive(Clone, Debug)]
pub struct Texture {
    /// glTF `textures[i] "name"` (for messages).
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// `width * height` texels, R in the low byte, as the image stores them (sRGB or linear
    /// depending on how a material uses the texture).
    pub texels: Vec<[u8; 4]>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

/// Indices into [`Scene::textures`] of the textures a material samples with TEXCOORD_0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialTextures {
    /// sRGB; multiplies `base_color`.
    pub base_color: Option<usize>,
    /// Linear; G multiplies roughness, B multiplies metallic.
    pub metallic_roughness: Option<usize>,
    /// sRGB; multiplies `emission` (as seen by camera paths; lights use the factor).
    pub emissive: Option<usize>,
}

impl MaterialTextures {
    pub fn any(&self) -> bool {
        self.base_color.is_some() || self.metallic_roughness.is_some() || self.emissive.is_some()
    }
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub kind: MaterialKind,
    /// Linear RGB albedo / reflectance / transmission tint.
    pub base_color: Vec3,
    /// Emitted radiance in cd/m² per channel: `emissiveFactor * KHR_materials_emissive_strength`.
    pub emission: Vec3,
    pub textures: MaterialTextures,
}

impl Material {
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// One world-space triangle. Emission leaves along the counter-clockwise normal
/// `(p1 - p0) x (p2 - p0)` only.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    pub positions: [Vec3; 3],
    /// Per-vertex shading normals (world space, unit length) when the mesh has NORMAL.
    pub normals: Option<[Vec3; 3]>,
    /// TEXCOORD_0 of the corners when the mesh has it.
    pub texcoords: Option<[Vec2; 3]>,
    pub material: u32,
}

impl Triangle {
    pub fn area(&self) -> f32 {
        let [p0, p1, p2] = self.positions;
        0.5 * (p1 - p0).cross(p2 - p0).length()
    }
}

/// KHR_lights_punctual point light.
#[derive(Clone, Debug)]
pub struct PointLight {
    pub name: String,
    pub position: Vec3,
    /// `color * intensity`, candela per channel (no 683 lm/W factor anywhere).
    pub intensity: Vec3,
}

/// glTF perspective camera placed by its node; looks down its local -Z with +Y up.
#[derive(Clone, Debug)]
pub struct Camera {
    pub name: String,
    /// Rigid transform (rotation + translation, scale removed) from camera space to world space.
    pub world_from_camera: Mat4,
    /// Vertical field of view in radians.
    pub yfov: f32,
    pub aspect_ratio: Option<f32>,
}

/// Counts gathered while importing, shown by `sppm info`.
#[derive(Clone, Debug, Default)]
pub struct ImportStats {
    /// Zero-area or non-finite-area triangles dropped at load.
    pub degenerate_triangles_skipped: usize,
    /// Materials using what the renderer does not model, rendered with the nearest supported
    /// material: partial transmission (0 < factor < 1, rendered opaque), metallic or textured
    /// transmission, textures on other TEXCOORD sets than 0 (TEXCOORD_0 is used).
    pub approximated_materials: usize,
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub source: PathBuf,
    pub triangles: Vec<Triangle>,
    pub materials: Vec<Material>,
    /// Every texture a material samples, decoded.
    pub textures: Vec<Texture>,
    pub point_lights: Vec<PointLight>,
    pub camera: Camera,
    /// `extras: {"width": W, "height": H}` of the scene, if present.
    pub image_size: Option<(u32, u32)>,
    /// World-space bounds of all triangles and point lights.
    pub bounds_min: Vec3,
    pub bounds_max: Vec3,
    pub stats: ImportStats,
}

impl Scene {
    /// Reads a `.gltf` or `.glb` file; `camera_name` picks a camera by name instead of the first one
    /// in the default scene.
    pub fn load(path: &Path, camera_name: Option<&str>) -> Result<Scene, SceneError> {
        gltf_import::load(path, camera_name)
    }

    /// Image size: the command line, else the scene's extras, else 512 x 512 scaled to the camera
    /// aspect ratio (the longer side is 512).
    pub fn image_size(&self, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
        let aspect = self
            .camera
            .aspect_ratio
            .filter(|a| a.is_finite() && *a > 0.0);
        match (width, height, self.image_size) {
            (Some(w), Some(h), _) => (w, h),
            (Some(w), None, _) => (
                w,
                ((w as f32 / aspect.unwrap_or(1.0)).round() as u32).max(1),
            ),
            (None, Some(h), _) => (
                ((h as f32 * aspect.unwrap_or(1.0)).round() as u32).max(1),
                h,
            ),
            (None, None, Some(size)) => size,
            (None, None, None) => match aspect {
                Some(a) if a >= 1.0 => (512, ((512.0 / a).round() as u32).max(1)),
                Some(a) => (((512.0 * a).round() as u32).max(1), 512),
                None => (512, 512),
            },
        }
    }

    pub fn emissive_triangle_count(&self) -> usize {
        self.triangles
            .iter()
            .filter(|t| self.materials[t.material as usize].is_emissive())
            .count()
    }

    /// Diagonal of the scene bounds: the length every relative epsilon is scaled by.
    pub fn extent(&self) -> f32 {
        (self.bounds_max - self.bounds_min).length()
    }
}
