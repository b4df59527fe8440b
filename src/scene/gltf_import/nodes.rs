//! The node hierarchy: the depth-first walk from the scene's roots that places every node (it must
//! be a tree), each node's local transform (a matrix, or TRS with the quaternion checked and
//! normalized), and the rigid frame a camera takes from its node's transform.

use std::collections::HashSet;

use glam::{Mat4, Quat, Vec3};

use super::{named, Importer};
use crate::scene::SceneError;

/// A node reached from the scene's roots, with its world transform.
pub(super) struct PlacedNode<'a> {
    pub node: gltf::Node<'a>,
    pub world_from_object: Mat4,
    /// Index of the parent in the traversal's list; None for a root of the scene.
    pub parent: Option<usize>,
}

impl Importer<'_> {
    /// Depth-first, pre-order walk of the scene's node trees, composing world transforms.
    pub(super) fn traverse<'d>(
        &self,
        scene: &gltf::Scene<'d>,
    ) -> Result<Vec<PlacedNode<'d>>, SceneError> {
        let mut placed = Vec::new();
        let mut seen = HashSet::new();
        let mut stack: Vec<(gltf::Node<'d>, Mat4, Option<usize>)> =
            scene.nodes().map(|n| (n, Mat4::IDENTITY, None)).collect();
        stack.reverse();
        while let Some((node, parent, parent_index)) = stack.pop() {
            let element = named("nodes", node.index(), node.name());
            if !seen.insert(node.index()) {
                return Err(self.err(
                    element,
                    "is reached twice from the scene (the node hierarchy must be a tree)",
                ));
            }
            let world_from_object = parent * self.local_transform(&node, &element)?;
            if !world_from_object.is_finite() {
                return Err(self.err(element, "world transform is not finite"));
            }
            let first_child = stack.len();
            let index = placed.len();
            stack.extend(node.children().map(|c| (c, world_from_object, Some(index))));
            if let Some(children) = stack.get_mut(first_child..) {
                children.reverse();
            }
            placed.push(PlacedNode {
                node,
                world_from_object,
                parent: parent_index,
            });
        }
        Ok(placed)
    }

    pub(super) fn local_transform(
        &self,
        node: &gltf::Node,
        element: &str,
    ) -> Result<Mat4, SceneError> {
        let local = match node.transform() {
            gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => {
                let rotation = Quat::from_array(rotation);
                let length = rotation.length();
                if !length.is_finite() || length == 0.0 {
                    return Err(self.err(element, "rotation is not a valid quaternion"));
                }
                Mat4::from_scale_rotation_translation(
                    Vec3::from(scale),
                    rotation / length,
                    Vec3::from(translation),
                )
            }
        };
        if !local.is_finite() {
            return Err(self.err(element, "transform is not finite"));
        }
        Ok(local)
    }
}

/// The transform with scale removed: the view direction (-Z) and up (+Y) are kept, +X is
/// rebuilt so the frame is right-handed (Gram-Schmidt from Z).
pub(in crate::scene) fn rigid(m: Mat4) -> Option<Mat4> {
    let z = m.z_axis.truncate().try_normalize()?;
    let y_raw = m.y_axis.truncate();
    let y = (y_raw - z * z.dot(y_raw)).try_normalize()?;
    let x = y.cross(z);
    Some(Mat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        m.w_axis.truncate().extend(1.0),
    ))
}
