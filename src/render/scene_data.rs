//! The scene flattened for the shaders, before upload (`SceneData`): triangles in BVH order and
//! the BVH image, materials and the texture atlas, lights with their power CDFs, the environment
//! map's sampling tables, the per-triangle attributes, and the fixed-point flux scale.

use glam::Vec3;

use crate::interface::*;
use crate::scene::{
    bvh, AlphaMode, Material, MaterialKind, Scene, Texture, TextureCoordinates, Wrap,
};

use super::RenderError;

/// Scene data flattened for the shaders, before upload.
pub struct SceneData {
    pub triangles: Vec<GpuTriangle>,
    pub nodes: Vec<BvhNode>,
    /// The BVH image, row by row (`BVH_TEXELS_ROW_SHIFT`): `triangles` then `nodes` as texels,
    /// zero-padded to whole rows.
    pub bvh_texels: Vec<[f32; 4]>,
    pub materials: Vec<GpuMaterial>,
    /// TEXCOORD_0 per triangle in BVH order, then TEXCOORD_1 per triangle where a material
    /// reads it; empty when no used material has a texture.
    pub triangle_uvs: Vec<GpuTriangleUv>,
    /// COLOR_0 per triangle in BVH order (white where a mesh has none); empty when no mesh has it.
    pub triangle_colors: Vec<GpuTriangleColors>,
    /// Shading normals per triangle in BVH order (the geometric normal where a triangle has no
    /// NORMAL); empty when the render does not interpolate them (`SceneData::build`).
    pub triangle_normals: Vec<GpuTriangleNormals>,
    /// Tangents per triangle in BVH order (zero where the material has no normal map); empty
    /// when no used material has one.
    pub triangle_tangents: Vec<GpuTriangleTangents>,
    /// Every texture's RGBA8 texels one after the other (R in the low byte); empty without
    /// textures.
    pub atlas_texels: Vec<u32>,
    pub lights: Vec<GpuLight>,
    /// Largest per-channel flux a photon can carry (`Le pi A / p_select`, `I 4 pi / p_select`, ...,
    /// times GLOSSY_FLUX_HEADROOM in scenes with glTF-BRDF materials); Russian roulette on max
    /// albedo never raises it.
    pub max_photon_flux: f32,
    pub total_power: f32,
    pub bvh_depth: u32,
    /// Wall time of the BVH build (`sppm info` prints it).
    pub bvh_build: std::time::Duration,
    /// `FrameConstants.scene_sphere`: centre and radius of the sphere around the scene bounds.
    pub scene_sphere: [f32; 4],
    /// `FrameConstants.environment`: radiance and (as bits) the environment's light index.
    pub environment: [f32; 4],
    /// `FrameConstants.environment_map`: width and height of the map (0 without one).
    pub environment_map: [u32; 4],
    /// `BINDING_ENVIRONMENT_TEXELS` and `BINDING_ENVIRONMENT_CDF` (empty without a map).
    pub environment_texels: Vec<[f32; 4]>,
    pub environment_cdf: Vec<f32>,
}

fn uint_bits(v: u32) -> f32 {
    f32::from_bits(v)
}

impl SceneData {
    /// The scene's data, with shading normals when it has some ([`Scene::has_shading_normals`]).
    pub fn new(scene: &Scene) -> Result<SceneData, RenderError> {
        SceneData::build(scene, scene.has_shading_normals())
    }

    /// The scene's data; `shading_normals`: fill `triangle_normals` (what
    /// `RenderPlan::shading_normals_compiled_in` says, so a moving scene keeps its buffer at
    /// every instant and `--all-features` has one to read) and leave the fixed-point headroom
    /// that the shading-normal ratios need.
    pub fn build(scene: &Scene, shading_normals: bool) -> Result<SceneData, RenderError> {
        let bvh_start = std::time::Instant::now();
        let bvh = bvh::build(&scene.triangles);
        let bvh_build = bvh_start.elapsed();
        // The traversal pushes only below nodes of two inner children, so `max_depth - 1`
        // entries suffice (bvh.rs).
        if bvh.max_depth.saturating_sub(1) > BVH_STACK_SIZE {
            return Err(RenderError::Scene(format!(
                "{}: BVH depth {} needs a traversal stack of {} entries, more than the {BVH_STACK_SIZE} \
                 the shaders have",
                scene.source.display(),
                bvh.max_depth,
                bvh.max_depth - 1
            )));
        }

        // Textures go into the atlas only when a triangle's material samples one.
        let textured = scene.triangles.iter().any(|t| {
            scene
                .materials
                .get(t.material as usize)
                .is_some_and(|m| m.textures.any())
        });
        let mut atlas_texels = Vec::new();
        let mut first_texels = Vec::with_capacity(scene.textures.len());
        if textured {
            for texture in &scene.textures {
                first_texels.push(atlas_texels.len() as u32);
                atlas_texels.extend(texture.texels.iter().map(|t| u32::from_le_bytes(*t)));
            }
        }
        let slot = |index: Option<usize>, srgb: bool, uv: TextureCoordinates| -> [u32; 4] {
            match (index, textured) {
                (Some(i), true) => match (scene.textures.get(i), first_texels.get(i)) {
                    (Some(t), Some(&first)) => texture_slot(t, first, srgb, uv.set),
                    _ => [0; 4],
                },
                _ => [0; 4],
            }
        };
        let materials: Vec<GpuMaterial> = scene
            .materials
            .iter()
            .map(|m| {
                let (kind, ior, roughness, metallic) = match m.kind {
                    MaterialKind::Lambert => (MATERIAL_LAMBERT, 1.0, 1.0, 0.0),
                    MaterialKind::Mirror => (MATERIAL_MIRROR, 1.0, 0.0, 1.0),
                    MaterialKind::Dielectric { ior } => (MATERIAL_DIELECTRIC, ior, 0.0, 0.0),
                    MaterialKind::MetallicRoughness {
                        metallic,
                        roughness,
                    } => (MATERIAL_METALLIC_ROUGHNESS, 1.5, roughness, metallic),
                    MaterialKind::RoughDielectric { ior, roughness } => {
                        (MATERIAL_ROUGH_DIELECTRIC, ior, roughness, 0.0)
                    }
                };
                GpuMaterial {
                    base_color_kind: [
                        m.base_color.x,
                        m.base_color.y,
                        m.base_color.z,
                        uint_bits(kind),
                    ],
                    emission_ior: [m.emission.x, m.emission.y, m.emission.z, ior],
                    roughness_metallic: [roughness, metallic, 0.0, 0.0],
                    base_color_texture: slot(
                        m.textures.base_color,
                        true,
                        m.texture_coordinates.base_color,
                    ),
                    metallic_roughness_texture: slot(
                        m.textures.metallic_roughness,
                        false,
                        m.texture_coordinates.metallic_roughness,
                    ),
                    emissive_texture: slot(
                        m.textures.emissive,
                        true,
                        m.texture_coordinates.emissive,
                    ),
                    // The normal map reads TEXCOORD_0 untransformed (its texCoord and
                    // KHR_texture_transform are approximated, `sppm info` says so).
                    normal_texture: slot(m.textures.normal, false, TextureCoordinates::default()),
                    absorption_normal_scale: [
                        m.absorption.x,
                        m.absorption.y,
                        m.absorption.z,
                        m.normal_scale,
                    ],
                    ..texture_coordinates_and_alpha(m)
                }
            })
            .collect();
        let mut triangle_uvs = Vec::new();
        let mut triangle_normals = Vec::new();
        let mut triangle_tangents = Vec::new();
        let normal_maps = textured && scene.has_normal_maps();

        // Lights: every emissive triangle (power pi A mean(Le)), point light (4 pi mean(I)), spot
        // light (mean(I) times its falloff's solid angle), directional light (pi r^2 mean(E))
        // and the environment (4 pi pi r^2 mean(L)), r the scene's bounding radius; photons and
        // NEE pick them in proportion to power. `flux_scales[i]`: a photon of light i carries
        // at most its peak channel times this over p_select (the fixed-point headroom).
        let mut lights = Vec::new();
        let mut powers = Vec::new();
        let mut flux_scales = Vec::new();
        let pi = std::f64::consts::PI;
        let (sphere_center, sphere_radius) = scene.bounding_sphere();
        let disc_area = pi * sphere_radius as f64 * sphere_radius as f64;
        let mut triangles = Vec::with_capacity(bvh.triangle_order.len());
        for &index in &bvh.triangle_order {
            let t = &scene.triangles[index as usize];
            let [p0, p1, p2] = t.positions;
            let (e1, e2) = (p1 - p0, p2 - p0);
            let material = &scene.materials[t.material as usize];
            let mut light_ref = 0u32;
            if material.is_emissive() {
                let area = t.area();
                // An emissive texture: the light emits its mean over the triangle (camera paths
                // see the texture itself).
                let coordinates = material.texture_coordinates.emissive;
                let uvs = match coordinates.set {
                    0 => t.texcoords,
                    _ => t.attributes.texcoords1,
                };
                let le = match (material.textures.emissive, uvs) {
                    (Some(i), Some(uvs)) if textured => {
                        scene.textures.get(i).map_or(material.emission, |texture| {
                            let uvs = uvs.map(|uv| coordinates.apply(uv));
                            material.emission * mean_over_triangle(texture, uvs)
                        })
                    }
                    _ => material.emission,
                };
                light_ref = lights.len() as u32 + 1;
                lights.push(GpuLight {
                    p0_kind: [p0.x, p0.y, p0.z, uint_bits(LIGHT_TRIANGLE)],
                    e1_area: [e1.x, e1.y, e1.z, area],
                    e2: [e2.x, e2.y, e2.z, 0.0],
                    emission: [le.x, le.y, le.z, 0.0],
                    selection: [0.0; 4],
                });
                powers.push(pi * area as f64 * mean(le) as f64);
                flux_scales.push(pi * area as f64);
            }
            if textured {
                let [a, b, c] = t.texcoords.unwrap_or_default();
                triangle_uvs.push(GpuTriangleUv {
                    uv0_uv1: [a.x, a.y, b.x, b.y],
                    uv2: [c.x, c.y, 0.0, 0.0],
                });
            }
            if shading_normals {
                // A corner without a usable NORMAL (none in the mesh, or one a pose collapsed)
                // takes the geometric normal.
                let ng = t.geometric_normal();
                let corner = |k: usize| {
                    let n = t.normals.map_or(Vec3::ZERO, |n| n[k].normalize_or_zero());
                    pack_normal(if n == Vec3::ZERO { ng } else { n })
                };
                triangle_normals.push(GpuTriangleNormals {
                    normal0: corner(0),
                    normal1: corner(1),
                    normal2: corner(2),
                });
            }
            if normal_maps {
                triangle_tangents.push(match t.tangents {
                    Some(tangents) if material.has_normal_map() => pack_tangents(tangents),
                    _ => GpuTriangleTangents::default(),
                });
            }
            triangles.push(GpuTriangle {
                p0: [p0.x, p0.y, p0.z, uint_bits(t.material)],
                e1: [e1.x, e1.y, e1.z, uint_bits(light_ref)],
                e2: [e2.x, e2.y, e2.z, 0.0],
            });
        }
        for light in &scene.point_lights {
            let (p, i) = (light.position, light.intensity);
            lights.push(GpuLight {
                p0_kind: [p.x, p.y, p.z, uint_bits(LIGHT_POINT)],
                e1_area: [0.0; 4],
                e2: [0.0; 4],
                emission: [i.x, i.y, i.z, 0.0],
                selection: [0.0; 4],
            });
            powers.push(4.0 * pi * mean(i) as f64);
            flux_scales.push(4.0 * pi);
        }
        for light in &scene.spot_lights {
            let (p, d, i) = (light.position, light.direction, light.intensity);
            let cos_outer = light.outer_cone_angle.cos();
            let (scale, offset) = light.falloff_scale_offset();
            lights.push(GpuLight {
                p0_kind: [p.x, p.y, p.z, uint_bits(LIGHT_SPOT)],
                e1_area: [d.x, d.y, d.z, cos_outer],
                e2: [scale, offset, 0.0, 0.0],
                emission: [i.x, i.y, i.z, 0.0],
                selection: [0.0; 4],
            });
            powers.push(light.falloff_solid_angle() * mean(i) as f64);
            // I att / pdf_w with att <= 1 and pdf_w = 1 / (2 pi (1 - cos_outer)).
            flux_scales.push(2.0 * pi * (1.0 - cos_outer as f64));
        }
        for light in &scene.directional_lights {
            let (d, e) = (light.direction, light.illuminance);
            lights.push(GpuLight {
                p0_kind: [d.x, d.y, d.z, uint_bits(LIGHT_DIRECTIONAL)],
                e1_area: [0.0; 4],
                e2: [0.0; 4],
                emission: [e.x, e.y, e.z, 0.0],
                selection: [0.0; 4],
            });
            powers.push(disc_area * mean(e) as f64);
            flux_scales.push(disc_area);
        }
        let mut environment = [0.0; 4];
        let mut environment_map = [0; 4];
        let mut environment_texels = Vec::new();
        let mut environment_cdf = Vec::new();
        if let Some(env) = &scene.environment {
            let l = env.radiance;
            environment = [l.x, l.y, l.z, uint_bits(lights.len() as u32)];
            lights.push(GpuLight {
                p0_kind: [0.0, 0.0, 0.0, uint_bits(LIGHT_ENVIRONMENT)],
                e1_area: [0.0; 4],
                e2: [0.0; 4],
                emission: [l.x, l.y, l.z, 0.0],
                selection: [0.0; 4],
            });
            match &env.map {
                None => {
                    powers.push(4.0 * pi * disc_area * mean(l) as f64);
                    flux_scales.push(4.0 * pi * disc_area);
                }
                Some(map) => {
                    let d = EnvironmentDistribution::new(map, l);
                    powers.push(disc_area * d.mean_radiance_integral);
                    // The texels carry the radiance: the flux bound is per unit emission.
                    flux_scales.push(disc_area * d.max_radiance_over_pdf);
                    if let Some(light) = lights.last_mut() {
                        light.emission = [1.0, 1.0, 1.0, 0.0];
                    }
                    environment_map = [map.width, map.height, 0, 0];
                    environment_texels = d.texels;
                    environment_cdf = d.cdf;
                }
            }
        }
        let total_power: f64 = powers.iter().sum();
        if lights.is_empty()
            || total_power.is_nan()
            || total_power <= 0.0
            || total_power.is_infinite()
        {
            return Err(RenderError::Scene(format!(
                "{}: the lights emit no power (total {total_power})",
                scene.source.display()
            )));
        }
        // Photons pick lights by power. With a sun or sky NEE picks them by half power, half
        // uniformly (a defensive mixture, Hesterberg 1995): power alone starves a lamp of NEE
        // samples next to a sun or sky, whose "power" grows with the scene's bounding disc
        // (pi r^2). Without one, power is the better guide (a weak light gets few samples).
        let infinite_lights = !scene.directional_lights.is_empty() || scene.environment.is_some();
        let light_count = lights.len() as f64;
        let nee_weights: Vec<f64> = powers
            .iter()
            .map(|p| match infinite_lights {
                true => 0.5 * p / total_power + 0.5 / light_count,
                false => *p,
            })
            .collect();
        let photon_cdf = fixed_point_cdf(&powers);
        let nee_cdf = fixed_point_cdf(&nee_weights);
        let mut max_photon_flux = 0.0f32;
        for (i, (light, flux_scale)) in lights.iter_mut().zip(&flux_scales).enumerate() {
            let ((start, p_select), (nee_start, nee_p)) = (photon_cdf[i], nee_cdf[i]);
            light.selection = [
                uint_bits(start),
                p_select as f32,
                uint_bits(nee_start),
                nee_p as f32,
            ];
            let peak = light.emission[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
            if p_select > 0.0 {
                max_photon_flux = max_photon_flux.max((peak * flux_scale / p_select) as f32);
            }
        }
        // Photon flux may grow up to GLOSSY_FLUX_HEADROOM x at glTF-BRDF bounces (photon_pass).
        let glossy = scene.triangles.iter().any(|t| {
            scene
                .materials
                .get(t.material as usize)
                .is_some_and(|m| matches!(m.kind, MaterialKind::MetallicRoughness { .. }))
        });
        if glossy {
            max_photon_flux *= GLOSSY_FLUX_HEADROOM as f32;
        }
        // Shading normals: the adjoint correction may raise a photon's flux up to the same cap
        // (photon_pass), and the gather weighs a photon by up to SHADING_RATIO_MAX
        // (photon_gather), so a worst-case pass sum keeps the headroom of
        // `fixed_point_scale_keeps_headroom_at_every_light_power`.
        if shading_normals {
            if !glossy {
                max_photon_flux *= GLOSSY_FLUX_HEADROOM as f32;
            }
            max_photon_flux *= SHADING_RATIO_MAX as f32;
        }
        if textured && reads_texcoord_set1(scene) {
            triangle_uvs.extend(bvh.triangle_order.iter().map(|&index| {
                let [a, b, c] = scene.triangles[index as usize]
                    .attributes
                    .texcoords1
                    .unwrap_or_default();
                GpuTriangleUv {
                    uv0_uv1: [a.x, a.y, b.x, b.y],
                    uv2: [c.x, c.y, 0.0, 0.0],
                }
            }));
        }
        let triangle_colors = triangle_colors(scene, &bvh.triangle_order);
        let bvh_texels = bvh_image_texels(&triangles, &bvh.nodes);
        let mut data = SceneData {
            triangles,
            nodes: bvh.nodes,
            bvh_texels,
            materials,
            triangle_uvs,
            triangle_colors,
            triangle_normals,
            triangle_tangents,
            atlas_texels,
            lights,
            max_photon_flux,
            total_power: total_power as f32,
            bvh_depth: bvh.max_depth,
            bvh_build,
            scene_sphere: [
                sphere_center.x,
                sphere_center.y,
                sphere_center.z,
                sphere_radius,
            ],
            environment,
            environment_map,
            environment_texels,
            environment_cdf,
        };
        if scene.motion.is_some() {
            data.pad_bvh_image(scene)?;
        }
        Ok(data)
    }

    /// A scene with motion is re-posed every iteration, and the rebuilt tree's node count varies:
    /// its BVH image is sized once for the most nodes a binary tree over its triangles can have.
    /// `scene` names the file in errors.
    pub fn pad_bvh_image(&mut self, scene: &Scene) -> Result<(), RenderError> {
        let capacity = bvh_texel_capacity(self.triangles.len());
        if self.bvh_texels.len() > capacity {
            return Err(RenderError::Scene(format!(
                "{}: the BVH has {} nodes for {} triangles, more than a binary tree can have",
                scene.source.display(),
                self.nodes.len(),
                self.triangles.len()
            )));
        }
        self.bvh_texels.resize(capacity, [0.0; 4]);
        Ok(())
    }
}

/// The KHR_texture_transform rows, TEXCOORD sets and alpha of `m` (the rest zero), as
/// `GpuMaterial` holds them; an emissive material is opaque (`AlphaMode`).
fn texture_coordinates_and_alpha(m: &Material) -> GpuMaterial {
    let rows = |c: TextureCoordinates| {
        let [[a, b, c0], [d, e, f]] = c.transform;
        ([a, b, c0, 0.0], [d, e, f, 0.0])
    };
    let coordinates = &m.texture_coordinates;
    let (base_color_uv_u, base_color_uv_v) = rows(coordinates.base_color);
    let (metallic_roughness_uv_u, metallic_roughness_uv_v) = rows(coordinates.metallic_roughness);
    let (emissive_uv_u, emissive_uv_v) = rows(coordinates.emissive);
    let (mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (ALPHA_MODE_OPAQUE, 0.0),
        AlphaMode::Mask { cutoff } => (ALPHA_MODE_MASK, cutoff),
        AlphaMode::Blend => (ALPHA_MODE_BLEND, 0.0),
    };
    GpuMaterial {
        alpha: [m.alpha, cutoff, uint_bits(mode), 0.0],
        base_color_uv_u,
        base_color_uv_v,
        metallic_roughness_uv_u,
        metallic_roughness_uv_v,
        emissive_uv_u,
        emissive_uv_v,
        ..GpuMaterial::default()
    }
}

/// Whether some triangle's material samples a texture with TEXCOORD_1.
fn reads_texcoord_set1(scene: &Scene) -> bool {
    scene.triangles.iter().any(|t| {
        scene.materials.get(t.material as usize).is_some_and(|m| {
            let (t, c) = (&m.textures, &m.texture_coordinates);
            (t.base_color.is_some() && c.base_color.set == 1)
                || (t.metallic_roughness.is_some() && c.metallic_roughness.set == 1)
                || (t.emissive.is_some() && c.emissive.set == 1)
        })
    })
}

/// COLOR_0 of every triangle in `order` (BVH order), white where a mesh has none; empty when
/// no triangle has COLOR_0.
fn triangle_colors(scene: &Scene, order: &[u32]) -> Vec<GpuTriangleColors> {
    if scene
        .triangles
        .iter()
        .all(|t| t.attributes.colors.is_none())
    {
        return Vec::new();
    }
    order
        .iter()
        .map(|&index| {
            let colors = scene.triangles[index as usize].attributes.colors;
            let [c0, c1, c2] = colors.unwrap_or([glam::Vec4::ONE; 3]).map(|c| c.to_array());
            GpuTriangleColors {
                color0: c0,
                color1: c1,
                color2: c2,
            }
        })
        .collect()
}

/// A unit vector as a `GpuTriangleNormals` word: its octahedral map (Cigolle, Donow, Evangelakos,
/// Mara, McGuire & Meyer 2014, "A Survey of Efficient Representations for Independent Unit
/// Vectors", JCGT 3(2), §3.1: onto the octahedron |x| + |y| + |z| = 1, the lower half folded over
/// the upper) as two 16-bit snorms, x in the low half; shaders/lib/shading_normals.glsl decodes
/// it. Of the four roundings of the two coordinates, the one whose decoded vector is nearest
/// (Cigolle et al.'s "precise" variant): within 5e-5 rad of `n`.
fn pack_normal(n: Vec3) -> u32 {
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
fn pack_tangents(tangents: [glam::Vec4; 3]) -> GpuTriangleTangents {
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

fn snorm16(bits: u32) -> f64 {
    ((bits as u16 as i16) as f64 / 32767.0).max(-1.0)
}

fn octahedral_decode(px: f64, py: f64) -> glam::DVec3 {
    let mut n = glam::DVec3::new(px, py, 1.0 - px.abs() - py.abs());
    if n.z < 0.0 {
        let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
        n.x = (1.0 - py.abs()) * sign(px);
        n.y = (1.0 - px.abs()) * sign(py);
    }
    n.normalize()
}

/// Texels of the BVH image for `triangles` triangles and the most inner nodes a binary tree with
/// at most that many leaves has (`triangles - 1`, and one node for a single leaf), in whole rows.
pub fn bvh_texel_capacity(triangles: usize) -> usize {
    let nodes = triangles.saturating_sub(1).max(1);
    let texels = triangles * BVH_TRIANGLE_TEXELS as usize + nodes * BVH_NODE_TEXELS as usize;
    let width = BVH_TEXELS_WIDTH as usize;
    texels.div_ceil(width).max(1) * width
}

/// A CDF over `weights` in 0.32 fixed point: per entry (start, probability), the probability
/// being exactly the width of the entry's interval, so a pdf used in weights and flux is the
/// probability with which 32 random bits pick the entry.
fn fixed_point_cdf(weights: &[f64]) -> Vec<(u32, f64)> {
    let total: f64 = weights.iter().sum();
    let mut below = 0.0f64;
    weights
        .iter()
        .map(|w| {
            let start = ((below / total) * 4294967296.0).round().min(4294967295.0) as u64;
            below += w;
            let end = ((below / total) * 4294967296.0).round().min(4294967296.0) as u64;
            (
                start as u32,
                end.saturating_sub(start) as f64 / 4294967296.0,
            )
        })
        .collect()
}

/// Importance sampling of an equirectangular environment map by luminance * sin(theta)
/// (pbrt-v4 ImageInfiniteLight's piecewise-constant 2D distribution, in the map's own layout).
struct EnvironmentDistribution {
    /// rgb: radiance times strength; a: pdf over the unit square, `w_ij W H / sum(w)`.
    texels: Vec<[f32; 4]>,
    /// Each row's inclusive CDF over its columns, then the inclusive marginal CDF over rows.
    cdf: Vec<f32>,
    /// Integral over the sphere of the channel mean of the radiance (texel solid angles exact).
    mean_radiance_integral: f64,
    /// Bound on max-channel(L(w)) / pdf_w(w) over the map: the photon flux headroom.
    max_radiance_over_pdf: f64,
}

impl EnvironmentDistribution {
    fn new(map: &crate::scene::EnvironmentMap, strength: Vec3) -> EnvironmentDistribution {
        let pi = std::f64::consts::PI;
        let (w, h) = (map.width as usize, map.height as usize);
        let theta = |row: f64| pi * row / h as f64;
        let mut texels = Vec::with_capacity(w * h);
        let mut weights = Vec::with_capacity(w * h);
        let mut mean_radiance_integral = 0.0;
        for (row, texel_row) in map.texels.chunks(w).enumerate() {
            let (t0, t1) = (theta(row as f64), theta(row as f64 + 1.0));
            let sin_centre = theta(row as f64 + 0.5).sin();
            let solid_angle = 2.0 * pi / w as f64 * (t0.cos() - t1.cos());
            for t in texel_row {
                let l = Vec3::from(*t) * strength;
                texels.push([l.x, l.y, l.z, 0.0]);
                // Rec. 709 luminance.
                let luminance = 0.2126 * l.x as f64 + 0.7152 * l.y as f64 + 0.0722 * l.z as f64;
                weights.push(luminance * sin_centre);
                mean_radiance_integral += mean(l) as f64 * solid_angle;
            }
        }
        let total: f64 = weights.iter().sum();
        let mut cdf = Vec::with_capacity(w * h + h);
        let mut row_sums = Vec::with_capacity(h);
        for row in weights.chunks(w) {
            let sum: f64 = row.iter().sum();
            let mut below = 0.0;
            for (i, weight) in row.iter().enumerate() {
                below += weight;
                // A row without weight is never chosen; its CDF is uniform to stay well formed.
                cdf.push(if sum > 0.0 {
                    (below / sum) as f32
                } else {
                    (i + 1) as f32 / w as f32
                });
            }
            if let Some(last) = cdf.last_mut() {
                *last = 1.0;
            }
            row_sums.push(sum);
        }
        let mut below = 0.0;
        for sum in &row_sums {
            below += sum;
            cdf.push(if total > 0.0 {
                (below / total) as f32
            } else {
                0.0
            });
        }
        if total > 0.0 {
            if let Some(last) = cdf.last_mut() {
                *last = 1.0;
            }
        }
        // pdf_w = pdf_uv / (2 pi^2 sin(theta)); inside a texel sin(theta) is at most its value at
        // the edge nearer the equator (1 if the texel spans it).
        let mut max_radiance_over_pdf = 0.0f64;
        for (i, (texel, weight)) in texels.iter_mut().zip(&weights).enumerate() {
            let pdf_uv = if total > 0.0 {
                weight * (w * h) as f64 / total
            } else {
                0.0
            };
            texel[3] = pdf_uv as f32;
            if pdf_uv > 0.0 {
                let row = (i / w) as f64;
                let sin_max = if (theta(row)..=theta(row + 1.0)).contains(&(pi / 2.0)) {
                    1.0
                } else {
                    theta(row).sin().max(theta(row + 1.0).sin())
                };
                let peak = texel[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
                max_radiance_over_pdf =
                    max_radiance_over_pdf.max(peak * 2.0 * pi * pi * sin_max / pdf_uv);
            }
        }
        EnvironmentDistribution {
            texels,
            cdf,
            mean_radiance_integral,
            max_radiance_over_pdf,
        }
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

fn bilinear_srgb(texture: &Texture, uv: glam::Vec2) -> Vec3 {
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

/// A texture's GpuMaterial slot: (first texel, width, height, wrap and sRGB bits).
/// A texture's `GpuMaterial` slot; `set`: the TEXCOORD set it reads (`TEXTURE_SET1_BIT`).
fn texture_slot(texture: &Texture, first_texel: u32, srgb: bool, set: u32) -> [u32; 4] {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => TEXTURE_WRAP_REPEAT,
        Wrap::ClampToEdge => TEXTURE_WRAP_CLAMP,
        Wrap::MirroredRepeat => TEXTURE_WRAP_MIRROR,
    };
    let bits = wrap(texture.wrap_s)
        | wrap(texture.wrap_t) << 8
        | if srgb { TEXTURE_SRGB_BIT } else { 0 }
        | if set == 1 { TEXTURE_SET1_BIT } else { 0 };
    [first_texel, texture.width, texture.height, bits]
}

fn mean(v: Vec3) -> f32 {
    (v.x + v.y + v.z) / 3.0
}

/// Fixed-point scale for Phi (lib/fixed_point.glsl). One contribution is
/// `beta_vp * albedo/pi * flux <= beta_max / pi * max_photon_flux`; with the scale
/// `2^32 / max_photon_flux` it stays below 2^32 * beta_max / pi, so a 64-bit sum holds more than
/// 2^31 contributions even for beta_max = 2.25 (one refraction into glass): more photons than
/// any pass can deliver to one pixel (M is itself a 32-bit counter). The resolution is
/// `max_photon_flux / 2^32` per unit, 2.3e-10 of the brightest photon. A glTF-BRDF visible point
/// has f_r up to D V ~ 1 / (4 pi alpha^2) near normal incidence, about 8 at the smallest alpha a
/// visible point takes (CAMERA_SPECULAR_ALPHA = 0.1): 25x albedo/pi, still 10^8 contributions
/// per pixel and pass.
pub fn flux_to_fixed_scale(max_photon_flux: f32) -> f32 {
    (4294967296.0f64 / max_photon_flux.max(f32::MIN_POSITIVE) as f64).min(f32::MAX as f64 / 16.0)
        as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::EnvironmentMap;

    /// The headroom argument of `flux_to_fixed_scale`, checked over the light powers a scene can
    /// have: the brightest photon is 2^32 units at any power from 1e-24 to 1e36 (so the integer
    /// sums, hence the images, scale exactly linearly with the lights), and a worst-case pass sum
    /// (2^24 contributions of the brightest photon at beta = 2.25 and f_r = 50 at a glossy visible
    /// point) stays below 2^64.
    #[test]
    fn fixed_point_scale_keeps_headroom_at_every_light_power() {
        let two_32 = 4294967296.0f64;
        for exponent in -24..=36 {
            let max_flux = 10f32.powi(exponent);
            let scale = flux_to_fixed_scale(max_flux);
            assert!(
                scale.is_finite() && scale > 0.0,
                "scale {scale} at {max_flux:e}"
            );
            let brightest = max_flux as f64 * scale as f64;
            assert!(
                (brightest / two_32 - 1.0).abs() < 1e-6,
                "max flux {max_flux:e}: the brightest photon is {brightest} units"
            );
            let worst_pass = (1u64 << 24) as f64 * brightest * 2.25 * 50.0;
            assert!(
                worst_pass < 18446744073709551616.0,
                "{worst_pass:e} overflows 64 bits"
            );
        }
    }

    fn map(width: u32, height: u32, texel: impl Fn(u32, u32) -> [f32; 3]) -> EnvironmentMap {
        let texels = (0..height)
            .flat_map(|row| (0..width).map(move |column| (column, row)))
            .map(|(column, row)| texel(column, row))
            .collect();
        EnvironmentMap {
            width,
            height,
            texels,
        }
    }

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

    /// The pdf over the unit square integrates to 1, the CDFs rise to 1, and a constant map
    /// integrates to 4 pi L over the sphere.
    #[test]
    fn environment_distribution_is_normalised() {
        let m = map(8, 5, |c, r| [0.1 * c as f32, 0.2, 0.05 * r as f32]);
        let d = EnvironmentDistribution::new(&m, Vec3::splat(2.0));
        let integral: f64 = d.texels.iter().map(|t| t[3] as f64).sum::<f64>() / 40.0;
        assert!(
            (integral - 1.0).abs() < 1e-5,
            "pdf integrates to {integral}"
        );
        for row in d.cdf[..40].chunks(8).chain([&d.cdf[40..]]) {
            assert!(row.windows(2).all(|w| w[0] <= w[1]), "{row:?}");
            assert_eq!(row.last(), Some(&1.0));
        }
        let constant = EnvironmentDistribution::new(&map(6, 4, |_, _| [0.5; 3]), Vec3::ONE);
        let expected = 4.0 * std::f64::consts::PI * 0.5;
        assert!((constant.mean_radiance_integral - expected).abs() < 1e-6 * expected);
    }

    /// The photon-flux bound holds for every direction: L / pdf_w, with pdf_w = pdf_uv /
    /// (2 pi^2 sin(theta)), never exceeds it (checked on a fine grid of theta in every row).
    #[test]
    fn environment_flux_bound_covers_every_direction() {
        let m = map(4, 6, |c, r| {
            if (c, r) == (1, 0) {
                [30.0, 0.1, 0.1]
            } else {
                [0.2, 0.3 + 0.1 * r as f32, 0.1 * c as f32]
            }
        });
        let d = EnvironmentDistribution::new(&m, Vec3::ONE);
        let pi = std::f64::consts::PI;
        let mut worst = 0.0f64;
        for (i, t) in d.texels.iter().enumerate() {
            let row = (i / 4) as f64;
            for k in 0..=100 {
                let theta = pi * (row + k as f64 / 100.0) / 6.0;
                let pdf_w = t[3] as f64 / (2.0 * pi * pi * theta.sin());
                let peak = t[..3].iter().cloned().fold(0.0f32, f32::max) as f64;
                if pdf_w > 0.0 && pdf_w.is_finite() {
                    worst = worst.max(peak / pdf_w);
                }
            }
        }
        assert!(
            worst <= d.max_radiance_over_pdf * (1.0 + 1e-6),
            "{worst} > bound {}",
            d.max_radiance_over_pdf
        );
        assert!(
            worst >= 0.9 * d.max_radiance_over_pdf,
            "bound {} is loose",
            d.max_radiance_over_pdf
        );
    }
}
