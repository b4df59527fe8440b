//! Mesh primitives into triangles: a `Triangles` primitive (any other mode is an error naming it)
//! read and checked in the file's vertex order (posed vertices from `vertices.rs`, TEXCOORD_0
//! where its material samples a texture with it, TEXCOORD_1 and COLOR_0 from
//! `texture_coordinates.rs`, indices in range and a multiple of 3, tangents where the material
//! has a normal map from `tangents.rs`), then one world-space [`Triangle`] per corner triple, with
//! an object-space copy for re-posing when the file has animations. Normals go through the
//! cofactor matrix, a mirroring transform flips the vertex order back, and triangles with zero or
//! non-finite world-space area are skipped and counted.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::{Mode, Semantic};
use gltf::Accessor;

use super::texture_coordinates::{TexcoordUse, VertexAttributes};
use super::vertices::{self, PosedVertices};
use super::{named, tangents, Importer};
use crate::scene::motion::{normal_matrix, world_tangent, ObjectTriangle};
use crate::scene::{ImportStats, SceneError, Triangle};

/// A primitive's vertices read and checked, in the file's vertex order.
struct PrimitiveGeometry {
    /// Object space, or world space when skinned.
    positions: Vec<Vec3>,
    world_positions: Vec<Vec3>,
    /// With the NORMAL accessor's element name.
    normals: Option<(Vec<Vec3>, String)>,
    texcoords: Option<Vec<Vec2>>,
    attributes: VertexAttributes,
    /// Every triangle's three vertex indices.
    indices: Vec<u32>,
    /// Object-space tangents of each triangle's corners, where the material has a normal map.
    tangents: Option<Vec<[Vec4; 3]>>,
}

/// `{element} accessor {index} ({what})`, the way a primitive's accessors are named in errors.
fn accessor_element(element: &str, accessor: &Accessor, what: &str) -> String {
    format!("{element} accessor {} ({what})", accessor.index())
}

impl Importer<'_> {
    /// Appends the triangles of `primitive` (on the node `node` of the traversal's list) to
    /// `triangles`, and their object-space copies to `object_triangles` when the file has
    /// animations.
    pub(super) fn primitive(
        &self,
        mesh: &gltf::Mesh,
        primitive: &gltf::Primitive,
        (world_from_object, node, pose): (Mat4, u32, &vertices::VertexPose),
        (material, texcoord_use, normal_mapped): (u32, TexcoordUse, bool),
        out: (&mut Vec<Triangle>, &mut Vec<ObjectTriangle>),
        stats: &mut ImportStats,
    ) -> Result<(), SceneError> {
        let element = format!(
            "{} primitives[{}]",
            named("meshes", mesh.index(), mesh.name()),
            primitive.index()
        );
        if primitive.mode() != Mode::Triangles {
            return Err(self.err(
                &element,
                format!(
                    "mode {:?} is not supported (only Triangles)",
                    primitive.mode()
                ),
            ));
        }
        // Sparse and quantized (accessors.rs), morphed and skinned (vertices.rs); a skinned mesh
        // comes out in world space, its node's own transform ignored (glTF 2.0 §3.7.3).
        let posed = self.posed_vertices(primitive, &element, pose)?;
        let (world_from_object, node) = if posed.skinned {
            (Mat4::IDENTITY, vertices::WORLD_SPACE_NODE)
        } else {
            (world_from_object, node)
        };
        let uses = (&texcoord_use, normal_mapped);
        let geometry =
            self.primitive_geometry(primitive, &element, posed, world_from_object, uses)?;
        self.push_triangles(&geometry, (world_from_object, node, material), out, stats)
    }

    /// Everything `primitive` (named `element`) gives its triangles, checked: world positions
    /// finite, the TEXCOORD sets `texcoord_use` needs, indices, and tangents if `normal_mapped`.
    fn primitive_geometry(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        posed: PosedVertices,
        world_from_object: Mat4,
        (texcoord_use, normal_mapped): (&TexcoordUse, bool),
    ) -> Result<PrimitiveGeometry, SceneError> {
        let (positions, normals) = (posed.positions, posed.normals);
        let position_element = primitive
            .get(&Semantic::Positions)
            .map_or(element.to_string(), |a| {
                accessor_element(element, &a, "POSITION")
            });
        let world_positions: Vec<Vec3> = positions
            .iter()
            .map(|&p| world_from_object.transform_point3(p))
            .collect();
        if let Some(i) = world_positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(
                position_element,
                format!("vertex {i} is not finite in world space"),
            ));
        }
        let texcoords = self.texcoords0(primitive, element, texcoord_use.set0, positions.len())?;
        let attributes =
            self.vertex_attributes(primitive, positions.len(), texcoord_use, element)?;
        let indices =
            self.triangle_indices(primitive, element, &position_element, positions.len())?;

        // Tangents where the material has a normal map (tangents.rs).
        let tangents = match (normal_mapped, &texcoords) {
            (true, Some(uvs)) => Some(self.primitive_tangents(
                primitive,
                element,
                &tangents::PrimitiveVertices {
                    positions: &positions,
                    normals: normals.as_ref().map(|(n, _)| n.as_slice()),
                    texcoords: uvs,
                    indices: &indices,
                },
            )?),
            _ => None,
        };
        Ok(PrimitiveGeometry {
            positions,
            world_positions,
            normals,
            texcoords,
            attributes,
            indices,
            tangents,
        })
    }

    /// TEXCOORD_0, read only when the material samples a texture with it (`textured`, which
    /// then needs it).
    fn texcoords0(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        textured: bool,
        vertex_count: usize,
    ) -> Result<Option<Vec<Vec2>>, SceneError> {
        Ok(match primitive.get(&Semantic::TexCoords(0)) {
            Some(accessor) if textured => {
                let uv_element = accessor_element(element, &accessor, "TEXCOORD_0");
                let uvs = self.read_texcoords(&accessor, &uv_element, 0, vertex_count)?;
                if let Some(i) = uvs.iter().position(|uv| !uv.is_finite()) {
                    return Err(self.err(uv_element, format!("coordinate {i} is not finite")));
                }
                Some(uvs)
            }
            None if textured => {
                return Err(self.err(
                    element,
                    "its material samples textures, but it has no TEXCOORD_0 attribute",
                ))
            }
            _ => None,
        })
    }

    /// The primitive's indices, each below `vertex_count` and a multiple of 3 of them; without
    /// an indices accessor, the vertices in order (`position_element` names POSITION).
    fn triangle_indices(
        &self,
        primitive: &gltf::Primitive,
        element: &str,
        position_element: &str,
        vertex_count: usize,
    ) -> Result<Vec<u32>, SceneError> {
        let Some(accessor) = primitive.indices() else {
            if vertex_count % 3 != 0 {
                return Err(self.err(
                    position_element,
                    format!("has {vertex_count} vertices and no indices; not a multiple of 3"),
                ));
            }
            return Ok((0..vertex_count as u32).collect());
        };
        let index_element = accessor_element(element, &accessor, "indices");
        let indices = self.read_indices(&accessor, &index_element)?;
        if let Some((i, index)) = indices
            .iter()
            .enumerate()
            .find(|(_, &v)| v as usize >= vertex_count)
        {
            return Err(self.err(
                index_element,
                format!("index {i} is {index}, out of range for {vertex_count} vertices"),
            ));
        }
        if indices.len() % 3 != 0 {
            return Err(self.err(
                index_element,
                format!("has {} indices, not a multiple of 3", indices.len()),
            ));
        }
        Ok(indices)
    }

    /// One world-space triangle per corner triple of `g`, degenerate ones skipped and counted;
    /// the object-space copies only where something may move (a static file pays nothing).
    fn push_triangles(
        &self,
        g: &PrimitiveGeometry,
        (world_from_object, node, material): (Mat4, u32, u32),
        (triangles, object_triangles): (&mut Vec<Triangle>, &mut Vec<ObjectTriangle>),
        stats: &mut ImportStats,
    ) -> Result<(), SceneError> {
        // Normals through the cofactor matrix; a mirroring transform flips the vertex order back.
        let (normal_matrix, flip) = normal_matrix(world_from_object);
        let keep_object = self.document.animations().len() > 0;

        for (triangle_index, corner) in g.indices.chunks_exact(3).enumerate() {
            let &[i0, i1, i2] = corner else { continue };
            let mut order = [i0 as usize, i1 as usize, i2 as usize];
            if flip {
                order.swap(1, 2);
            }
            let vertex = |k: usize| g.world_positions.get(k).copied().unwrap_or(Vec3::NAN);
            let positions = order.map(vertex);
            if is_degenerate(positions) {
                stats.degenerate_triangles_skipped += 1;
                continue;
            }
            let shading_normals =
                self.world_normals(g.normals.as_ref(), normal_matrix, order, triangle_index)?;
            let corner_texcoords = g
                .texcoords
                .as_ref()
                .map(|uvs| order.map(|k| uvs.get(k).copied().unwrap_or(Vec2::ZERO)));
            let object_tangents = g.tangents.as_ref().and_then(|t| t.get(triangle_index));
            let corner_order = if flip { [0, 2, 1] } else { [0, 1, 2] };
            triangles.push(Triangle {
                positions,
                normals: shading_normals,
                texcoords: corner_texcoords,
                material,
                attributes: g.attributes.corners(order),
                tangents: object_tangents
                    .map(|t| corner_order.map(|k| world_tangent(world_from_object, t[k]))),
            });
            if keep_object {
                object_triangles.push(object_triangle(g, node, [i0, i1, i2], object_tangents));
            }
        }
        Ok(())
    }

    /// The world-space unit normals of the corners `order` (vertex indices) of triangle
    /// `triangle_index`, where the primitive has NORMAL; one zero or not finite is an error.
    fn world_normals(
        &self,
        normals: Option<&(Vec<Vec3>, String)>,
        normal_matrix: Mat3,
        order: [usize; 3],
        triangle_index: usize,
    ) -> Result<Option<[Vec3; 3]>, SceneError> {
        let Some((normals, normal_element)) = normals else {
            return Ok(None);
        };
        let world_normal = |k: usize| {
            let n = normals.get(k).copied().unwrap_or(Vec3::ZERO);
            (normal_matrix * n).normalize_or_zero()
        };
        let world = order.map(world_normal);
        if let Some(k) = world.iter().position(|n| *n == Vec3::ZERO) {
            return Err(self.err(
                normal_element,
                format!(
                    "normal of triangle {triangle_index} vertex {} is zero or not finite in \
                     world space",
                    order.get(k).copied().unwrap_or(0)
                ),
            ));
        }
        Ok(Some(world))
    }
}

/// The object-space copy of the triangle with the vertices `corners` (the file's order) of `g`,
/// for re-posing (motion.rs).
fn object_triangle(
    g: &PrimitiveGeometry,
    node: u32,
    corners: [u32; 3],
    tangents: Option<&[Vec4; 3]>,
) -> ObjectTriangle {
    let object_vertex = |k: usize| g.positions.get(k).copied().unwrap_or(Vec3::NAN);
    ObjectTriangle {
        node,
        positions: corners.map(|k| object_vertex(k as usize)),
        normals: g
            .normals
            .as_ref()
            .map(|(n, _)| corners.map(|k| n.get(k as usize).copied().unwrap_or(Vec3::ZERO))),
        texcoords: g
            .texcoords
            .as_ref()
            .map(|uvs| corners.map(|k| uvs.get(k as usize).copied().unwrap_or(Vec2::ZERO))),
        attributes: g.attributes.corners(corners.map(|k| k as usize)),
        tangents: tangents.copied(),
    }
}

/// Zero or non-finite area, including collinear vertices up to float rounding.
fn is_degenerate([p0, p1, p2]: [Vec3; 3]) -> bool {
    let (e1, e2) = (p1 - p0, p2 - p0);
    let twice_area = e1.cross(e2).length();
    !twice_area.is_finite() || twice_area <= 4.0 * f32::EPSILON * e1.length() * e2.length()
}
