//! Textures integrated on the CPU: the light an emissive triangle with an emissive texture emits
//! is the texture's mean over the triangle (`triangle_emission`), found by stratified bilinear
//! lookups as the shaders sample it (camera paths see the texture itself).

use glam::Vec3;

use crate::scene::{Material, Scene, Texture, Triangle, Wrap};

/// The emission of emissive triangle `t` with `material`: the material's, times the mean of its
/// emissive texture over the triangle when it has one and `textured` (the atlas holds the
/// textures).
pub(super) fn triangle_emission(
    scene: &Scene,
    t: &Triangle,
    material: &Material,
    textured: bool,
) -> Vec3 {
    let coordinates = material.texture_coordinates.emissive;
    let uvs = match coordinates.set {
        0 => t.texcoords,
        _ => t.attributes.texcoords1,
    };
    match (material.textures.emissive, uvs) {
        (Some(i), Some(uvs)) if textured => {
            scene.textures.get(i).map_or(material.emission, |texture| {
                let uvs = uvs.map(|uv| coordinates.apply(uv));
                material.emission * mean_over_triangle(texture, uvs)
            })
        }
        _ => material.emission,
    }
}

/// Mean sRGB-decoded value of `texture` over a triangle with corner uvs `uvs`: n x n stratified
/// points uniform in area (the square-root map of sample_triangle_barycentrics) with a hashed
/// jitter in each stratum (a regular grid aliases with repeating textures), each looked up
/// bilinearly like shaders/lib/textures.glsl. n grows with the triangle's footprint in texels,
/// from 8 to 256.
fn mean_over_triangle(texture: &Texture, uvs: [glam::Vec2; 3]) -> Vec3 {
    let uv_area = 0.5 * (uvs[1] - uvs[0]).perp_dot(uvs[2] - uvs[0]).abs() as f64;
    let texels = uv_area * texture.width as f64 * texture.height as f64;
    let n = (texels.sqrt().ceil() as usize).clamp(8, 256);
    // splitmix64 finalizer (Steele et al. 2014) as a hash of the stratum index.
    let hash = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let unit = |bits: u64| (bits >> 40) as f32 / (1u64 << 24) as f32;
    let mut sum = glam::DVec3::ZERO;
    for i in 0..n {
        for j in 0..n {
            let h = hash((i * n + j) as u64);
            let s = ((i as f32 + unit(h)) / n as f32).sqrt();
            let (b1, b2) = (1.0 - s, (j as f32 + unit(hash(h))) / n as f32 * s);
            let uv = uvs[0] * (1.0 - b1 - b2) + uvs[1] * b1 + uvs[2] * b2;
            sum += bilinear_srgb(texture, uv).as_dvec3();
        }
    }
    (sum / (n * n) as f64).as_vec3()
}

/// The sRGB-decoded colour of `texture` at `uv`, bilinear between the four nearest texels after
/// wrapping, as shaders/lib/textures.glsl's `sample_texture` samples it
/// (tests/host_shader_agreement_device.rs holds the two together).
pub fn bilinear_srgb(texture: &Texture, uv: glam::Vec2) -> Vec3 {
    let (w, h) = (texture.width as i64, texture.height as i64);
    let reduce = |u: f32, wrap: Wrap| match wrap {
        Wrap::ClampToEdge => u.clamp(0.0, 1.0),
        Wrap::MirroredRepeat => u - 2.0 * (u * 0.5).floor(),
        Wrap::Repeat => u - u.floor(),
    };
    let index = |i: i64, size: i64, wrap: Wrap| match wrap {
        Wrap::ClampToEdge => i.clamp(0, size - 1),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * size);
            if m < size {
                m
            } else {
                2 * size - 1 - m
            }
        }
        Wrap::Repeat => i.rem_euclid(size),
    };
    let x = reduce(uv.x, texture.wrap_s) * w as f32 - 0.5;
    let y = reduce(uv.y, texture.wrap_t) * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let texel = |tx: i64, ty: i64| {
        let (tx, ty) = (index(tx, w, texture.wrap_s), index(ty, h, texture.wrap_t));
        let t = texture.texels[(ty * w + tx) as usize];
        let decode = |c: u8| {
            let c = c as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        Vec3::new(decode(t[0]), decode(t[1]), decode(t[2]))
    };
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
    let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
    top.lerp(bottom, fy)
}
