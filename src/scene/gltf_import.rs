//! glTF 2.0 import into a flattened world-space [`Scene`] (DESIGN.md §5).
//!
//! This module owns the order of the import and its scene-wide checks: [`load`] reads the file
//! and its buffers, and `Importer::import` takes the default scene (else the first) through its
//! steps (materials, environment, every placed node's meshes and lights, camera, motion), then
//! checks that the scene has triangles, some light and a finite extent. The steps live in
//! submodules, one topic each:
//! - `document.rs`: parsing, required extensions, validation; `buffers.rs`: buffers and URIs;
//! - `nodes.rs`: the node hierarchy and transforms; `extras.rs`: image size and environment;
//! - `materials.rs`, with `textures.rs` (decoded by `images.rs`), `texture_coordinates.rs` (sets,
//!   transforms, alpha, TEXCOORD_1 and COLOR_0) and `volume.rs`;
//! - `primitives.rs`: triangles, from `accessors.rs` (reading accessors), `vertices.rs` (morphs
//!   and skins) and `tangents.rs`;
//! - `lights.rs`, `cameras.rs` (with the lens and shutter), `animation.rs`, `environment_map.rs`.
//!
//! Everything is checked before it is used, so bad input gives a [`SceneError`] naming the file
//! and the element, never a panic: buffers are loaded from the GLB chunk, files inside the scene's
//! folder or base64 `data:` URIs, and every accessor's byte range is checked against its buffer
//! view and buffer before the gltf reader touches it.
//!
//! Choices made here:
//! - only `Triangles` primitives; any other mode is an error naming the primitive;
//! - accessors (sparse, quantized) are read in `accessors.rs`, morphed and skinned in
//!   `vertices.rs`;
//! - the lens and the shutter are read in `cameras.rs`, node animations in `animation.rs`;
//! - triangles with zero or non-finite world-space area are skipped and counted;
//! - the first perspective camera in traversal order is used; orthographic cameras are rejected;
//! - image size comes from the scene's `extras`, else the file's top-level or `asset` extras.
//! - spot and directional lights shine along the node's local -Z; spot angles must satisfy
//!   `0 <= inner <= outer <= pi/2`, `outer > 0`;
//! - the environment (`extras.environment`: `color`, or `map` + `strength`) comes from the scene's
//!   extras, else the file's top-level extras; a black constant environment is left out; the map
//!   is read block by block (`environment_map.rs`);
//! - images are told PNG or JPEG by their signature (a mimeType is not needed), and their size is
//!   checked before they are decoded (`images.rs`);
//! - the scene's bounds must span less than 1.8e19 m, so squared distances stay finite in f32.

use std::cell::RefCell;
use std::fs;
use std::path::Path;

use glam::Vec3;
use gltf::Document;
use sha2::{Digest, Sha256};

mod accessors;
mod animation;
mod buffers;
mod cameras;
mod document;
pub(super) mod environment_map;
mod extras;
mod images;
mod lights;
mod materials;
mod nodes;
mod primitives;
mod tangents;
pub(super) mod texture_coordinates;
mod textures;
mod vertices;
mod volume;

pub(super) use nodes::rigid;

use animation::MotionSources;
use buffers::load_buffers;
use document::parse;
use lights::Punctual;
use materials::Materials;
use nodes::PlacedNode;
use texture_coordinates::TexcoordUse;

use super::motion::ObjectTriangle;
use super::{
    Camera, DirectionalLight, Environment, ImportStats, LoadOptions, Material, PointLight, Scene,
    SceneError, SpotLight, Triangle,
};

/// SHA-256 over the bytes of the scene file and of every file it references, in the order they
/// are read, each prefixed by its length ([`Scene::content_hash`]).
#[derive(Default)]
struct ContentHash(RefCell<Sha256>);

impl ContentHash {
    fn add(&self, bytes: &[u8]) {
        let mut hasher = self.0.borrow_mut();
        hasher.update((bytes.len() as u64).to_le_bytes());
        hasher.update(bytes);
    }

    fn hex(self) -> String {
        let digest = self.0.into_inner().finalize();
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }
}

pub(super) fn load(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let bytes = fs::read(path)
        .map_err(|e| SceneError::new(path, "file", format!("cannot read the scene file: {e}")))?;
    let content = ContentHash::default();
    content.add(&bytes);
    let (document, blob) = parse(path, &bytes)?;
    let buffers = load_buffers(path, &document, blob, &content)?;
    let mut scene = Importer {
        file: path,
        document: &document,
        buffers: &buffers,
        content: &content,
        options,
    }
    .import()?;
    scene.content_hash = content.hex();
    Ok(scene)
}

/// glTF `name[index] "name"`, the way every element is named in errors.
fn named(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind}[{index}] {name:?}"),
        None => format!("{kind}[{index}]"),
    }
}

/// What the walk over the placed nodes gathers: the world-space triangles and punctual lights,
/// and what re-posing needs (motion.rs): each triangle's node and object-space vertices, and
/// each light's node.
#[derive(Default)]
struct Contents {
    triangles: Vec<Triangle>,
    object_triangles: Vec<ObjectTriangle>,
    point_lights: Vec<PointLight>,
    spot_lights: Vec<SpotLight>,
    directional_lights: Vec<DirectionalLight>,
    point_light_nodes: Vec<u32>,
    spot_light_nodes: Vec<u32>,
    directional_light_nodes: Vec<u32>,
}

impl Contents {
    /// Adds `light`, placed by the node `node` of the traversal's list.
    fn add_light(&mut self, light: Punctual, node: u32) {
        match light {
            Punctual::Point(l) => {
                self.point_lights.push(l);
                self.point_light_nodes.push(node);
            }
            Punctual::Spot(l) => {
                self.spot_lights.push(l);
                self.spot_light_nodes.push(node);
            }
            Punctual::Directional(l) => {
                self.directional_lights.push(l);
                self.directional_light_nodes.push(node);
            }
        }
    }
}

struct Importer<'a> {
    file: &'a Path,
    document: &'a Document,
    buffers: &'a [Vec<u8>],
    /// Every file read after the scene's own goes in here.
    content: &'a ContentHash,
    options: &'a LoadOptions,
}

impl Importer<'_> {
    fn err(&self, element: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::new(self.file, element, message)
    }

    fn import(&self) -> Result<Scene, SceneError> {
        let gltf_scene = self
            .document
            .default_scene()
            .or_else(|| self.document.scenes().next())
            .ok_or_else(|| self.err("scene", "the file has no scenes"))?;
        let scene_element = named("scenes", gltf_scene.index(), gltf_scene.name());
        let image_size = self.image_size(&gltf_scene)?;
        let placed = self.traverse(&gltf_scene)?;

        let mut stats = ImportStats::default();
        let mut materials = self.materials(&mut stats)?;
        let environment = self.scene_environment(&gltf_scene)?;
        let contents = self.contents(&placed, &mut materials, &mut stats)?;

        let camera_name = self.options.camera.as_deref();
        let (camera, camera_node) = match self.camera(&placed, camera_name, &scene_element)? {
            Some((camera, node)) => (camera, Some(node)),
            None => (automatic_camera(&contents.triangles), None),
        };
        self.check_has_triangles(&contents.triangles, &stats, &scene_element)?;
        self.check_lit(
            &contents,
            &materials.list,
            environment.as_ref(),
            &scene_element,
        )?;

        let scene = Scene {
            source: self.file.to_path_buf(),
            triangles: contents.triangles,
            materials: materials.list,
            textures: materials.textures.textures,
            point_lights: contents.point_lights,
            spot_lights: contents.spot_lights,
            directional_lights: contents.directional_lights,
            environment,
            camera,
            image_size,
            bounds_min: Vec3::ZERO,
            bounds_max: Vec3::ZERO,
            stats,
            motion: None,
            // Set by `load` once every file is read.
            content_hash: String::new(),
        };
        let sources = MotionSources {
            triangles: contents.object_triangles,
            point_light_nodes: contents.point_light_nodes,
            spot_light_nodes: contents.spot_light_nodes,
            directional_light_nodes: contents.directional_light_nodes,
            camera_node: camera_node.map(|n| n as u32),
        };
        let scene = self.with_motion(&gltf_scene, scene, &placed, sources, &scene_element)?;
        self.check_extent(&scene, &scene_element)?;
        Ok(scene)
    }

    /// Every placed node's mesh primitives as triangles and its punctual light placed, in
    /// traversal order.
    fn contents(
        &self,
        placed: &[PlacedNode],
        materials: &mut Materials,
        stats: &mut ImportStats,
    ) -> Result<Contents, SceneError> {
        let mut contents = Contents::default();
        for (node_index, p) in placed.iter().enumerate() {
            let node = node_index as u32;
            if let Some(mesh) = p.node.mesh() {
                let pose = self.vertex_pose(&p.node, &mesh, placed)?;
                for primitive in mesh.primitives() {
                    let material = self.primitive_material(&primitive, materials, stats)?;
                    let used = materials.list.get(material as usize);
                    let texcoord_use = used.map(TexcoordUse::of).unwrap_or_default();
                    let normal_mapped = used.is_some_and(Material::has_normal_map);
                    self.primitive(
                        &mesh,
                        &primitive,
                        (p.world_from_object, node, &pose),
                        (material, texcoord_use, normal_mapped),
                        (&mut contents.triangles, &mut contents.object_triangles),
                        stats,
                    )?;
                }
            }
            if let Some(light) = p.node.light() {
                let light = self.punctual_light(&p.node, &light, p.world_from_object)?;
                contents.add_light(light, node);
            }
        }
        Ok(contents)
    }

    fn check_has_triangles(
        &self,
        triangles: &[Triangle],
        stats: &ImportStats,
        scene_element: &str,
    ) -> Result<(), SceneError> {
        if !triangles.is_empty() {
            return Ok(());
        }
        let skipped = stats.degenerate_triangles_skipped;
        let message = if skipped > 0 {
            format!("the scene has no triangles ({skipped} degenerate triangle(s) skipped)")
        } else {
            "the scene has no triangles".into()
        };
        Err(self.err(scene_element, message))
    }

    /// Some triangle uses an emissive material, or some punctual light or the environment emits.
    fn check_lit(
        &self,
        contents: &Contents,
        materials: &[Material],
        environment: Option<&Environment>,
        scene_element: &str,
    ) -> Result<(), SceneError> {
        let has_emitter = contents.triangles.iter().any(|t| {
            materials
                .get(t.material as usize)
                .is_some_and(Material::is_emissive)
        });
        // A light of zero intensity or strength (or an all-black map) emits nothing: a scene
        // with only such lights has no power to share out among photons.
        let emits = |v: Vec3| v.max_element() > 0.0;
        let lit = has_emitter
            || contents.point_lights.iter().any(|l| emits(l.intensity))
            || contents.spot_lights.iter().any(|l| emits(l.intensity))
            || contents
                .directional_lights
                .iter()
                .any(|l| emits(l.illuminance))
            || environment.is_some_and(|e| {
                emits(e.radiance)
                    && e.map
                        .as_ref()
                        .is_none_or(|m| m.texels.iter().any(|t| emits(Vec3::from(*t))))
            });
        if lit {
            return Ok(());
        }
        Err(self.err(
            scene_element,
            "the scene has no light: no triangle uses an emissive material, and no punctual \
             light or environment emits anything (zero intensity, strength or map); add one, \
             or light it from the command line with --environment 1 (a white sky; also \
             r,g,b or an equirectangular .exr)",
        ))
    }

    /// Relative epsilons scale with the extent, and radii and the bounding disc are squared in
    /// f32: the square of the extent must be finite.
    fn check_extent(&self, scene: &Scene, scene_element: &str) -> Result<(), SceneError> {
        let extent = scene.extent();
        if (extent * extent).is_finite() {
            return Ok(());
        }
        Err(self.err(
            scene_element,
            format!(
                "the scene spans {extent:e} m (bounds {} to {}); it must span less than \
                 1.8e19 m, so that squared distances are finite in f32",
                scene.bounds_min, scene.bounds_max
            ),
        ))
    }
}

/// The automatic camera, framing the triangles' bounds (no camera in the scene, or `auto`).
fn automatic_camera(triangles: &[Triangle]) -> Camera {
    let positions = triangles.iter().flat_map(|t: &Triangle| t.positions);
    let min = positions.clone().fold(Vec3::INFINITY, Vec3::min);
    let max = positions.fold(Vec3::NEG_INFINITY, Vec3::max);
    Camera::framing(min, max)
}
