//! Unit vectors packed for the per-triangle buffers: shading normals (`GpuTriangleNormals`) and
//! tangents (`GpuTriangleTangents`) as octahedral 16-bit snorm pairs, with the decode that
//! shaders/lib/shading_normals.glsl does, in f64 for choosing the nearest rounding.

use glam::Vec3;

use crate::interface::*;

/// A unit vector as a `GpuTriangleNormals` word: its octahedral map (Cigolle, Donow, Evangelakos,
/// Mara, McGuire & Meyer 2014, "A Survey of Efficient Representations for Independent Unit
/// Vectors", JCGT 3(2), §3.1: onto the octahedron |x| + |y| + |z| = 1, the lower half folded over
/// the upper) as two 16-bit snorms, x in the low half; shaders/lib/shading_normals.glsl decodes
/// it. Of the four roundings of the two coordinates, the one whose decoded vector is nearest
/// (Cigolle et al.'s "precise" variant): within 5e-5 rad of `n`.
pub(super) fn pack_normal(n: Vec3) -> u32 {
    let n = n.as_dvec3().normalize();
    let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
    let l1 = n.x.abs() + n.y.abs() + n.z.abs();
    let (mut px, mut py) = (n.x / l1, n.y / l1);
    if n.z < 0.0 {
        (px, py) = ((1.0 - py.abs()) * sign(px), (1.0 - px.abs()) * sign(py));
    }
    let (qx, qy) = (px.clamp(-1.0, 1.0) * 32767.0, py.clamp(-1.0, 1.0) * 32767.0);
    let mut best = (f64::MAX, 0u32);
    for x in [qx.floor(), qx.ceil()] {
        for y in [qy.floor(), qy.ceil()] {
            let word = (x as i32 as u16 as u32) | ((y as i32 as u16 as u32) << 16);
            // The sine of the angle, in f64: the candidates differ by ~1e-5 rad.
            let error = octahedral_decode(snorm16(word), snorm16(word >> 16))
                .cross(n)
                .length();
            if error < best.0 {
                best = (error, word);
            }
        }
    }
    best.1
}

/// A triangle's corner tangents as `GpuTriangleTangents`: each direction as a `pack_normal`
/// word, the bitangent signs as bits (set: -1). A zero direction packs as +Z, which the shader's
/// Gram-Schmidt step then rejects or keeps as it would any tangent.
pub(super) fn pack_tangents(tangents: [glam::Vec4; 3]) -> GpuTriangleTangents {
    let direction = |k: usize| {
        let d = tangents[k].truncate().normalize_or_zero();
        pack_normal(if d == Vec3::ZERO { Vec3::Z } else { d })
    };
    let signs = (0..3).fold(0, |bits, k| bits | ((tangents[k].w < 0.0) as u32) << k);
    GpuTriangleTangents {
        tangent0: direction(0),
        tangent1: direction(1),
        tangent2: direction(2),
        signs,
    }
}

/// A 16-bit snorm (the low half of `bits`) as the shaders decode it.
fn snorm16(bits: u32) -> f64 {
    ((bits as u16 as i16) as f64 / 32767.0).max(-1.0)
}

/// The unit vector of octahedral coordinates (`px`, `py`), as shaders/lib/shading_normals.glsl
/// unfolds them.
fn octahedral_decode(px: f64, py: f64) -> glam::DVec3 {
    let mut n = glam::DVec3::new(px, py, 1.0 - px.abs() - py.abs());
    if n.z < 0.0 {
        let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
        n.x = (1.0 - py.abs()) * sign(px);
        n.y = (1.0 - px.abs()) * sign(py);
    }
    n.normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inverse of `pack_normal` (the shaders decode the same in f32).
    fn unpack_normal(word: u32) -> Vec3 {
        octahedral_decode(snorm16(word), snorm16(word >> 16)).as_vec3()
    }

    /// Octahedral normals (`pack_normal`, decoded as the shaders do): the largest angle to the
    /// packed vector over 20000 directions (a Fibonacci sphere, the axes and directions just off
    /// them, where the fold of the octahedron lies) stays within the bound the doc states.
    #[test]
    fn packed_normals_decode_within_their_bound() {
        let mut directions: Vec<Vec3> = Vec::new();
        let count = 20000;
        for i in 0..count {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let r = (1.0 - z * z).sqrt();
            directions.push(glam::DVec3::new(r * phi.cos(), r * phi.sin(), z).as_vec3());
        }
        for axis in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
            directions.push(axis);
            for off in [Vec3::X, Vec3::Y, Vec3::Z] {
                directions.push((axis + off * 1e-4).normalize());
                directions.push((axis - off * 1e-4).normalize());
            }
        }
        let worst = directions
            .iter()
            .map(|n| {
                let decoded = unpack_normal(pack_normal(*n)).as_dvec3();
                decoded.cross(n.as_dvec3()).length().asin()
            })
            .fold(0.0f64, f64::max);
        // Measured 4.2e-5.
        assert!(worst <= 5e-5, "worst decoded normal {worst:e} rad off");
        assert!(worst > 1e-5, "{worst:e}: the bound is loose");
    }
}
