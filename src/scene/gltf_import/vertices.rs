//! A primitive's vertices posed as the renderer needs them (glTF 2.0 §3.7): POSITION and NORMAL
//! (read through `accessors.rs`), morph targets at the default weights (§3.7.2.2: `node.weights`,
//! else `mesh.weights`, else 0) and skins in the node pose (§3.7.3: joint matrix
//! `world(joint) * inverseBindMatrix`, the mesh node's own transform ignored).
//!
//! Choices made here:
//! - skin weights are divided by their sum, so quantized weights summing to 254/255 do not shrink
//!   the mesh; a vertex whose weights sum to zero is an error;
//! - a skinned mesh is posed once: over a shutter it stays where its node pose puts it;
//! - TANGENT is dequantized like NORMAL but not morphed or skinned.

use std::collections::HashMap;

use glam::{Mat4, Vec3};
use gltf::accessor::Dimensions;
use gltf::mesh::Semantic;
use gltf::Accessor;

use super::accessors::{
    JOINT_TYPES, MATRIX_TYPES, NORMAL_TYPES, POSITION_DELTA_TYPES, WEIGHT_TYPES,
};
use super::nodes::PlacedNode;
use super::{named, Importer};
use crate::scene::motion::normal_matrix;
use crate::scene::SceneError;

/// [`crate::scene::motion::ObjectTriangle::node`] of a skinned triangle: its vertices are
/// already in world space (no node's transform applies).
pub(super) const WORLD_SPACE_NODE: u32 = u32::MAX;

/// What poses a mesh node's vertices: its morph weights and, when it has a skin, each joint's
/// matrix `world(joint) * inverseBindMatrix`.
pub(super) struct VertexPose {
    pub weights: Vec<f32>,
    pub joint_matrices: Option<Vec<Mat4>>,
}

/// A primitive's posed vertices: object space, or world space when `skinned`.
pub(super) struct PosedVertices {
    pub positions: Vec<Vec3>,
    /// Unit-length or not, as morphing leaves them; with the accessor's element name.
    pub normals: Option<(Vec<Vec3>, String)>,
    pub skinned: bool,
}

impl Importer<'_> {
    /// A mesh node's morph weights and joint matrices. `placed` gives every node's world
    /// transform; a joint outside the scene is an error.
    pub(super) fn vertex_pose(
        &self,
        node: &gltf::Node,
        mesh: &gltf::Mesh,
        placed: &[PlacedNode],
    ) -> Result<VertexPose, SceneError> {
        let node_element = named("nodes", node.index(), node.name());
        let mesh_element = named("meshes", mesh.index(), mesh.name());
        let targets = mesh
            .primitives()
            .map(|p| p.morph_targets().len())
            .max()
            .unwrap_or(0);
        let (weights, weights_element) = match (node.weights(), mesh.weights()) {
            (Some(w), _) => (w.to_vec(), format!("{node_element}.weights")),
            (None, Some(w)) => (w.to_vec(), format!("{mesh_element}.weights")),
            (None, None) => (vec![0.0; targets], String::new()),
        };
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(self.err(weights_element, format!("weight {i} is not finite")));
        }
        for primitive in mesh.primitives() {
            let n = primitive.morph_targets().len();
            if n != weights.len() && (n > 0 || !weights.is_empty()) {
                return Err(self.err(
                    format!("{mesh_element} primitives[{}]", primitive.index()),
                    format!(
                        "has {n} morph targets, but the mesh has {} weights{}",
                        weights.len(),
                        if weights_element.is_empty() {
                            String::new()
                        } else {
                            format!(" ({weights_element})")
                        }
                    ),
                ));
            }
        }
        let joint_matrices = match node.skin() {
            Some(skin) => Some(self.joint_matrices(&skin, placed)?),
            None => None,
        };
        Ok(VertexPose {
            weights,
            joint_matrices,
        })
    }

    /// `world(joint) * inverseBindMatrix` for every joint of `skin` (§3.7.3.1; identity inverse
    /// bind matrices when the skin has none).
    fn joint_matrices(
        &self,
        skin: &gltf::Skin,
        placed: &[PlacedNode],
    ) -> Result<Vec<Mat4>, SceneError> {
        let element = named("skins", skin.index(), skin.name());
        let world: HashMap<usize, Mat4> = placed
            .iter()
            .map(|p| (p.node.index(), p.world_from_object))
            .collect();
        let joints: Vec<gltf::Node> = skin.joints().collect();
        if joints.is_empty() {
            return Err(self.err(element, "has no joints"));
        }
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(accessor) => {
                let ibm_element = format!(
                    "{element} inverseBindMatrices accessor {}",
                    accessor.index()
                );
                if accessor.count() < joints.len() {
                    return Err(self.err(
                        ibm_element,
                        format!(
                            "has {} matrices for {} joints",
                            accessor.count(),
                            joints.len()
                        ),
                    ));
                }
                let matrices: Vec<[f32; 16]> =
                    self.read_floats(&accessor, &ibm_element, MATRIX_TYPES, Dimensions::Mat4)?;
                matrices.iter().map(Mat4::from_cols_array).collect()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        joints
            .iter()
            .zip(inverse_bind)
            .map(|(joint, inverse_bind)| {
                let joint_world = world.get(&joint.index()).ok_or_else(|| {
                    self.err(
                        &element,
                        format!(
                            "joint {} is not in the rendered scene",
                            named("nodes", joint.index(), joint.name())
                        ),
                    )
                })?;
                let m = *joint_world * inverse_bind;
                if m.is_finite() {
                    Ok(m)
                } else {
                    Err(self.err(&element, "a joint matrix is not finite"))
                }
            })
            .collect()
    }

    /// POSITION and NORMAL of `primitive`, morphed by `pose.weights` and, with a skin, skinned
    /// into world space.
    pub(super) fn posed_vertices(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        pose: &VertexPose,
    ) -> Result<PosedVertices, SceneError> {
        let accessor_element = |accessor: &Accessor, what: &str| {
            format!("{element} accessor {} ({what})", accessor.index())
        };
        let position_accessor = primitive
            .get(&Semantic::Positions)
            .ok_or_else(|| self.err(element, "has no POSITION attribute"))?;
        let position_element = accessor_element(&position_accessor, "POSITION");
        let mut positions: Vec<Vec3> = self
            .read_attribute(&position_accessor, &position_element, &Semantic::Positions)?
            .into_iter()
            .map(Vec3::from)
            .collect();
        let count = positions.len();
        let mut normals = match primitive.get(&Semantic::Normals) {
            Some(accessor) => {
                let normal_element = accessor_element(&accessor, "NORMAL");
                let types = (NORMAL_TYPES, Dimensions::Vec3);
                let normals: Vec<[f32; 3]> =
                    self.read_counted(&accessor, &normal_element, types, (count, "positions"))?;
                Some((
                    normals.into_iter().map(Vec3::from).collect(),
                    normal_element,
                ))
            }
            None => None,
        };
        self.morph(
            primitive,
            element,
            &pose.weights,
            &mut positions,
            &mut normals,
        )?;
        let skinned = match &pose.joint_matrices {
            Some(joint_matrices) => {
                let skins = self.skin_matrices(primitive, element, joint_matrices, count)?;
                for (p, m) in positions.iter_mut().zip(&skins) {
                    *p = m.transform_point3(*p);
                }
                if let Some((normals, _)) = &mut normals {
                    for (n, m) in normals.iter_mut().zip(&skins) {
                        // The inverse transpose (§3.7.3.3), as cofactors.
                        *n = normal_matrix(*m).0 * *n;
                    }
                }
                true
            }
            None => false,
        };
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(
                position_element,
                format!("vertex {i} is not finite after morphing and skinning"),
            ));
        }
        Ok(PosedVertices {
            positions,
            normals,
            skinned,
        })
    }

    /// Adds each morph target's POSITION and NORMAL deltas times its weight (§3.7.2.2).
    fn morph(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        weights: &[f32],
        positions: &mut [Vec3],
        normals: &mut Option<(Vec<Vec3>, String)>,
    ) -> Result<(), SceneError> {
        let count = positions.len();
        for (t, (target, &weight)) in primitive.morph_targets().zip(weights).enumerate() {
            if weight == 0.0 {
                continue;
            }
            let target_element = |accessor: &Accessor, what: &str| {
                format!(
                    "{element} targets[{t}] accessor {} ({what})",
                    accessor.index()
                )
            };
            if let Some(accessor) = target.positions() {
                let e = target_element(&accessor, "POSITION");
                let types = (POSITION_DELTA_TYPES, Dimensions::Vec3);
                let deltas: Vec<[f32; 3]> =
                    self.read_counted(&accessor, &e, types, (count, "positions"))?;
                for (p, d) in positions.iter_mut().zip(deltas) {
                    *p += weight * Vec3::from(d);
                }
            }
            if let (Some(accessor), Some((normals, _))) = (target.normals(), normals.as_mut()) {
                let e = target_element(&accessor, "NORMAL");
                let types = (NORMAL_TYPES, Dimensions::Vec3);
                let deltas: Vec<[f32; 3]> =
                    self.read_counted(&accessor, &e, types, (count, "positions"))?;
                for (n, d) in normals.iter_mut().zip(deltas) {
                    *n += weight * Vec3::from(d);
                }
            }
        }
        Ok(())
    }

    /// Per vertex, `sum_k weight_k * joint_matrix[joint_k]` over JOINTS_n/WEIGHTS_n (§3.7.3.3),
    /// the weights divided by their sum.
    fn skin_matrices(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        joint_matrices: &[Mat4],
        count: usize,
    ) -> Result<Vec<Mat4>, SceneError> {
        let mut matrices = vec![Mat4::ZERO; count];
        let mut sums = vec![0.0f32; count];
        for set in 0.. {
            let (Some(joints), Some(weights)) = (
                primitive.get(&Semantic::Joints(set)),
                primitive.get(&Semantic::Weights(set)),
            ) else {
                if set == 0 {
                    return Err(self.err(
                        element,
                        "its node has a skin, but it has no JOINTS_0 and WEIGHTS_0",
                    ));
                }
                break;
            };
            let joints_element = format!("{element} accessor {} (JOINTS_{set})", joints.index());
            let weights_element = format!("{element} accessor {} (WEIGHTS_{set})", weights.index());
            let joints: Vec<[f32; 4]> = self.read_counted(
                &joints,
                &joints_element,
                (JOINT_TYPES, Dimensions::Vec4),
                (count, "positions"),
            )?;
            let weights: Vec<[f32; 4]> = self.read_counted(
                &weights,
                &weights_element,
                (WEIGHT_TYPES, Dimensions::Vec4),
                (count, "positions"),
            )?;
            for (v, (joint, weight)) in joints.iter().zip(&weights).enumerate() {
                for (&j, &w) in joint.iter().zip(weight) {
                    if w < 0.0 {
                        return Err(self.err(
                            &weights_element,
                            format!("weight of vertex {v} is negative"),
                        ));
                    }
                    if w == 0.0 {
                        continue;
                    }
                    let m = joint_matrices.get(j as usize).ok_or_else(|| {
                        self.err(
                            &joints_element,
                            format!(
                                "vertex {v} names joint {j}, but the skin has {}",
                                joint_matrices.len()
                            ),
                        )
                    })?;
                    matrices[v] += *m * w;
                    sums[v] += w;
                }
            }
        }
        for (v, (m, &sum)) in matrices.iter_mut().zip(&sums).enumerate() {
            if !(sum > 0.0 && sum.is_finite()) {
                return Err(self.err(
                    element,
                    format!("the skin weights of vertex {v} sum to {sum}, not a positive number"),
                ));
            }
            *m *= 1.0 / sum;
        }
        Ok(matrices)
    }
}
