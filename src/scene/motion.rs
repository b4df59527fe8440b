//! Camera effects (DESIGN.md §5): the thin lens, and glTF animations over the shutter interval.
//!
//! A scene with motion keeps, besides its world-space triangles, what re-posing needs: every
//! node of the scene with its parent, static transform and animation channels, and for every
//! triangle its node and object-space vertices. [`Scene::at_time`] composes the node chains at a
//! time and returns the static scene of that instant; the renderer poses one per iteration.

use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};

use super::{Camera, CornerAttributes, DirectionalLight, PointLight, Scene, SpotLight, Triangle};

/// Thin-lens depth of field from the camera node's `extras` (pbrt-v4 §5.2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinLens {
    /// Radius of the lens disc in metres (> 0; a zero aperture is a pinhole, `Camera::lens` None).
    pub aperture_radius: f32,
    /// Distance of the plane in focus along the view direction, metres (> 0).
    pub focus_distance: f32,
}

/// glTF animation sampler interpolation. CUBICSPLINE is rejected at import.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear between keyframes; rotations by spherical linear interpolation (slerp).
    Linear,
    /// The value of the keyframe at or before the time.
    Step,
}

/// Values that an animation channel interpolates.
pub trait Keyframe: Copy {
    fn interpolate(self, next: Self, s: f32) -> Self;
}

impl Keyframe for Vec3 {
    fn interpolate(self, next: Vec3, s: f32) -> Vec3 {
        self.lerp(next, s)
    }
}

impl Keyframe for Quat {
    /// Shortest-path slerp (glam flips `next` when the dot product is negative).
    fn interpolate(self, next: Quat, s: f32) -> Quat {
        self.slerp(next, s).normalize()
    }
}

/// One animated property of one node: keyframe times (strictly increasing, seconds) and values.
#[derive(Clone, Debug)]
pub struct Channel<T> {
    pub times: Vec<f32>,
    pub values: Vec<T>,
    pub interpolation: Interpolation,
}

impl<T: Keyframe> Channel<T> {
    /// The value at time `t`; before the first and after the last keyframe, the value of the
    /// nearest keyframe (glTF 2.0 §3.11).
    pub fn sample(&self, t: f32) -> Option<T> {
        let last = self.values.len().min(self.times.len()).checked_sub(1)?;
        let after = self.times[..=last].partition_point(|&k| k <= t);
        if after == 0 {
            return self.values.first().copied();
        }
        if after > last {
            return self.values.get(last).copied();
        }
        let (i, j) = (after - 1, after);
        let (a, b) = (self.values[i], self.values[j]);
        match self.interpolation {
            Interpolation::Step => Some(a),
            Interpolation::Linear => {
                let (t0, t1) = (self.times[i], self.times[j]);
                let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                Some(a.interpolate(b, s))
            }
        }
    }
}

/// A node of the scene as motion needs it. Nodes are listed parents first.
#[derive(Clone, Debug)]
pub struct MotionNode {
    /// glTF element name, e.g. `nodes[3] "wheel"`.
    pub name: String,
    /// Index of the parent in [`Motion::nodes`]; None for a root of the scene.
    pub parent: Option<usize>,
    /// The node's static local transform: a matrix (never animated), or TRS.
    pub matrix: Option<Mat4>,
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
    pub translation_channel: Option<Channel<Vec3>>,
    pub rotation_channel: Option<Channel<Quat>>,
    pub scale_channel: Option<Channel<Vec3>>,
}

impl MotionNode {
    pub fn is_animated(&self) -> bool {
        self.translation_channel.is_some()
            || self.rotation_channel.is_some()
            || self.scale_channel.is_some()
    }

    /// Local transform at time `t`: animated channels replace the static T, R or S.
    pub fn local_at(&self, t: f32) -> Mat4 {
        if let Some(m) = self.matrix {
            return m;
        }
        let sample = |c: &Option<Channel<Vec3>>, rest: Vec3| {
            c.as_ref().and_then(|c| c.sample(t)).unwrap_or(rest)
        };
        let translation = sample(&self.translation_channel, self.translation);
        let scale = sample(&self.scale_channel, self.scale);
        let rotation = self
            .rotation_channel
            .as_ref()
            .and_then(|c| c.sample(t))
            .unwrap_or(self.rotation);
        Mat4::from_scale_rotation_translation(scale, rotation, translation)
    }

    /// Keyframe times of every channel.
    fn keyframe_times(&self) -> impl Iterator<Item = f32> + '_ {
        let t = self.translation_channel.iter().flat_map(|c| &c.times);
        let r = self.rotation_channel.iter().flat_map(|c| &c.times);
        let s = self.scale_channel.iter().flat_map(|c| &c.times);
        t.chain(r).chain(s).copied()
    }
}

/// A scene triangle's source: its node (index into [`Motion::nodes`]) and its object-space
/// vertices and normals in the file's vertex order. A skinned triangle's node is `u32::MAX`
/// (no node): its vertices are in world space and stay where the node pose put them.
#[derive(Clone, Copy, Debug)]
pub struct ObjectTriangle {
    pub node: u32,
    pub positions: [Vec3; 3],
    pub normals: Option<[Vec3; 3]>,
    pub texcoords: Option<[Vec2; 3]>,
    /// TEXCOORD_1 and COLOR_0, in the file's vertex order.
    pub attributes: CornerAttributes,
    /// TANGENT or generated tangents (object space), where the material has a normal map.
    pub tangents: Option<[Vec4; 3]>,
}

/// Everything needed to re-pose a scene at any time of its shutter.
#[derive(Clone, Debug)]
pub struct Motion {
    /// `extras.shutter` of the scene: [t0, t1], seconds, t0 < t1.
    pub shutter: [f32; 2],
    /// Every node of the scene, parents before children.
    pub nodes: Vec<MotionNode>,
    /// One per [`Scene::triangles`] entry, in the same order.
    pub triangles: Vec<ObjectTriangle>,
    /// The node of each [`Scene::point_lights`] entry.
    pub point_light_nodes: Vec<u32>,
    /// The node of each [`Scene::spot_lights`] entry.
    pub spot_light_nodes: Vec<u32>,
    /// The node of each [`Scene::directional_lights`] entry.
    pub directional_light_nodes: Vec<u32>,
    /// The node of the camera; None for the automatic camera, which stays where it is.
    pub camera_node: Option<u32>,
}

impl Motion {
    /// Nodes with at least one animation channel.
    pub fn animated_nodes(&self) -> impl Iterator<Item = &MotionNode> {
        self.nodes.iter().filter(|n| n.is_animated())
    }

    /// World transform of every node at time `t` (parents come first, so one pass suffices).
    pub fn world_transforms(&self, t: f32) -> Vec<Mat4> {
        let mut world: Vec<Mat4> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let parent = node
                .parent
                .and_then(|p| world.get(p).copied())
                .unwrap_or(Mat4::IDENTITY);
            world.push(parent * node.local_at(t));
        }
        world
    }

    /// The time of iteration `iteration`, in [t0, t1): the golden-ratio R1 sequence
    /// `frac(offset + i / phi)` (Roberts 2018) with an offset hashed from the seed, so the
    /// iterations stratify the shutter at every count, and every pixel's time average converges.
    /// Its step is rationally independent of the R2 pixel jitter's (phi and phi_2 generate fields
    /// of coprime degrees), so time and film position do not lock together.
    pub fn time_of_iteration(&self, seed: u32, iteration: u32) -> f32 {
        // 2^32 / phi in 0.32 fixed point: exact modulo 1 for any iteration count.
        let u = fmix32(seed ^ 0x5bd1_e995).wrapping_add(iteration.wrapping_mul(2_654_435_769));
        let u = ((u >> 8) as f32 + 0.5) * (1.0 / 16_777_216.0);
        let [t0, t1] = self.shutter;
        (t0 + (t1 - t0) * u).clamp(t0, t1)
    }

    /// Times at which the bounds over the shutter are taken: both ends, every keyframe inside,
    /// and 32 steps between (rotations sweep arcs between keyframes).
    pub fn bounding_times(&self) -> Vec<f32> {
        let [t0, t1] = self.shutter;
        let mut times: Vec<f32> = (0..=32).map(|k| t0 + (t1 - t0) * k as f32 / 32.0).collect();
        times.extend(
            self.nodes
                .iter()
                .flat_map(MotionNode::keyframe_times)
                .filter(|t| (t0..=t1).contains(t)),
        );
        times
    }
}

/// MurmurHash3's 32-bit finaliser (Appleby 2008): a seed to a well-mixed offset.
fn fmix32(mut h: u32) -> u32 {
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^ (h >> 16)
}

/// The normal matrix of `world_from_object` and whether it mirrors. Normals go through the
/// inverse transpose; its columns, scaled by det, are the cofactors, which stay finite for nearly
/// singular transforms. A mirroring transform (det < 0) turns counter-clockwise into clockwise,
/// so the caller flips the vertex order back.
pub(super) fn normal_matrix(world_from_object: Mat4) -> (Mat3, bool) {
    let linear = Mat3::from_mat4(world_from_object);
    let flip = linear.determinant() < 0.0;
    let sign = if flip { -1.0 } else { 1.0 };
    let cofactors = Mat3::from_cols(
        linear.y_axis.cross(linear.z_axis),
        linear.z_axis.cross(linear.x_axis),
        linear.x_axis.cross(linear.y_axis),
    );
    (sign * cofactors, flip)
}

/// A tangent (xyz, w the bitangent sign) through `world_from_object`: the direction by its linear
/// part; a mirroring transform flips the bitangent's sign, as the normal matrix keeps the normal
/// outward (bitangent = cross(normal, tangent) * w, glTF 2.0 §3.7.2.1).
pub(crate) fn world_tangent(world_from_object: Mat4, tangent: Vec4) -> Vec4 {
    let linear = Mat3::from_mat4(world_from_object);
    let direction = (linear * tangent.truncate()).normalize_or_zero();
    let sign = if linear.determinant() < 0.0 {
        -1.0
    } else {
        1.0
    };
    direction.extend(tangent.w * sign)
}

impl Scene {
    /// The scene posed at time `t` (static: `motion` is None). A static scene is returned as is.
    /// Triangles keep their order and materials; a triangle that a scale animation collapses has
    /// zero area at that instant (no ray hits it, no photon leaves it).
    pub fn at_time(&self, t: f32) -> Scene {
        let Some(motion) = &self.motion else {
            return self.clone();
        };
        let world = motion.world_transforms(t);
        let (point_lights, spot_lights, directional_lights) = self.posed_lights(motion, &world);
        // A camera whose transform collapses at this instant keeps its last good frame.
        let world_from_camera = motion
            .camera_node
            .and_then(|node| super::gltf_import::rigid(node_world(&world, node)))
            .unwrap_or(self.camera.world_from_camera);
        Scene {
            source: self.source.clone(),
            triangles: self.posed_triangles(motion, &world),
            materials: self.materials.clone(),
            point_lights,
            textures: self.textures.clone(),
            spot_lights,
            directional_lights,
            environment: self.environment.clone(),
            camera: Camera {
                world_from_camera,
                ..self.camera.clone()
            },
            image_size: self.image_size,
            bounds_min: self.bounds_min,
            bounds_max: self.bounds_max,
            stats: self.stats.clone(),
            motion: None,
            content_hash: self.content_hash.clone(),
        }
    }

    /// The triangles re-posed from their object-space sources by the node transforms `world`.
    fn posed_triangles(&self, motion: &Motion, world: &[Mat4]) -> Vec<Triangle> {
        self.triangles
            .iter()
            .zip(&motion.triangles)
            .map(|(triangle, source)| {
                let m = node_world(world, source.node);
                let (normals_from_object, flip) = normal_matrix(m);
                let order = if flip { [0, 2, 1] } else { [0, 1, 2] };
                Triangle {
                    positions: order.map(|k| m.transform_point3(source.positions[k])),
                    normals: source
                        .normals
                        .map(|n| order.map(|k| (normals_from_object * n[k]).normalize_or_zero())),
                    texcoords: source.texcoords.map(|uv| order.map(|k| uv[k])),
                    material: triangle.material,
                    attributes: source.attributes.reordered(order),
                    tangents: source
                        .tangents
                        .map(|t| order.map(|k| world_tangent(m, t[k]))),
                }
            })
            .collect()
    }

    /// The punctual lights placed by their nodes' transforms `world`.
    fn posed_lights(
        &self,
        motion: &Motion,
        world: &[Mat4],
    ) -> (Vec<PointLight>, Vec<SpotLight>, Vec<DirectionalLight>) {
        let point_lights = self
            .point_lights
            .iter()
            .zip(&motion.point_light_nodes)
            .map(|(light, &node)| PointLight {
                position: node_world(world, node).transform_point3(Vec3::ZERO),
                ..light.clone()
            })
            .collect();
        let spot_lights = self
            .spot_lights
            .iter()
            .zip(&motion.spot_light_nodes)
            .map(|(light, &node)| {
                let m = node_world(world, node);
                SpotLight {
                    position: m.transform_point3(Vec3::ZERO),
                    direction: direction_or(m, light.direction),
                    ..light.clone()
                }
            })
            .collect();
        let directional_lights = self
            .directional_lights
            .iter()
            .zip(&motion.directional_light_nodes)
            .map(|(light, &node)| DirectionalLight {
                direction: direction_or(node_world(world, node), light.direction),
                ..light.clone()
            })
            .collect();
        (point_lights, spot_lights, directional_lights)
    }

    /// Bounds of the triangles, point and spot lights.
    pub(super) fn posed_bounds(&self) -> (Vec3, Vec3) {
        self.triangles
            .iter()
            .flat_map(|t| t.positions)
            .chain(self.point_lights.iter().map(|l| l.position))
            .chain(self.spot_lights.iter().map(|l| l.position))
            .fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(p), hi.max(p)),
            )
    }
}

/// The world transform of `node` in `world` (identity for a skinned triangle's `u32::MAX`).
fn node_world(world: &[Mat4], node: u32) -> Mat4 {
    world.get(node as usize).copied().unwrap_or(Mat4::IDENTITY)
}

/// Spot and directional lights shine along their node's local -Z (as at import); one whose
/// transform `m` collapses at this instant keeps its static direction `fallback`.
fn direction_or(m: Mat4, fallback: Vec3) -> Vec3 {
    let d = m.transform_vector3(Vec3::NEG_Z);
    let length = d.length();
    if length > 0.0 && length.is_finite() {
        d / length
    } else {
        fallback
    }
}
