//! What the host and the shaders both compute, held together on the same inputs (one definition
//! each side, a test between them): the camera ray (`sppm::render::camera_ray` against
//! lib/camera.glsl, pinhole and thin lens), the ray epsilon (the light probe's against
//! lib/trace.glsl) and bilinear texture filtering (`bilinear_srgb`, which integrates emissive
//! textures, against lib/textures.glsl, in every wrap mode). Each comparison has a negative
//! control that the same check catches. The GPU statistics update has its own test,
//! tests/progressive_update.rs. Device tier.

mod common;

use common::kernel::{run_kernel as run_kernel_on, KernelBuffer};
use glam::{Vec2, Vec3};
use sppm::gpu::GpuContext;
use sppm::interface::*;
use sppm::render::light_probe::ray_epsilon;
use sppm::render::{bilinear_srgb, camera_ray, Renderer, SceneData};
use sppm::scene::{Scene, Wrap};

/// shaders/tests/agreement_test.comp's functions and its vec4s per case.
const CAMERA_RAY: u32 = 0;
const RAY_EPSILON: u32 = 1;
const TEXTURE: u32 = 2;
const INPUTS: usize = 3;
const OUTPUTS: usize = 2;

/// Runs agreement_test.comp's `function` over `cases` (INPUTS vec4s each) with `frame` and
/// `atlas` bound, `lens` its HAS_LENS; OUTPUTS vec4s a case.
fn run_kernel(
    ctx: &GpuContext,
    function: u32,
    frame: &FrameConstants,
    atlas: &[u32],
    lens: bool,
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
            bytes: bytemuck::cast_slice(atlas),
        },
    ];
    let push = PushConstants {
        phase: function,
        emitted_lo: cases.len() as u32,
        ..PushConstants::default()
    };
    let after = run_kernel_on(
        ctx,
        ("agreement_test", sppm::shaders::AGREEMENT_TEST),
        &[(SPEC_HAS_LENS, lens as u32)],
        &buffers,
        &push,
        cases.len() as u32,
    );
    bytemuck::cast_slice::<u8, [f32; 4]>(&after[2])
        .chunks(OUTPUTS)
        .map(|c| [c[0], c[1]])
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
    for (case, [origin, dir]) in cases.iter().zip(gpu) {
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
        let gpu = run_kernel(&ctx, CAMERA_RAY, &frame, &[], lens, &cases);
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
        false,
        &cases,
    );
    let mut worst = 0.0f32;
    for (corners, [out, _]) in triangles.iter().zip(&gpu) {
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
            &data.atlas_texels,
            false,
            &cases,
        );
        let gap = |texture: &sppm::scene::Texture| {
            uvs.iter()
                .zip(&gpu)
                .map(|(uv, [out, _])| bilinear_srgb(texture, *uv).distance(v3(*out)))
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
