//! Binary BVH over the scene triangles, in the layout the shaders traverse.
//!
//! Built with obvhs (PLOC, reinsertion, leaf collapse; no spatial splits, so every triangle is in
//! exactly one leaf) and repacked depth-first into [`BvhNode`]s that hold both children's bounds
//! (as in Aila and Laine 2009, "Understanding the Efficiency of Ray Traversal on GPUs": the child
//! boxes live in the parent, so one node fetch serves both slab tests). Node 0 is the root; an
//! inner child usually follows its parent; leaves are child slots with a triangle range, and the
//! ranges of two sibling leaves are adjacent in the reordered triangle list.

use std::time::Duration;

use glam::Vec3A;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use obvhs::BvhBuildParams;

use super::Triangle;
use crate::interface::{BvhChild, BvhNode};

pub struct Bvh {
    /// Node 0 is the root. A child slot with `count == 0` is an inner node (`index` is its node);
    /// otherwise a leaf of triangles `index .. index + count` of the reordered list. When the whole
    /// tree is one leaf (a few triangles), node 0 has that leaf in both slots. Empty when there
    /// are no triangles.
    pub nodes: Vec<BvhNode>,
    /// The reordered list is `reordered[i] = triangles[triangle_order[i]]`; every input triangle
    /// appears exactly once.
    pub triangle_order: Vec<u32>,
    /// Nodes on the longest path from the root (1 when node 0 has only leaves, 0 when empty). The
    /// traversal pushes at most one child per node on its path, so a stack of `max_depth - 1`
    /// entries suffices.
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

/// obvhs build settings: its medium preset, without spatial splits (each triangle must be in
/// exactly one leaf), and a node visit costing twice a triangle test rather than three times when
/// leaves are collapsed: trace_ray's node and triangle steps are steps of one loop sharing its
/// loads, so they cost about the same. On cornell that takes a photon ray from 5.2 node and 6.8
/// triangle steps to 6.6 and 3.1 (1.0 gives 6.8 and 2.6, and no faster a pass).
pub fn build_params() -> BvhBuildParams {
    BvhBuildParams {
        pre_split: false,
        collapse_traversal_cost: 2.0,
        ..BvhBuildParams::medium_build()
    }
}

pub fn build(triangles: &[Triangle]) -> Bvh {
    build_with(triangles, build_params())
}

/// [`build`] with other obvhs settings; `params.pre_split` must be false.
pub fn build_with(triangles: &[Triangle], params: BvhBuildParams) -> Bvh {
    debug_assert!(
        !params.pre_split,
        "spatial splits would duplicate triangles"
    );
    if triangles.is_empty() {
        return Bvh {
            nodes: Vec::new(),
            triangle_order: Vec::new(),
            max_depth: 0,
        };
    }
    repack(&build_obvhs(triangles, params).0)
}

/// The obvhs tree over `triangles` (its leaves index `primitive_indices`, which index
/// `triangles`), with the triangles in obvhs form for CPU ray casts (`Triangle::intersect`).
pub fn build_obvhs(
    triangles: &[Triangle],
    params: BvhBuildParams,
) -> (Bvh2, Vec<obvhs::triangle::Triangle>) {
    let tris: Vec<obvhs::triangle::Triangle> = triangles
        .iter()
        .map(|t| obvhs::triangle::Triangle {
            v0: Vec3A::from(t.positions[0]),
            v1: Vec3A::from(t.positions[1]),
            v2: Vec3A::from(t.positions[2]),
        })
        .collect();
    let mut build_time = Duration::ZERO;
    let bvh2 = build_bvh2_from_tris(&tris, params, &mut build_time);
    (bvh2, tris)
}

/// Depth-first copy of the reachable obvhs nodes: every inner obvhs node becomes a [`BvhNode`]
/// holding its two children's bounds, and leaf ranges are mapped through `primitive_indices` so
/// that leaves index the reordered triangle list directly.
fn repack(bvh2: &Bvh2) -> Bvh {
    let mut nodes: Vec<BvhNode> = Vec::new();
    let mut triangle_order = Vec::with_capacity(bvh2.primitive_indices.len());
    let mut max_depth = 0;
    let Some(root) = bvh2.nodes.first() else {
        return Bvh {
            nodes,
            triangle_order,
            max_depth,
        };
    };
    // Leaves append their triangles to the reordered list in depth-first order, left subtree
    // first (the order of the earlier one-node-per-leaf layout, so triangle and light indices do
    // not change); the two leaves of one node are visited one after the other, so their ranges are
    // adjacent.
    let leaf = |src: &Bvh2Node, triangle_order: &mut Vec<u32>| {
        let first = src.first_index as usize;
        let prims = bvh2
            .primitive_indices
            .get(first..first + src.prim_count as usize)
            .unwrap_or_default();
        debug_assert!(!prims.is_empty(), "obvhs leaf without primitives");
        let index = triangle_order.len() as u32;
        triangle_order.extend_from_slice(prims);
        child(src, index, prims.len() as u32)
    };
    if root.is_leaf() {
        let only = leaf(root, &mut triangle_order);
        nodes.push(BvhNode {
            children: [only, only],
        });
        max_depth = 1;
    } else {
        // (obvhs node, the BvhNode and child slot that point at it, depth of its BvhNode)
        let mut stack = vec![(0usize, None::<(usize, usize)>, 1u32)];
        let mut visited = 0;
        while let Some((src_index, parent, depth)) = stack.pop() {
            // A well-formed tree visits each obvhs node once; stop rather than loop forever.
            visited += 1;
            let (Some(src), true) = (bvh2.nodes.get(src_index), visited <= bvh2.nodes.len()) else {
                debug_assert!(false, "malformed obvhs tree at node {src_index}");
                break;
            };
            let slot = if src.is_leaf() {
                leaf(src, &mut triangle_order)
            } else {
                let index = nodes.len();
                nodes.push(BvhNode::default());
                max_depth = max_depth.max(depth);
                // Right child pushed first: the left subtree is laid out (and its leaves listed)
                // first.
                let first_child = src.first_index as usize;
                for side in [1, 0] {
                    stack.push((first_child + side, Some((index, side)), depth + 1));
                }
                child(src, index as u32, 0)
            };
            if let Some((p, side)) = parent {
                if let Some(node) = nodes.get_mut(p) {
                    node.children[side] = slot;
                }
            }
        }
    }
    Bvh {
        nodes,
        triangle_order,
        max_depth,
    }
}

fn child(src: &Bvh2Node, index: u32, count: u32) -> BvhChild {
    let aabb = src.aabb();
    BvhChild {
        aabb_min: aabb.min.to_array(),
        index,
        aabb_max: aabb.max.to_array(),
        count,
    }
}
