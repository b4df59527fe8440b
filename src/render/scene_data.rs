//! The scene flattened for the shaders, before upload (`SceneData`, DESIGN.md §3).
//! `SceneData::build` runs one step per kind of data, in this order: the BVH and the triangles in
//! its order (with the BVH image), the materials and the texture atlas (`materials`), the lights
//! with their selection CDFs and photon-flux bound (`lights`; the sky and its map's sampling
//! tables in `environment`), and the per-triangle attributes: texture coordinates, shading
//! normals, tangents and vertex colours (`triangle_attributes`, packed by `normal_packing`). An
//! emissive texture's light is its mean over the triangle (`texture_means`).

mod environment;
mod lights;
mod materials;
mod normal_packing;
mod texture_means;
mod triangle_attributes;

use glam::Vec3;

use crate::interface::*;
use crate::scene::{bvh, Scene};

use super::{RenderError, SceneDataError};
use lights::Lights;
use materials::TextureAtlas;

pub use lights::flux_to_fixed_scale;
pub use texture_means::bilinear_srgb;

/// Scene data flattened for the shaders, before upload.
pub struct SceneData {
    pub triangles: Vec<GpuTriangle>,
    pub nodes: Vec<BvhNode>,
    /// The BVH image, row by row (`BVH_TEXELS_ROW_SHIFT`): `triangles` then `nodes` as texels,
    /// zero-padded to whole rows.
    pub bvh_texels: Vec<[f32; 4]>,
    pub materials: Vec<GpuMaterial>,
    /// TEXCOORD_0 per triangle in BVH order, then TEXCOORD_1 per triangle where a material
    /// reads it; empty when no used material has a texture.
    pub triangle_uvs: Vec<GpuTriangleUv>,
    /// COLOR_0 per triangle in BVH order (white where a mesh has none); empty when no mesh has it.
    pub triangle_colors: Vec<GpuTriangleColors>,
    /// Shading normals per triangle in BVH order (the geometric normal where a triangle has no
    /// NORMAL); empty when the render does not interpolate them (`SceneData::build`).
    pub triangle_normals: Vec<GpuTriangleNormals>,
    /// Tangents per triangle in BVH order (zero where the material has no normal map); empty
    /// when no used material has one.
    pub triangle_tangents: Vec<GpuTriangleTangents>,
    /// Every texture's RGBA8 texels one after the other (R in the low byte); empty without
    /// textures.
    pub atlas_texels: Vec<u32>,
    pub lights: Vec<GpuLight>,
    /// Largest per-channel flux a photon can carry (`Le pi A / p_select`, `I 4 pi / p_select`, ...,
    /// times GLOSSY_FLUX_HEADROOM in scenes with glTF-BRDF materials); Russian roulette on max
    /// albedo never raises it.
    pub max_photon_flux: f32,
    pub total_power: f32,
    pub bvh_depth: u32,
    /// Wall time of the BVH build (`sppm info` prints it).
    pub bvh_build: std::time::Duration,
    /// The sphere around the scene bounds (sun and sky photons start on its disc).
    pub scene_sphere_centre: Vec3,
    pub scene_sphere_radius: f32,
    /// The constant environment's radiance (0 without one).
    pub environment_radiance: [f32; 3],
    /// The environment's index in `lights`.
    pub environment_light: u32,
    /// Width and height of the environment map (0 without one).
    pub environment_map_size: [u32; 2],
    /// `BINDING_ENVIRONMENT_TEXELS` and `BINDING_ENVIRONMENT_CDF` (empty without a map).
    pub environment_texels: Vec<[f32; 4]>,
    pub environment_cdf: Vec<f32>,
}

/// The channel mean of a radiance, intensity or illuminance.
fn mean(v: Vec3) -> f32 {
    (v.x + v.y + v.z) / 3.0
}

impl SceneData {
    /// The scene's data, with shading normals when it has some ([`Scene::has_shading_normals`]).
    pub fn new(scene: &Scene) -> Result<SceneData, RenderError> {
        SceneData::build(scene, scene.has_shading_normals())
    }

    /// The scene's data; `shading_normals`: fill `triangle_normals` (what
    /// `RenderPlan::shading_normals_compiled_in` says, so a moving scene keeps its buffer at
    /// every instant and `--all-features` has one to read) and leave the fixed-point headroom
    /// that the shading-normal ratios need.
    pub fn build(scene: &Scene, shading_normals: bool) -> Result<SceneData, RenderError> {
        let (bvh, bvh_build) = checked_bvh(scene)?;
        let order = &bvh.triangle_order;
        let atlas = TextureAtlas::new(scene);
        let materials = materials::gpu_materials(scene, &atlas);

        // Lights in index order: the emissive triangles in BVH order, the point, spot and
        // directional lights, then the environment (lights.rs).
        let (sphere_center, sphere_radius) = scene.bounding_sphere();
        let mut lights = Lights::default();
        let triangles = triangles_and_area_lights(scene, order, atlas.textured, &mut lights);
        lights.push_punctual(scene, sphere_radius);
        let sky = environment::Sky::new(scene, sphere_radius, &mut lights);
        let selected = lights.select(scene, shading_normals)?;

        let triangle_uvs = triangle_attributes::texture_coordinates(scene, order, atlas.textured);
        let triangle_normals = triangle_attributes::shading_normals(scene, order, shading_normals);
        let normal_maps = atlas.textured && scene.has_normal_maps();
        let triangle_tangents = triangle_attributes::tangents(scene, order, normal_maps);
        let triangle_colors = triangle_attributes::colors(scene, order);
        let bvh_texels = bvh_image_texels(&triangles, &bvh.nodes);
        let mut data = SceneData {
            triangles,
            nodes: bvh.nodes,
            bvh_texels,
            materials,
            triangle_uvs,
            triangle_colors,
            triangle_normals,
            triangle_tangents,
            atlas_texels: atlas.texels,
            lights: selected.lights,
            max_photon_flux: selected.max_photon_flux,
            total_power: selected.total_power,
            bvh_depth: bvh.max_depth,
            bvh_build,
            scene_sphere_centre: sphere_center,
            scene_sphere_radius: sphere_radius,
            environment_radiance: sky.radiance,
            environment_light: sky.light,
            environment_map_size: sky.map_size,
            environment_texels: sky.texels,
            environment_cdf: sky.cdf,
        };
        if scene.motion.is_some() {
            data.pad_bvh_image(scene)?;
        }
        Ok(data)
    }

    /// A scene with motion is re-posed every iteration, and the rebuilt tree's node count varies:
    /// its BVH image is sized once for the most nodes a binary tree over its triangles can have.
    /// `scene` names the file in errors.
    pub fn pad_bvh_image(&mut self, scene: &Scene) -> Result<(), RenderError> {
        let capacity = bvh_texel_capacity(self.triangles.len());
        if self.bvh_texels.len() > capacity {
            return Err(scene_error(
                scene,
                SceneDataError::BvhTooLarge {
                    nodes: self.nodes.len(),
                    triangles: self.triangles.len(),
                },
            ));
        }
        self.bvh_texels.resize(capacity, [0.0; 4]);
        Ok(())
    }
}

/// `problem` of `scene`'s file.
pub(super) fn scene_error(scene: &Scene, problem: SceneDataError) -> RenderError {
    RenderError::Scene {
        file: scene.source.display().to_string(),
        shutter_time: None,
        problem,
    }
}

/// The scene's BVH and the wall time of its build; an error when the tree is deeper than the
/// shaders' traversal stack.
fn checked_bvh(scene: &Scene) -> Result<(bvh::Bvh, std::time::Duration), RenderError> {
    let bvh_start = std::time::Instant::now();
    let bvh = bvh::build(&scene.triangles);
    let bvh_build = bvh_start.elapsed();
    // The traversal pushes only below nodes of two inner children, so `max_depth - 1`
    // entries suffice (bvh.rs).
    if bvh.max_depth.saturating_sub(1) > BVH_STACK_SIZE {
        return Err(scene_error(
            scene,
            SceneDataError::BvhTooDeep {
                depth: bvh.max_depth,
                stack: bvh.max_depth - 1,
            },
        ));
    }
    Ok((bvh, bvh_build))
}

/// The triangles in BVH order (`order`) as the shaders read them. Each emissive one also becomes
/// an area light in `lights`, which its `GpuTriangle` names by index + 1 (0: not a light);
/// `textured`: whether textures are in the atlas (then an emissive texture sets the light's
/// emission, `texture_means`).
fn triangles_and_area_lights(
    scene: &Scene,
    order: &[u32],
    textured: bool,
    lights: &mut Lights,
) -> Vec<GpuTriangle> {
    let mut triangles = Vec::with_capacity(order.len());
    for &index in order {
        let t = &scene.triangles[index as usize];
        let [p0, p1, p2] = t.positions;
        let (e1, e2) = (p1 - p0, p2 - p0);
        let material = &scene.materials[t.material as usize];
        let mut light_ref = 0u32;
        if material.is_emissive() {
            let le = texture_means::triangle_emission(scene, t, material, textured);
            light_ref = lights.push_triangle(t, le) + 1;
        }
        triangles.push(GpuTriangle {
            p0: p0.to_array(),
            material: t.material,
            e1: e1.to_array(),
            light_ref,
            e2: e2.to_array(),
            pad0: 0,
        });
    }
    triangles
}

/// Texels of the BVH image for `triangles` triangles and the most inner nodes a binary tree with
/// at most that many leaves has (`triangles - 1`, and one node for a single leaf), in whole rows.
pub fn bvh_texel_capacity(triangles: usize) -> usize {
    let nodes = triangles.saturating_sub(1).max(1);
    let texels = triangles * BVH_TRIANGLE_TEXELS as usize + nodes * BVH_NODE_TEXELS as usize;
    let width = BVH_TEXELS_WIDTH as usize;
    texels.div_ceil(width).max(1) * width
}
