//! What the host and the shaders both compute, held together on the same inputs (one definition
//! each side, a test between them): the camera ray (`sppm::render::camera_ray` against
//! lib/camera.glsl, pinhole and thin lens), the ray epsilon (the light probe's against
//! lib/trace.glsl) and bilinear texture filtering (`bilinear_srgb`, which integrates emissive
//! textures, against lib/textures.glsl, in every wrap mode), photon emission (the light probe's
//! `emit` against lib/photon_emission.glsl, every light kind) and the photon-flux bound (the
//! host's `max_photon_flux` and `flux_to_fixed_scale` against the flux the shader emits), and
//! the closest hit of a ray (a brute-force search against lib/trace.glsl's BVH traversal). Each
//! comparison has a negative control that the same check catches. The GPU statistics update has
//! its own test, tests/progressive_update_device.rs. Device tier.

mod common;

use common::kernel::{run_kernel_with_bvh, KernelBuffer};
use glam::{Vec2, Vec3};
use sppm::gpu::GpuContext;
use sppm::interface::*;
use sppm::render::light_probe::{emit, probe_lights_of, ray_epsilon, ProbeLight};
use sppm::render::{bilinear_srgb, camera_ray, flux_to_fixed_scale, Renderer, SceneData};
use sppm::scene::{MaterialKind, Scene, Wrap};

/// shaders/tests/agreement_test.comp's functions and its vec4s per case.
const CAMERA_RAY: u32 = 0;
const RAY_EPSILON: u32 = 1;
const TEXTURE: u32 = 2;
const EMISSION: u32 = 3;
const TRACE: u32 = 4;
const INPUTS: usize = 3;
const OUTPUTS: usize = 3;

/// The scene buffers agreement_test.comp reads (each bound, empty where a function reads none).
#[derive(Default)]
struct SceneBuffers<'a> {
    atlas: &'a [u32],
    lights: &'a [GpuLight],
    environment_texels: &'a [[f32; 4]],
    environment_cdf: &'a [f32],
    // What trace_ray reads: the BVH image, and for the alpha test the triangles, materials,
    // texture coordinates and vertex colours.
    bvh_texels: &'a [[f32; 4]],
    triangles: &'a [GpuTriangle],
    materials: &'a [GpuMaterial],
    triangle_uvs: &'a [GpuTriangleUv],
    triangle_colors: &'a [GpuTriangleColors],
}

impl<'a> SceneBuffers<'a> {
    fn of(data: &'a SceneData) -> SceneBuffers<'a> {
        SceneBuffers {
            atlas: &data.atlas_texels,
            lights: &data.lights,
            environment_texels: &data.environment_texels,
            environment_cdf: &data.environment_cdf,
            bvh_texels: &data.bvh_texels,
            triangles: &data.triangles,
            materials: &data.materials,
            triangle_uvs: &data.triangle_uvs,
            triangle_colors: &data.triangle_colors,
        }
    }
}

/// Runs agreement_test.comp's `function` over `cases` (INPUTS vec4s each) with `frame` and
/// `scene` bound, specialized by `spec`; OUTPUTS vec4s a case.
fn run_kernel(
    ctx: &GpuContext,
    function: u32,
    frame: &FrameConstants,
    spec: &[(u32, u32)],
    scene: &SceneBuffers,
    cases: &[[[f32; 4]; INPUTS]],
) -> Vec<[[f32; 4]; OUTPUTS]> {
    let inputs: Vec<[f32; 4]> = cases.iter().flatten().copied().collect();
    let outputs = vec![[0.0f32; 4]; cases.len() * OUTPUTS];
    let buffers = [
        KernelBuffer {
            binding: BINDING_FRAME,
            name: "agreement frame",
            bytes: bytemuck::bytes_of(frame),
        },
        KernelBuffer {
            binding: BINDING_ERROR_OUTPUT,
            name: "agreement inputs",
            bytes: bytemuck::cast_slice(&inputs),
        },
        KernelBuffer {
            binding: BINDING_OUTPUT,
            name: "agreement outputs",
            bytes: bytemuck::cast_slice(&outputs),
        },
        KernelBuffer {
            binding: BINDING_TEXTURE_ATLAS,
            name: "agreement atlas",
            bytes: bytemuck::cast_slice(scene.atlas),
        },
        KernelBuffer {
            binding: BINDING_LIGHTS,
            name: "agreement lights",
            bytes: bytemuck::cast_slice(scene.lights),
        },
        KernelBuffer {
            binding: BINDING_ENVIRONMENT_TEXELS,
            name: "agreement environment texels",
            bytes: bytemuck::cast_slice(scene.environment_texels),
        },
        KernelBuffer {
            binding: BINDING_ENVIRONMENT_CDF,
            name: "agreement environment cdf",
            bytes: bytemuck::cast_slice(scene.environment_cdf),
        },
        KernelBuffer {
            binding: BINDING_TRIANGLES,
            name: "agreement triangles",
            bytes: bytemuck::cast_slice(scene.triangles),
        },
        KernelBuffer {
            binding: BINDING_MATERIALS,
            name: "agreement materials",
            bytes: bytemuck::cast_slice(scene.materials),
        },
        KernelBuffer {
            binding: BINDING_TEXCOORDS,
            name: "agreement texcoords",
            bytes: bytemuck::cast_slice(scene.triangle_uvs),
        },
        KernelBuffer {
            binding: BINDING_VERTEX_COLORS,
            name: "agreement vertex colors",
            bytes: bytemuck::cast_slice(scene.triangle_colors),
        },
    ];
    let push = PushConstants {
        phase: function,
        emitted_lo: cases.len() as u32,
        ..PushConstants::default()
    };
    let after = run_kernel_with_bvh(
        ctx,
        ("agreement_test", sppm::shaders::AGREEMENT_TEST),
        spec,
        &buffers,
        scene.bvh_texels,
        &push,
        cases.len() as u32,
    );
    bytemuck::cast_slice::<u8, [f32; 4]>(&after[2])
        .chunks(OUTPUTS)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

fn v3(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// Film points over [-1, 1]^2 (corners and centre included) with lens samples over [0, 1)^2
/// (the centre, where the concentric map's special case is, included).
fn camera_cases() -> Vec<[[f32; 4]; INPUTS]> {
    let steps = [0.0, 0.13, 0.5, 0.77, 0.999];
    let mut cases = Vec::new();
    for (i, &fx) in steps.iter().enumerate() {
        for &fy in &steps {
            for &(lx, ly) in &[(0.5, 0.5), (0.1, 0.9), (0.97, 0.3), (steps[i], 0.6)] {
                let ndc = [2.0 * fx - 1.0, 1.0 - 2.0 * fy];
                cases.push([[ndc[0], ndc[1], lx, ly], [0.0; 4], [0.0; 4]]);
            }
        }
    }
    cases
}

/// The largest distance between the host's and the GPU's origins and directions over `cases`,
/// the host taking `host_lens` for its thin-lens switch.
fn camera_ray_gap(
    frame: &FrameConstants,
    host_lens: bool,
    cases: &[[[f32; 4]; INPUTS]],
    gpu: &[[[f32; 4]; OUTPUTS]],
) -> (f32, f32) {
    let mut gap = (0.0f32, 0.0f32);
    for (case, [origin, dir, _]) in cases.iter().zip(gpu) {
        let [x, y, lx, ly] = case[0];
        let (o, d) = camera_ray(frame, host_lens, Vec2::new(x, y), Vec2::new(lx, ly));
        gap.0 = gap.0.max(o.distance(v3(*origin)));
        gap.1 = gap.1.max(d.distance(v3(*dir)));
    }
    gap
}

#[test]
fn camera_rays_match_the_shader_with_a_pinhole_and_a_thin_lens() {
    let Some(ctx) = common::device() else { return };
    for (name, lens) in [("cornell", false), ("depth-of-field", true)] {
        let scene = common::load(name);
        let renderer = Renderer::new(&ctx, &scene, common::settings(16, 12, 1024)).expect(name);
        assert_eq!(renderer.plan.lens.is_some(), lens, "{name}'s lens");
        let frame = *renderer.frame_constants();
        drop(renderer);
        let cases = camera_cases();
        let spec = [(SPEC_HAS_LENS, lens as u32)];
        let gpu = run_kernel(&ctx, CAMERA_RAY, &frame, &spec, &Default::default(), &cases);
        let scale = v3(frame.camera_origin).abs().max_element().max(1.0);
        let (origin_gap, dir_gap) = camera_ray_gap(&frame, lens, &cases, &gpu);
        eprintln!("{name}: origins within {origin_gap:e} m, directions within {dir_gap:e}");
        // lavapipe agrees to about 1e-7; 1e-5 leaves room for a GPU's looser sin and cos on the
        // lens disc.
        assert!(
            origin_gap <= 1e-5 * scale && dir_gap <= 1e-5,
            "{name}: host and shader camera rays differ by {origin_gap} m, {dir_gap}"
        );
        if !lens {
            // The analytic tests' f64 pinhole (tests/common/analytic.rs) is the same camera.
            let mut worst = 0.0f64;
            for case in &cases {
                let [x, y, ..] = case[0];
                let film = (0.5 * (x as f64 + 1.0), 0.5 * (1.0 - y as f64));
                let (o, d) = common::analytic::pinhole_ray(&scene, 16, 12, film.0, film.1);
                let (ho, hd) = camera_ray(&frame, false, Vec2::new(x, y), Vec2::ZERO);
                worst = worst.max(o.distance(ho.as_dvec3()) + d.distance(hd.as_dvec3()));
            }
            assert!(worst <= 1e-6, "the analytic pinhole differs by {worst}");
        }
        if lens {
            // Negative control: the host's pinhole against the shader's lens is caught.
            let (origin_gap, _) = camera_ray_gap(&frame, false, &cases, &gpu);
            assert!(
                origin_gap > 1e-3,
                "a pinhole and a 6 cm aperture gave the same origins ({origin_gap})"
            );
        }
    }
    common::assert_no_validation_messages(&ctx);
}

#[test]
fn ray_epsilons_match_the_shader_at_every_scale() {
    let Some(ctx) = common::device() else { return };
    let mut triangles = Vec::new();
    let mut cases = Vec::new();
    for (k, scale) in [1e-4f32, 1e-2, 1.0, 37.0, 1e4, 1e7].into_iter().enumerate() {
        for j in 0..8 {
            let t = (k * 8 + j) as f32;
            let corners = [
                Vec3::new(t.sin(), (2.0 * t).cos(), 0.5 * t.sin()) * scale,
                Vec3::new(1.0 + t.cos(), 0.25 * t, -1.0) * scale,
                Vec3::new(-0.5, t.sin() - 2.0, 0.75 * t.cos()) * scale,
            ];
            let [a, b, c] = corners.map(|p| [p.x, p.y, p.z, 0.0]);
            triangles.push(corners);
            cases.push([a, b, c]);
        }
    }
    let gpu = run_kernel(
        &ctx,
        RAY_EPSILON,
        &FrameConstants::default(),
        &[],
        &Default::default(),
        &cases,
    );
    let mut worst = 0.0f32;
    for (corners, [out, ..]) in triangles.iter().zip(&gpu) {
        let host = ray_epsilon(corners);
        let relative = (host - out[0]).abs() / host;
        worst = worst.max(relative);
        // Negative control: an epsilon of twice the size is caught by the same check.
        assert!((2.0 * host - out[0]).abs() / host > 0.5);
    }
    eprintln!("ray epsilons within {worst:e} relative");
    // The shader rebuilds corners 1 and 2 as p0 + (p - p0): one rounding each.
    assert!(
        worst <= 2.0 * f32::EPSILON,
        "host and shader ray epsilons differ by {worst} relative"
    );
    common::assert_no_validation_messages(&ctx);
}

/// uvs over [-1.5, 2.5]^2, so every wrap mode folds some of them, and the texel centres and
/// edges of a `width x height` texture inside [0, 1].
fn texture_uvs(width: u32, height: u32) -> Vec<Vec2> {
    let mut uvs: Vec<Vec2> = (0..400)
        .map(|i| {
            let t = i as f32;
            Vec2::new(
                -1.5 + 4.0 * (t * 0.618_034).fract(),
                -1.5 + 4.0 * (t * 0.754_878).fract(),
            )
        })
        .collect();
    for k in 0..=8 {
        let f = k as f32 / 8.0;
        uvs.push(Vec2::new(f, 0.5 / height as f32));
        uvs.push(Vec2::new(0.5 / width as f32, f));
    }
    uvs
}

/// The textured sphere's base-colour texture of the textured-environment scene with its wrap
/// set to `wrap` both ways: the scene and the GpuMaterial index that samples it.
fn textured_scene(wrap: Wrap) -> (Scene, usize, usize) {
    let mut scene = common::load("textured-environment");
    let (material, texture) = scene
        .materials
        .iter()
        .enumerate()
        .find_map(|(i, m)| m.textures.base_color.map(|t| (i, t)))
        .expect("a base-colour texture");
    scene.textures[texture].wrap_s = wrap;
    scene.textures[texture].wrap_t = wrap;
    (scene, material, texture)
}

#[test]
fn bilinear_texture_lookups_match_the_shader_in_every_wrap_mode() {
    let Some(ctx) = common::device() else { return };
    for wrap in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
        let (scene, material, texture) = textured_scene(wrap);
        let data = SceneData::new(&scene).expect("scene data");
        let slot = data.materials[material].base_color_texture;
        let image = &scene.textures[texture];
        assert_eq!([slot.width, slot.height], [image.width, image.height]);
        let slot = [slot.first_texel, slot.width, slot.height, slot.wrap_srgb];
        let uvs = texture_uvs(image.width, image.height);
        let cases: Vec<[[f32; 4]; INPUTS]> = uvs
            .iter()
            .map(|uv| [slot.map(f32::from_bits), [uv.x, uv.y, 0.0, 0.0], [0.0; 4]])
            .collect();
        let gpu = run_kernel(
            &ctx,
            TEXTURE,
            &FrameConstants::default(),
            &[],
            &SceneBuffers::of(&data),
            &cases,
        );
        let gap = |texture: &sppm::scene::Texture| {
            uvs.iter()
                .zip(&gpu)
                .map(|(uv, [out, ..])| bilinear_srgb(texture, *uv).distance(v3(*out)))
                .fold(0.0f32, f32::max)
        };
        let worst = gap(image);
        eprintln!("{wrap:?}: texels within {worst:e}");
        // lavapipe agrees to about 3e-7; 1e-5 leaves room for a GPU's looser pow in the sRGB
        // decode.
        assert!(
            worst <= 1e-5,
            "{wrap:?}: host and shader texels differ by {worst}"
        );
        // Negative control: the host in another wrap mode is caught outside [0, 1].
        let mut other = image.clone();
        (other.wrap_s, other.wrap_t) = match wrap {
            Wrap::Repeat => (Wrap::MirroredRepeat, Wrap::MirroredRepeat),
            _ => (Wrap::Repeat, Wrap::Repeat),
        };
        assert!(gap(&other) > 1e-2, "{wrap:?} and {:?} agree", other.wrap_s);
    }
    common::assert_no_validation_messages(&ctx);
}

/// The bundled scenes whose lights are, together, every kind: emissive triangles (cornell), a
/// point (plane-point), a spot (caustic), a sun with a constant sky (depth-of-field, where the
/// photons pick between two lights) and a sky map (textured-environment).
const LIGHT_SCENES: [&str; 5] = [
    "cornell",
    "plane-point",
    "caustic",
    "depth-of-field",
    "textured-environment",
];

/// Bundled scene `name` without what raises the host's flux bound above the emitted flux (glTF
/// BRDFs turned Lambert; no shading normals or normal maps): its `max_photon_flux` is then the
/// largest flux a light emits. The lights are untouched.
fn emission_only(name: &str) -> Scene {
    let mut scene = common::load(name);
    for m in &mut scene.materials {
        if matches!(m.kind, MaterialKind::MetallicRoughness { .. }) {
            m.kind = MaterialKind::Lambert;
        }
        m.textures.normal = None;
    }
    for t in &mut scene.triangles {
        t.normals = None;
        t.tangents = None;
    }
    scene
}

/// The frame constants and specialization of a render of `scene`, and its scene data.
fn emission_setup(ctx: &GpuContext, scene: &Scene) -> (FrameConstants, Vec<(u32, u32)>, SceneData) {
    let renderer = Renderer::new(ctx, scene, common::settings(16, 12, 1024)).expect("renderer");
    let frame = *renderer.frame_constants();
    // The kernel runner sets the workgroup size.
    let spec = (renderer.plan.specialization().into_iter())
        .filter(|(id, _)| *id != SPEC_WORKGROUP_SIZE)
        .collect();
    drop(renderer);
    (frame, spec, SceneData::new(scene).expect("scene data"))
}

/// EMISSION cases: light `light` with each (u_pos, u_dir) of `samples`.
fn emission_cases(light: usize, samples: &[[f32; 4]]) -> Vec<[[f32; 4]; INPUTS]> {
    let light = f32::from_bits(light as u32);
    samples
        .iter()
        .map(|u| [[light, 0.0, 0.0, 0.0], *u, [0.0; 4]])
        .collect()
}

/// (u_pos, u_dir) over [0, 1)^4, corners included.
fn emission_samples() -> Vec<[f32; 4]> {
    let steps = [0.0, 0.13, 0.5, 0.77, 0.999];
    let mut samples = Vec::new();
    for a in steps {
        for b in steps {
            for c in steps {
                for d in steps {
                    samples.push([a, b, c, d]);
                }
            }
        }
    }
    samples
}

/// The probe's emitter for the GPU's light `light` (the probe lists emissive triangles in the
/// scene's order, the GPU in the BVH's).
fn probe_light<'p>(light: &GpuLight, probe: &'p [ProbeLight]) -> &'p ProbeLight {
    probe
        .iter()
        .find(|p| match (light.kind, p) {
            (LIGHT_TRIANGLE, ProbeLight::Triangle([p0, p1, p2])) => {
                *p0 == v3(light.position)
                    && *p1 - *p0 == v3(light.edge1)
                    && *p2 - *p0 == v3(light.edge2)
            }
            (LIGHT_POINT, ProbeLight::Point(p)) => *p == v3(light.position),
            (LIGHT_SPOT, ProbeLight::Spot(p, ..)) => *p == v3(light.position),
            (LIGHT_DIRECTIONAL, ProbeLight::Directional(d)) => *d == v3(light.direction),
            (LIGHT_ENVIRONMENT, ProbeLight::Environment) => true,
            _ => false,
        })
        .expect("the probe emits from every light the GPU does")
}

/// How far the probe's emission from `light` is from the GPU's photons `gpu` of `samples`:
/// the largest origin gap over `origin_unit` (for a sky map, whose directions the two draw
/// differently, the gaps in distance along and across the direction from the sphere's centre),
/// the largest direction gap (point, spot, sun and constant sky, whose directions the two draw
/// alike: `same_directions`), and the number of samples the probe emits nothing for or, from a
/// triangle, emits toward the other side than the GPU.
fn emission_gap(
    light: &ProbeLight,
    samples: &[[f32; 4]],
    gpu: &[[[f32; 4]; OUTPUTS]],
    (center, radius): (Vec3, f32),
    same_directions: bool,
    origin_unit: f32,
) -> (f32, f32, usize) {
    let map_sky =
        (matches!(light, ProbeLight::Environment) && !same_directions).then_some((center, radius));
    let mut gap = (0.0f32, 0.0f32, 0usize);
    for (u, [origin, dir, _]) in samples.iter().zip(gpu) {
        let Some((o, d)) = emit(light, *u, center, radius) else {
            gap.2 += 1;
            continue;
        };
        gap.0 = gap.0.max(match map_sky {
            // The directions differ: the same disc, the same distance out from the centre.
            Some((center, _)) => {
                let (g, dir) = (v3(*origin) - center, v3(*dir));
                let (p, along_p, along_g) = (o - center, (o - center).dot(d), g.dot(dir));
                let lateral = |v: Vec3, along: f32, d: Vec3| (v - d * along).length();
                (along_p - along_g)
                    .abs()
                    .max((lateral(p, along_p, d) - lateral(g, along_g, dir)).abs())
                    / origin_unit
            }
            None => o.distance(v3(*origin)) / origin_unit,
        });
        if same_directions {
            gap.1 = gap.1.max(d.distance(v3(*dir)));
        } else if let ProbeLight::Triangle([p0, p1, p2]) = light {
            let n = (*p1 - *p0).cross(*p2 - *p0);
            if n.dot(d) <= 0.0 || n.dot(v3(*dir)) <= 0.0 {
                gap.2 += 1;
            }
        }
    }
    gap
}

/// The light probe's rays (src/render/light_probe.rs `emit`, on the GPU's scene sphere, which
/// holds every punctual light, so it emits as the photons do rather than aimed at the triangles)
/// start where lib/photon_emission.glsl's photons start, for the same samples: the same point off
/// the same side of an emissive triangle, the same point of the same disc for the sun and sky,
/// and the same direction from a point, spot, sun or constant sky.
#[test]
fn the_light_probe_emits_as_the_photons_do_for_every_light_kind() {
    let Some(ctx) = common::device() else { return };
    let samples = emission_samples();
    // Samples with u_pos and u_dir each turned about their diagonal: the negative control.
    let swapped: Vec<[f32; 4]> = samples.iter().map(|u| [u[1], u[0], u[3], u[2]]).collect();
    let mut kinds = std::collections::BTreeSet::new();
    for name in LIGHT_SCENES {
        let scene = emission_only(name);
        let (frame, spec, data) = emission_setup(&ctx, &scene);
        let probe = probe_lights_of(&scene);
        assert_eq!(probe.len(), data.lights.len(), "{name}: lights");
        let sphere = (data.scene_sphere_centre, data.scene_sphere_radius);
        let scale = sphere.0.abs().max_element() + sphere.1;
        for (i, light) in data.lights.iter().enumerate() {
            let cases = emission_cases(i, &samples);
            let gpu = run_kernel(
                &ctx,
                EMISSION,
                &frame,
                &spec,
                &SceneBuffers::of(&data),
                &cases,
            );
            let probe_light = probe_light(light, &probe);
            let map = light.kind == LIGHT_ENVIRONMENT && data.environment_map_size[0] > 0;
            let same_directions = light.kind != LIGHT_TRIANGLE && !map;
            // Origins in units of the triangle's ray epsilon (the offset that puts them on its
            // front), else of the scene's coordinate magnitude.
            let (unit, tolerance) = match probe_light {
                ProbeLight::Triangle(corners) => (ray_epsilon(corners), 0.25),
                _ => (scale, 1e-5),
            };
            let (origin_gap, dir_gap, misses) =
                emission_gap(probe_light, &samples, &gpu, sphere, same_directions, unit);
            eprintln!(
                "{name} light {i} (kind {}): origins within {origin_gap:e} (unit {unit:e}), \
                 directions within {dir_gap:e}, {misses} misses",
                light.kind
            );
            // lavapipe agrees to about 1e-7 (origins: 0.02 of a ray epsilon); the bounds leave
            // room for a GPU's looser sin, cos and sqrt.
            assert!(
                origin_gap <= tolerance && dir_gap <= 1e-5 && misses == 0,
                "{name} light {i}: the probe's emission differs from the photons' by \
                 {origin_gap} (origin), {dir_gap} (direction), {misses} samples"
            );
            // Negative controls: the same check catches the probe drawing from other samples,
            // and from a triangle wound the other way or a spot of a wider cone.
            let (o, d, m) =
                emission_gap(probe_light, &swapped, &gpu, sphere, same_directions, unit);
            eprintln!("  swapped samples: {o:e}, {d:e}, {m} misses");
            assert!(
                o > tolerance || d > 1e-5 || m > 0,
                "{name} light {i}: swapped samples gave the same emission ({o}, {d}, {m})"
            );
            let perturbed = match *probe_light {
                ProbeLight::Triangle([p0, p1, p2]) => Some(ProbeLight::Triangle([p0, p2, p1])),
                ProbeLight::Spot(p, axis, cos_outer) => {
                    Some(ProbeLight::Spot(p, axis, (cos_outer.acos() * 1.1).cos()))
                }
                _ => None,
            };
            if let Some(perturbed) = perturbed {
                let (o, d, m) =
                    emission_gap(&perturbed, &samples, &gpu, sphere, same_directions, unit);
                eprintln!("  perturbed light: {o:e}, {d:e}, {m} misses");
                assert!(
                    o > tolerance || d > 1e-5 || m > 0,
                    "{name} light {i}: a perturbed light gave the same emission ({o}, {d}, {m})"
                );
            }
            kinds.insert((light.kind, map));
        }
    }
    assert_eq!(kinds.len(), 6, "every light kind and both skies: {kinds:?}");
    common::assert_no_validation_messages(&ctx);
}

/// u_dir over a 128 x 128 grid of cell centres, u_pos fixed (the flux depends on u_dir alone).
fn flux_samples() -> Vec<[f32; 4]> {
    let n = 128;
    let mut samples = Vec::with_capacity(n * n);
    for j in 0..n {
        for k in 0..n {
            let (a, b) = ((j as f32 + 0.5) / n as f32, (k as f32 + 0.5) / n as f32);
            samples.push([0.37, 0.61, a, b]);
        }
    }
    samples
}

/// Samples that reach every texel of a sky map with weight, near each edge and in the middle
/// (the sky's bound takes sin(theta) at the edge nearer the equator, and its brightest texel for
/// L / pdf may be one the importance sampling rarely picks): u_dir inside the texel's interval of
/// the marginal CDF over rows and of its row's CDF over columns (`SceneData::environment_cdf`).
fn sky_texel_samples(data: &SceneData) -> Vec<[f32; 4]> {
    let [w, h] = data.environment_map_size.map(|n| n as usize);
    let cdf = &data.environment_cdf;
    let interval = |first: usize, i: usize| {
        let lo = if i > 0 { cdf[first + i - 1] } else { 0.0 };
        (lo, cdf[first + i])
    };
    let mut samples = Vec::new();
    for row in 0..h {
        let (v_lo, v_hi) = interval(w * h, row);
        for column in 0..w {
            let (u_lo, u_hi) = interval(row * w, column);
            if v_hi <= v_lo || u_hi <= u_lo {
                continue;
            }
            for fv in [0.001, 0.5, 0.999] {
                for fu in [0.001, 0.5, 0.999] {
                    let a = v_lo + fv * (v_hi - v_lo);
                    let b = u_lo + fu * (u_hi - u_lo);
                    samples.push([0.37, 0.61, a, b]);
                }
            }
        }
    }
    samples
}

/// The brightest channel of any photon the GPU emits from the lights of `data` (its lights
/// buffer's emission, the sky's texels and the frame's sky radiance scaled by `gain`, 1 for the
/// scene as it is) over `samples`,
/// and the sum over lights of p_select times the mean of the channel mean: the expected flux of
/// one photon, which the lights' total power is.
fn emitted_flux(
    ctx: &GpuContext,
    (frame, spec, data): (&FrameConstants, &[(u32, u32)], &SceneData),
    samples: &[[f32; 4]],
    gain: f32,
) -> (f32, f64) {
    let mut lights = data.lights.clone();
    for l in &mut lights {
        for c in &mut l.emission[..3] {
            *c *= gain;
        }
    }
    let mut texels = data.environment_texels.clone();
    for t in &mut texels {
        for c in &mut t[..3] {
            *c *= gain;
        }
    }
    let buffers = SceneBuffers {
        lights: &lights,
        environment_texels: &texels,
        ..SceneBuffers::of(data)
    };
    // A constant sky's radiance is read from the frame.
    let mut frame = *frame;
    for c in &mut frame.environment_radiance[..3] {
        *c *= gain;
    }
    let frame = &frame;
    let (mut brightest, mut expected) = (0.0f32, 0.0f64);
    for (i, light) in lights.iter().enumerate() {
        let gpu = run_kernel(
            ctx,
            EMISSION,
            frame,
            spec,
            &buffers,
            &emission_cases(i, samples),
        );
        let mut sum = 0.0f64;
        for [_, _, flux] in &gpu {
            brightest = brightest.max(flux[0].max(flux[1]).max(flux[2]));
            sum += (flux[0] as f64 + flux[1] as f64 + flux[2] as f64) / 3.0;
        }
        expected += light.photon_pdf as f64 * sum / gpu.len() as f64;
    }
    (brightest, expected)
}

/// `scene` with only its lights of one kind (emissive triangles, point, spot or directional
/// lights, the sky), one variant per kind it has.
fn single_kind_variants(scene: &Scene) -> Vec<(&'static str, Scene)> {
    let bare = |keep: &str| {
        let mut s = scene.clone();
        if keep != "triangles" {
            for m in &mut s.materials {
                m.emission = Vec3::ZERO;
            }
        }
        if keep != "point" {
            s.point_lights.clear();
        }
        if keep != "spot" {
            s.spot_lights.clear();
        }
        if keep != "directional" {
            s.directional_lights.clear();
        }
        if keep != "sky" {
            s.environment = None;
        }
        s
    };
    let present = [
        ("triangles", scene.materials.iter().any(|m| m.is_emissive())),
        ("point", !scene.point_lights.is_empty()),
        ("spot", !scene.spot_lights.is_empty()),
        ("directional", !scene.directional_lights.is_empty()),
        ("sky", scene.environment.is_some()),
    ];
    present
        .into_iter()
        .filter(|(_, has)| *has)
        .map(|(kind, _)| (kind, bare(kind)))
        .collect()
}

/// The host's bound on a photon's flux (`SceneData::max_photon_flux`, here with no bounce
/// headroom) is the largest flux lib/photon_emission.glsl emits, for each light kind alone and
/// for the scene's lights together (where p_select divides it); the fixed-point scale the frame
/// takes from it (`flux_to_fixed_scale`) puts the brightest photon at 2^32 units; and the lights'
/// total power (`total_light_power`) is the photons' expected flux.
#[test]
fn photon_flux_bound_and_fixed_point_scale_match_the_emitted_flux() {
    let Some(ctx) = common::device() else { return };
    let samples = flux_samples();
    for name in LIGHT_SCENES {
        let scene = emission_only(name);
        let (frame, spec, data) = emission_setup(&ctx, &scene);
        let map = data.environment_map_size[0] > 0;
        // A sky map's bound takes sin(theta) at the texel edge nearer the equator; the samples
        // come within 0.1% of a texel's height of it.
        let tight = if map { 0.99 } else { 1.0 - 1e-5 };
        let mut variants = vec![("all", scene.clone())];
        variants.extend(single_kind_variants(&scene));
        for (kind, variant) in &variants {
            let data = SceneData::new(variant).expect("scene data");
            let frame = FrameConstants {
                scene_sphere_centre: [
                    data.scene_sphere_centre.x,
                    data.scene_sphere_centre.y,
                    data.scene_sphere_centre.z,
                    0.0,
                ],
                scene_sphere_radius: data.scene_sphere_radius,
                light_count: data.lights.len() as u32,
                environment_light: data.environment_light,
                environment_map_width: data.environment_map_size[0],
                environment_map_height: data.environment_map_size[1],
                ..frame
            };
            let run = (&frame, spec.as_slice(), &data);
            let sky_samples = sky_texel_samples(&data);
            let brightest_of = |gain: f32| {
                let (b, expected) = emitted_flux(&ctx, run, &samples, gain);
                let sky = match sky_samples.is_empty() {
                    true => 0.0,
                    false => emitted_flux(&ctx, run, &sky_samples, gain).0,
                };
                (b.max(sky), expected)
            };
            let (brightest, expected) = brightest_of(1.0);
            let ratio = brightest / data.max_photon_flux;
            let power_gap = (expected / data.total_power as f64 - 1.0).abs();
            eprintln!(
                "{name} ({kind}): brightest photon {ratio} of the bound, expected flux within \
                 {power_gap:e} of the power"
            );
            assert!(
                ratio <= 1.0 + 1e-5 && ratio >= tight,
                "{name} ({kind}): the brightest photon is {ratio} of the host's bound"
            );
            // The cell-centre grid integrates exactly what is constant over the light, to 1.3e-5
            // a spot's falloff, to 1.6e-3 a sky map's L / pdf.
            let power_tolerance = if map { 5e-3 } else { 1e-4 };
            assert!(
                power_gap <= power_tolerance,
                "{name} ({kind}): the photons' expected flux is {expected}, the lights' power {}",
                data.total_power
            );
            // The render's fixed-point scale is the host's from this bound (the variant "all"
            // is the scene the renderer was made for): the brightest photon, as store_photon
            // scales it, is 2^32 units.
            let units =
                |brightest: f32| brightest as f64 * frame.flux_to_fixed as f64 / 2f64.powi(32);
            if *kind == "all" {
                assert_eq!(
                    frame.flux_to_fixed,
                    flux_to_fixed_scale(data.max_photon_flux),
                    "{name}"
                );
                eprintln!(
                    "{name}: the brightest photon is {} x 2^32 fixed-point units",
                    units(brightest)
                );
                assert!(
                    units(brightest) <= 1.0 + 1e-5 && units(brightest) >= tight as f64,
                    "{name}: the brightest photon is {} x 2^32 units",
                    units(brightest)
                );
            }
            // Negative controls: the same checks catch lights 1% brighter, or half as bright,
            // on the GPU than the host bounded and weighed.
            for gain in [1.01, 0.5] {
                let (b, expected) = brightest_of(gain);
                let r = b / data.max_photon_flux;
                eprintln!(
                    "  lights x{gain}: brightest {r} of the bound, {} x 2^32 units, power gap {:e}",
                    units(b),
                    (expected / data.total_power as f64 - 1.0).abs()
                );
                assert!(
                    r > 1.0 + 1e-5 || r < tight,
                    "{name} ({kind}): lights {gain}x as bright passed the bound ({r})"
                );
                let u = units(b);
                assert!(
                    *kind != "all" || u > 1.0 + 1e-5 || u < tight as f64,
                    "{name}: lights {gain}x as bright passed the fixed-point scale ({u})"
                );
                if gain == 0.5 {
                    let gap = (expected / data.total_power as f64 - 1.0).abs();
                    assert!(
                        gap > power_tolerance,
                        "{name} ({kind}): half the power passed"
                    );
                }
            }
        }
    }
    common::assert_no_validation_messages(&ctx);
}

/// Where a ray meets `triangle` in (0, t_max), by Moeller-Trumbore as lib/trace.glsl writes it.
fn triangle_hit(triangle: &GpuTriangle, origin: Vec3, dir: Vec3, t_max: f32) -> Option<f32> {
    let corner_edges = (
        Vec3::from(triangle.p0),
        Vec3::from(triangle.e1),
        Vec3::from(triangle.e2),
    );
    common::moller_trumbore(corner_edges, origin, dir, t_max)
}

/// The closest hit of a ray among `triangles` (BVH order) in (0, t_max), leaving out triangle
/// `without`: (t, triangle).
fn brute_force_hit(
    triangles: &[GpuTriangle],
    (origin, dir, t_max): (Vec3, Vec3, f32),
    without: Option<u32>,
) -> Option<(f32, u32)> {
    let mut best = None;
    let mut t_best = t_max;
    for (index, triangle) in triangles.iter().enumerate() {
        if Some(index as u32) == without {
            continue;
        }
        if let Some(t) = triangle_hit(triangle, origin, dir, t_best) {
            t_best = t;
            best = Some((t, index as u32));
        }
    }
    best
}

/// Rays from the camera, from points in and around the scene bounds and from just off the
/// surfaces (as a path's next ray leaves them), in directions spread over the sphere, each with
/// no limit and with a limit inside the scene.
fn trace_rays(scene: &Scene) -> Vec<(Vec3, Vec3, f32)> {
    let size = scene.bounds_max - scene.bounds_min;
    let camera = scene.camera.world_from_camera.w_axis.truncate();
    let mut rays = Vec::new();
    for k in 0..1500u32 {
        // A Fibonacci spiral of directions and a low-discrepancy lattice of origins.
        let z = 1.0 - 2.0 * (k as f32 + 0.5) / 1500.0;
        let phi = k as f32 * 2.399_963;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let dir = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        let lattice = Vec3::new(
            (k as f32 * 0.618_034).fract(),
            (k as f32 * 0.754_878).fract(),
            (k as f32 * 0.569_840).fract(),
        );
        let origin = match k % 3 {
            0 => camera,
            1 => scene.bounds_min - 0.1 * size + 1.2 * size * lattice,
            _ => {
                // A point of a triangle, 1e-4 of the scene's size off it on the ray's side.
                let t = &scene.triangles[(k as usize * 7919) % scene.triangles.len()];
                let [p0, p1, p2] = t.positions;
                let (u, v) = (lattice.x, lattice.y * (1.0 - lattice.x));
                let n = (p1 - p0).cross(p2 - p0).normalize_or_zero();
                let side = if n.dot(dir) >= 0.0 { 1.0 } else { -1.0 };
                p0 + u * (p1 - p0) + v * (p2 - p0) + n * (side * 1e-4 * size.length())
            }
        };
        let t_max = if k % 5 == 0 {
            0.3 * size.length()
        } else {
            f32::MAX
        };
        rays.push((origin, dir, t_max));
    }
    rays
}

/// trace_ray (the BVH traversal) finds what a brute-force search over every triangle finds: the
/// same closest distance, and a hit or none alike for shadow rays (any hit), on scenes from one
/// box to thousands of sphere triangles, mirrors and glass. The negative control: the same check
/// catches a search that misses the one triangle hit.
#[test]
fn ray_casts_find_the_closest_hit_of_a_brute_force_search() {
    let Some(ctx) = common::device() else { return };
    for name in [
        "cornell",
        "cornell-spheres",
        "furnace",
        "glass-cube-light",
        "mirror",
        "caustic",
    ] {
        let scene = common::load(name);
        let (frame, spec, data) = emission_setup(&ctx, &scene);
        let rays = trace_rays(&scene);
        let case = |(origin, dir, t_max): (Vec3, Vec3, f32), any_hit: bool| {
            [
                [origin.x, origin.y, origin.z, t_max],
                [dir.x, dir.y, dir.z, if any_hit { 1.0 } else { 0.0 }],
                [0.0; 4],
            ]
        };
        let cases: Vec<_> = (rays.iter().map(|&r| case(r, false)))
            .chain(rays.iter().map(|&r| case(r, true)))
            .collect();
        let gpu = run_kernel(&ctx, TRACE, &frame, &spec, &SceneBuffers::of(&data), &cases);
        let (closest, any) = gpu.split_at(rays.len());
        check_ray_casts(name, &data, &rays, closest, any);
    }
    common::assert_no_validation_messages(&ctx);
}

/// The checks of [`ray_casts_find_the_closest_hit_of_a_brute_force_search`] on one scene's
/// shader results: `closest` and `any` (shadow rays), one per ray.
fn check_ray_casts(
    name: &str,
    data: &SceneData,
    rays: &[(Vec3, Vec3, f32)],
    closest: &[[[f32; 4]; OUTPUTS]],
    any: &[[[f32; 4]; OUTPUTS]],
) {
    let (mut hits, mut caught) = (0, 0);
    let mut worst = 0.0f32;
    for (k, &ray) in rays.iter().enumerate() {
        let (origin, dir, _) = ray;
        let host = brute_force_hit(&data.triangles, ray, None);
        let [out, ..] = closest[k];
        let found = out[0] == 1.0;
        assert_eq!(
            found,
            host.is_some(),
            "{name}: ray {k} from {origin} along {dir}: shader hit {found}, brute force {host:?}"
        );
        assert_eq!(
            any[k][0][0] == 1.0,
            host.is_some(),
            "{name}: shadow ray {k} from {origin} along {dir}"
        );
        let Some((t, triangle)) = host else { continue };
        hits += 1;
        let (t_gpu, triangle_gpu) = (out[1], out[2].to_bits());
        let gap = |t_host: f32| (t_gpu - t_host).abs() / t_host;
        worst = worst.max(gap(t));
        // Equal distances up to the rounding of fused or reordered arithmetic.
        assert!(
            gap(t) <= 1e-5,
            "{name}: ray {k}: shader t {t_gpu} (triangle {triangle_gpu}), brute force t {t} (triangle {triangle})"
        );
        // The triangle may differ only where two meet the ray at that distance (an edge).
        if triangle_gpu != triangle {
            let other = data.triangles.get(triangle_gpu as usize);
            let t_other = other.and_then(|o| triangle_hit(o, origin, dir, f32::MAX));
            assert!(
                t_other.is_some_and(|o| gap(o) <= 1e-5),
                "{name}: ray {k}: shader triangle {triangle_gpu}, brute force {triangle}"
            );
        }
        let missed = brute_force_hit(&data.triangles, ray, Some(triangle));
        if missed.is_none_or(|(t_missed, _)| gap(t_missed) > 1e-5) {
            caught += 1;
        }
    }
    eprintln!(
        "{name}: {hits} of {} rays hit, distances within {worst:e} relative; a missed triangle caught on {caught}",
        rays.len()
    );
    assert!(
        hits > rays.len() / 3,
        "{name}: only {hits} rays hit; test too weak"
    );
    assert!(
        caught * 10 >= hits * 9,
        "{name}: a missed triangle is caught on only {caught} of {hits} hits"
    );
}
