use super::Triangle;
use crate::interface::BvhNode;
pub struct Bvh { pub nodes: Vec<BvhNode>, pub triangle_order: Vec<u32>, pub max_depth: u32 }
pub fn build(_triangles: &[Triangle]) -> Bvh { Bvh { nodes: vec![], triangle_order: vec![], max_depth: 0 } }
