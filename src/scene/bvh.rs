//! Binary BVH over the scene triangles, in the layout the shaders traverse.
//!
//! Built with obvhs (PLOC, reinsertion, leaf collapse; no spatial splits, so every triangle is in
//! exactly one leaf) and repacked depth-first into [`BvhNode`]s: node 0 is the root, the two
//! children of an inner node are adjacent, and each leaf's triangles are contiguous in the
//! reordered triangle list.

use std::time::Duration;

use glam::Vec3A;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::Bvh2;
use obvhs::BvhBuildParams;

use super::Triangle;
use crate::interface::BvhNode;

pub struct Bvh {
    /// Node 0 is the root. Inner node: `prim_count == 0`, children at `first_index` and
    /// `first_index + 1`. Leaf: triangles `first_index .. first_index + prim_count` of the
    /// reordered list. Empty when there are no triangles.
    pub nodes: Vec<BvhNode>,
    /// The reordered list is `reordered[i] = triangles[triangle_order[i]]`; every input triangle
    /// appears exactly once.
    pub triangle_order: Vec<u32>,
    /// Nodes on the longest root-to-leaf path (1 for a single leaf, 0 when empty). A traversal
    /// stack with `max_depth` entries always suffices, whether it pushes one or both children.
    pub max_depth: u32,
}

impl Bvh {
    /// `items` (one per triangle, in the order given to [`build`]) permuted into leaf order.
    /// Items past the end of `items` are left out, so pass the same slice the BVH was built from.
    pub fn reorder<T: Clone>(&self, items: &[T]) -> Vec<T> {
        debug_assert_eq!(items.len(), self.triangle_order.len());
        self.triangle_order
            .iter()
            .filter_map(|&i| items.get(i as usize).cloned())
            .collect()
    }
}

pub fn build(triangles: &[Triangle]) -> Bvh {
    if triangles.is_empty() {
        return Bvh {
            nodes: Vec::new(),
            triangle_order: Vec::new(),
            max_depth: 0,
        };
    }
    let tris: Vec<obvhs::triangle::Triangle> = triangles
        .iter()
        .map(|t| obvhs::triangle::Triangle {
            v0: Vec3A::from(t.positions[0]),
            v1: Vec3A::from(t.positions[1]),
            v2: Vec3A::from(t.positions[2]),
        })
        .collect();
    let params = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::medium_build()
    };
    let mut build_time = Duration::ZERO;
    let bvh2 = build_bvh2_from_tris(&tris, params, &mut build_time);
    repack(&bvh2)
}

/// Depth-first copy of the reachable obvhs nodes, mapping leaf ranges through
/// `primitive_indices` so that leaves index the reordered triangle list directly.
fn repack(bvh2: &Bvh2) -> Bvh {
    let to_node = |src: &obvhs::bvh2::node::Bvh2Node, first_index: u32, prim_count: u32| {
        let aabb = src.aabb();
        BvhNode {
            aabb_min: aabb.min.to_array(),
            first_index,
            aabb_max: aabb.max.to_array(),
            prim_count,
        }
    };

    let mut nodes = vec![BvhNode::default()];
    let mut triangle_order = Vec::with_capacity(bvh2.primitive_indices.len());
    let mut max_depth = 0;
    // (source node, destination slot, depth of that node)
    let mut stack = vec![(0usize, 0usize, 1u32)];
    while let Some((src_index, dst_index, depth)) = stack.pop() {
        // A well-formed tree has no more nodes than obvhs made; stop rather than loop forever.
        let (Some(src), true) = (bvh2.nodes.get(src_index), nodes.len() <= bvh2.nodes.len()) else {
            debug_assert!(false, "malformed obvhs tree at node {src_index}");
            break;
        };
        max_depth = max_depth.max(depth);
        let node = if src.is_leaf() {
            let first = src.first_index as usize;
            let range = first..first + src.prim_count as usize;
            let first_index = triangle_order.len() as u32;
            let prims = bvh2.primitive_indices.get(range).unwrap_or_default();
            triangle_order.extend_from_slice(prims);
            to_node(src, first_index, prims.len() as u32)
        } else {
            let first_child = nodes.len();
            nodes.extend([BvhNode::default(); 2]);
            // Push the second child first so the first child's subtree is laid out next.
            let src_child = src.first_index as usize;
            stack.push((src_child + 1, first_child + 1, depth + 1));
            stack.push((src_child, first_child, depth + 1));
            to_node(src, first_child as u32, 0)
        };
        if let Some(slot) = nodes.get_mut(dst_index) {
            *slot = node;
        }
    }
    Bvh {
        nodes,
        triangle_order,
        max_depth,
    }
}
