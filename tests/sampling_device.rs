//! Chi-square tests of every sampling routine of shaders/lib against its pdf (DESIGN.md §7).
//!
//! The kernel shaders/tests/sampling_test.comp runs one routine on the device, chosen by the
//! specialization constant SAMPLING_ROUTINE: it draws `SAMPLES` samples from a fixed seed, or
//! evaluates the routine's GLSL pdf at given points. Here the samples are binned (directions by
//! (cos theta, phi) about +z, in rings of equal solid angle or, for a GGX lobe, equal in its
//! slope CDF; 2-D points by cells of the unit square, each split into two triangles along its
//! anti-diagonal; light indices one bin each), the pdf is integrated over every bin (directions:
//! adaptive Gauss-Lobatto quadrature, cells halved until they converge, `integrate_bins`; the
//! square: a midpoint rule on the centroids of a sub-triangulation, exact for its piecewise
//! linear pdfs), bins expected to hold fewer than `MIN_EXPECTED` samples are merged, and
//! Pearson's statistic is compared with the chi-square distribution
//! (`sppm::stats::chi_square_survival`). A routine fails when p < `SIGNIFICANCE` (1e-3 per test;
//! the seeds are fixed, so every run draws the same samples and gives the same p), when its pdf
//! does not integrate to 1 (within `INTEGRAL_TOLERANCE`), when the quadrature's error estimate
//! exceeds `QUADRATURE_TOLERANCE`, or when a sample leaves the domain.
//! The harness is tests/common/chi_square.rs; tests/chi_square_harness.rs shows on the CPU that it
//! passes correct samplers and fails wrong ones.
//!
//! Adding a routine `sample_X(params, u)` with its `X_pdf(params, x)`:
//! 1. shaders/tests/sampling_test.comp: a `ROUTINE_X` number and one case in `draw` and `pdf`;
//! 2. here: the same number in `Routine`, and a test
//!    `check_on_device(Routine::X, [params, [0.0; 4]], SPHERE, Coordinates::Native)`
//!    (`Domain::Sphere` with `cos_min` near 1 and the lobe's axis on +z for a narrow lobe, like
//!    `CAP`; `Domain::Lobe` (`ggx_lobe`) for a GGX lobe about +z; `Domain::UnitSquare` for 2-D
//!    points; `Coordinates::Barycentric` when the routine
//!    returns world points on a triangle; `Coordinates::Disc` for points of the unit disc).
//!
//! The rough dielectric sampler has no pdf: its test is a moment test instead (its weights
//! f |cos| / pdf are at most 1, and their sums over the sphere's bins match the Walter et al.
//! BSDF integrated over the bins on the CPU).

mod common;

use std::f64::consts::PI;

use bytemuck::Zeroable;
use common::chi_square::*;
use glam::Vec3;
use sppm::gpu::{ComputePipeline, DescriptorBindings, GpuBuffer, GpuContext};
use sppm::interface::*;
use sppm::render::SceneData;
use sppm::scene::{Environment, EnvironmentMap, Scene};
use sppm::stats::chi_square_survival;

/// Samples per routine.
const SAMPLES: u32 = 1 << 20;
const SEED: u32 = 0x5eed_0001;

/// Routine numbers of shaders/tests/sampling_test.comp.
#[derive(Clone, Copy, Debug)]
enum Routine {
    CosineHemisphere = 0,
    UniformSphere = 1,
    TriangleBarycentrics = 2,
    TriangleLight = 3,
    SelectLight = 4,
    UniformHemisphereAsCosine = 5,
    RngNext2 = 6,
    GgxVndf = 7,
    GgxVndfReflected = 8,
    GltfBrdf = 9,
    RoughDielectric = 10,
    SpotCone = 11,
    UniformDisc = 12,
    ConcentricDisc = 13,
    LensPoints = 14,
    BoundingDisc = 15,
    EnvironmentUv = 16,
    EnvironmentDirection = 17,
    GgxVndfWrongAlpha = 18,
}

impl Routine {
    /// Routines that read the environment map (the kernel specialized for it).
    fn reads_environment(self) -> bool {
        matches!(self, Routine::EnvironmentUv | Routine::EnvironmentDirection)
    }
}

const MODE_SAMPLE: u32 = 0;
const MODE_PDF: u32 = 1;
const PARAMS: usize = 2;
const WORKGROUP: u32 = 64;

/// The kernel's buffers: frame and lights (light routines), the environment map and its CDF
/// (environment routines), parameters + query points in, values out, bound at the renderer's
/// binding numbers (shaders/lib/bindings.glsl).
struct Harness<'a> {
    ctx: &'a GpuContext,
    bindings: DescriptorBindings,
    buffers: Vec<GpuBuffer>,
}

const MAX_VALUES: usize = 1 << 20;

impl<'a> Harness<'a> {
    fn new(ctx: &'a GpuContext, environment: &EnvironmentMap) -> Harness<'a> {
        let bindings = common::kernel_bindings(ctx);
        let lights = test_lights();
        let sky = environment_data(environment);
        let mut frame = FrameConstants::zeroed();
        frame.light_count = lights.len() as u32;
        [frame.environment_map_width, frame.environment_map_height] = sky.environment_map_size;
        let buffer = |binding, name, bytes: &[u8]| {
            let buffer =
                common::kernel::bound_buffer(ctx, &bindings, binding, name, bytes.len() as u64);
            ctx.upload(&buffer, 0, bytes)
                .unwrap_or_else(|e| panic!("{name} upload: {e}"));
            buffer
        };
        let frame_buffer = buffer(
            BINDING_FRAME,
            "sampling test frame",
            bytemuck::bytes_of(&frame),
        );
        let light_buffer = buffer(
            BINDING_LIGHTS,
            "sampling test lights",
            bytemuck::cast_slice(&lights),
        );
        let sky_texels = buffer(
            BINDING_ENVIRONMENT_TEXELS,
            "sampling test environment",
            bytemuck::cast_slice(&sky.environment_texels),
        );
        let sky_cdf = buffer(
            BINDING_ENVIRONMENT_CDF,
            "sampling test environment CDF",
            bytemuck::cast_slice(&sky.environment_cdf),
        );
        let input = common::kernel::bound_buffer(
            ctx,
            &bindings,
            BINDING_ERROR_OUTPUT,
            "sampling test input",
            ((PARAMS + MAX_VALUES) * 16) as u64,
        );
        let output = common::kernel::bound_buffer(
            ctx,
            &bindings,
            BINDING_OUTPUT,
            "sampling test output",
            (MAX_VALUES * 16) as u64,
        );
        Harness {
            ctx,
            bindings,
            buffers: vec![
                frame_buffer,
                light_buffer,
                input,
                output,
                sky_texels,
                sky_cdf,
            ],
        }
    }

    /// Runs the kernel for `routine` over `count` invocations (samples, or the pdf at `points`).
    fn run(
        &self,
        routine: Routine,
        mode: u32,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
        count: usize,
    ) -> Vec<[f32; 4]> {
        let pipeline = self.pipeline(routine);
        let values = self.run_with(&pipeline, mode, params, points, count);
        pipeline.destroy(self.ctx);
        values
    }

    /// The routine's pdf at `points`, in batches of at most `MAX_VALUES`.
    fn pdf_at(
        &self,
        pipeline: &ComputePipeline,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
    ) -> Vec<f32> {
        points
            .chunks(MAX_VALUES)
            .flat_map(|batch| {
                self.run_with(pipeline, MODE_PDF, params, batch, batch.len())
                    .into_iter()
                    .map(|v| v[0])
            })
            .collect()
    }

    /// The kernel specialized for `routine`.
    fn pipeline(&self, routine: Routine) -> ComputePipeline {
        ComputePipeline::new(
            self.ctx,
            &self.bindings,
            "sampling_test",
            sppm::shaders::SAMPLING_TEST,
            WORKGROUP,
            &[
                (SPEC_WORKGROUP_SIZE, WORKGROUP),
                (SPEC_SAMPLING_ROUTINE, routine as u32),
                (
                    SPEC_ENVIRONMENT,
                    if routine.reads_environment() {
                        ENVIRONMENT_MAP
                    } else {
                        ENVIRONMENT_CONSTANT
                    },
                ),
            ],
        )
        .expect("sampling_test pipeline")
    }

    fn run_with(
        &self,
        pipeline: &ComputePipeline,
        mode: u32,
        params: [[f32; 4]; PARAMS],
        points: &[[f32; 4]],
        count: usize,
    ) -> Vec<[f32; 4]> {
        assert!(count <= MAX_VALUES && points.len() <= MAX_VALUES);
        let (input, output) = (&self.buffers[2], &self.buffers[3]);
        let mut values: Vec<[f32; 4]> = params.to_vec();
        values.extend_from_slice(points);
        self.ctx
            .upload(input, 0, bytemuck::cast_slice(&values))
            .expect("input upload");
        let push = PushConstants {
            iteration: SEED,
            phase: mode,
            emitted_lo: count as u32,
            ..PushConstants::default()
        };
        self.ctx
            .submit_and_wait("sampling_test", |rec| {
                rec.barrier();
                rec.dispatch(
                    pipeline,
                    &self.bindings,
                    bytemuck::bytes_of(&push),
                    pipeline.groups_for(count as u32),
                    None,
                );
            })
            .expect("sampling_test dispatch");
        let bytes = self.ctx.download(output).expect("output download");
        bytemuck::cast_slice::<u8, [f32; 4]>(&bytes[..count * 16]).to_vec()
    }

    /// Samples `routine` and tests them against its GLSL pdf over `domain`.
    fn check(
        &self,
        routine: Routine,
        params: [[f32; 4]; PARAMS],
        domain: Domain,
        coordinates: Coordinates,
    ) -> ChiSquare {
        let samples: Vec<[f32; 4]> = self
            .run(routine, MODE_SAMPLE, params, &[], SAMPLES as usize)
            .into_iter()
            .map(|s| coordinates.domain_point(s))
            .collect();
        let pipeline = self.pipeline(routine);
        let bins = integrate_bins(&domain, |batch| {
            let values: Vec<[f32; 4]> = batch.iter().map(|p| domain.value(*p)).collect();
            let points: Vec<[f32; 4]> = values
                .iter()
                .map(|v| coordinates.routine_value(*v))
                .collect();
            self.pdf_at(&pipeline, params, &points)
                .iter()
                .zip(&values)
                .map(|(p, x)| f64::from(*p) * coordinates.jacobian(*x))
                .collect()
        });
        pipeline.destroy(self.ctx);
        chi_square_against(&domain, &samples, &bins)
    }

    fn destroy(self) {
        self.bindings.destroy(self.ctx);
        for b in self.buffers {
            self.ctx.destroy_buffer(b);
        }
    }
}

/// Three emissive triangles of different areas and radiances and three point lights (one
/// without power, between the other two), imported from glTF and flattened by the renderer's
/// own `SceneData` (its fixed-point power CDF).
fn test_lights() -> Vec<GpuLight> {
    SceneData::new(&test_scene()).expect("scene data").lights
}

/// The environment map's texels, CDF and size as the renderer's `SceneData` builds them (the
/// test scene with `map` as its sky, strength 1).
fn environment_data(map: &EnvironmentMap) -> SceneData {
    let mut scene = test_scene();
    scene.environment = Some(Environment {
        radiance: Vec3::ONE,
        map: Some(map.clone()),
    });
    let data = SceneData::new(&scene).expect("scene data with a sky");
    assert_eq!(data.environment_map_size, [map.width, map.height]);
    data
}

/// A 16 x 8 sky: a gradient over rows and columns in three different channel ratios, and one
/// texel 40 times brighter (row 2, column 5).
fn test_sky() -> EnvironmentMap {
    let (width, height) = (16, 8);
    let texels = (0..height)
        .flat_map(|row| {
            (0..width).map(move |column| {
                let g = 0.2 + 0.05 * column as f32 + 0.1 * row as f32;
                let bright = if (row, column) == (2, 5) { 40.0 } else { 1.0 };
                [g * bright, 0.5 * g * bright, 2.0 * g * bright]
            })
        })
        .collect();
    EnvironmentMap {
        width,
        height,
        texels,
    }
}

fn test_scene() -> Scene {
    let triangles: [[f32; 9]; 3] = [
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.3, 0.0, 0.8],
        [2.0, 0.0, 0.0, 2.2, 0.1, 0.0, 2.0, 0.1, 0.3],
        [0.0, 1.0, 2.0, 2.0, 1.0, 2.0, 0.0, 1.0, 3.5],
    ];
    let strengths = [1.0, 20.0, 0.05];
    let mut buffer = common::gltf::GltfBuffer::default();
    for t in &triangles {
        buffer.bounded_floats(t, 3);
    }
    let materials: Vec<serde_json::Value> = strengths
        .iter()
        .map(|k| {
            serde_json::json!({"emissiveFactor": [1.0, 1.0, 1.0],
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 1.0},
                "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": k}}})
        })
        .collect();
    let meshes: Vec<serde_json::Value> = (0..3)
        .map(
            |i| serde_json::json!({"primitives": [{"attributes": {"POSITION": i}, "material": i}]}),
        )
        .collect();
    let lights = [
        ("p", [0.3, 0.1, 0.2], 1.0),
        ("dark", [1.0; 3], 0.0),
        ("q", [1.0; 3], 2.0),
    ];
    let mut nodes: Vec<serde_json::Value> =
        (0..3).map(|i| serde_json::json!({"mesh": i})).collect();
    for (i, _) in lights.iter().enumerate() {
        nodes.push(serde_json::json!({"translation": [i as f32, 2.0, 0.0],
            "extensions": {"KHR_lights_punctual": {"light": i}}}));
    }
    nodes.push(serde_json::json!({"camera": 0, "translation": [0.0, 1.0, 5.0]}));
    let gltf = buffer.with_members(serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
        "extensions": {"KHR_lights_punctual": {"lights": lights.iter().map(|(name, color, intensity)| {
            serde_json::json!({"name": name, "type": "point", "color": color, "intensity": intensity})
        }).collect::<Vec<_>>()}},
        "materials": materials,
        "meshes": meshes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.01}}],
        "nodes": nodes,
        "scenes": [{"nodes": (0..7).collect::<Vec<_>>()}],
        "scene": 0,
    }));
    // One folder per call: tests run in parallel threads of one process.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = common::TempDir::new(&format!("lights-{call}"));
    let path = dir.path("lights.gltf");
    std::fs::write(&path, gltf.to_string()).expect("temp file");
    let scene = Scene::load(&path, None).expect("the light scene imports");
    assert_eq!(scene.point_lights.len(), 3);
    assert_eq!(scene.emissive_triangle_count(), 3);
    scene
}

fn check_on_device(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
) -> Option<ChiSquare> {
    check_with_sky(routine, params, domain, coordinates, &test_sky())
}

fn check_with_sky(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
    sky: &EnvironmentMap,
) -> Option<ChiSquare> {
    let ctx = common::device()?;
    let harness = Harness::new(&ctx, sky);
    let result = harness.check(routine, params, domain, coordinates);
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
    eprintln!("{routine:?}: {result:?}");
    Some(result)
}

/// `check_on_device`, then `assert_passes` (nothing to check without a device outside CI).
fn check_passes(
    routine: Routine,
    params: [[f32; 4]; PARAMS],
    domain: Domain,
    coordinates: Coordinates,
) {
    if let Some(r) = check_on_device(routine, params, domain, coordinates) {
        assert_passes(routine, &r);
    }
}

fn assert_passes(routine: Routine, result: &ChiSquare) {
    assert!(
        result.passes(),
        "{routine:?} fails its chi-square test: {result:?}"
    );
}

fn direction(x: f32, y: f32, z: f32) -> [f32; 4] {
    let v = Vec3::new(x, y, z).normalize();
    [v.x, v.y, v.z, 0.0]
}

#[test]
fn cosine_hemisphere_about_z_matches_its_pdf() {
    let params = [direction(0.0, 0.0, 1.0), [0.0; 4]];
    check_passes(
        Routine::CosineHemisphere,
        params,
        SPHERE,
        Coordinates::Native,
    );
}

/// A tilted normal exercises the orthonormal basis (make_basis) too.
#[test]
fn cosine_hemisphere_about_a_tilted_normal_matches_its_pdf() {
    for n in [direction(0.3, -0.5, 0.8), direction(-0.6, 0.1, -0.79)] {
        check_passes(
            Routine::CosineHemisphere,
            [n, [0.0; 4]],
            SPHERE,
            Coordinates::Native,
        );
    }
}

#[test]
fn uniform_sphere_matches_its_pdf() {
    check_passes(
        Routine::UniformSphere,
        [[0.0; 4]; PARAMS],
        SPHERE,
        Coordinates::Native,
    );
}

#[test]
fn triangle_barycentrics_are_uniform_over_the_triangle() {
    check_passes(
        Routine::TriangleBarycentrics,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Native,
    );
}

/// The random numbers every sampler starts from: rng_next2 uniform on the unit square.
#[test]
fn rng_pairs_are_uniform_on_the_unit_square() {
    let params = [[0.0; 4]; PARAMS];
    check_passes(Routine::RngNext2, params, SQUARE, Coordinates::Native);
}

/// Points on an emissive triangle (sample_triangle_light), binned by their barycentrics.
#[test]
fn triangle_light_points_match_one_over_area() {
    let lights = test_lights();
    let light = lights
        .iter()
        .position(|l| l.kind == LIGHT_TRIANGLE)
        .expect("a triangle light");
    let l = &lights[light];
    let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
    let coordinates = Coordinates::Barycentric {
        p0: v(l.position),
        e1: v(l.edge1),
        e2: v(l.edge2),
    };
    let params = [[light as f32, 0.0, 0.0, 0.0], [0.0; 4]];
    check_passes(Routine::TriangleLight, params, SQUARE, coordinates);
}

/// select_light against the stated probabilities (GpuLight.photon_pdf), which must be the
/// lights' shares of the power (pi A mean(Le), 4 pi mean(I)) and sum to 1; a light without
/// power (an empty interval) is never selected.
#[test]
fn light_selection_follows_the_stated_power_probabilities() {
    let lights = test_lights();
    let mean = |v: [f32; 4]| (f64::from(v[0]) + f64::from(v[1]) + f64::from(v[2])) / 3.0;
    let powers: Vec<f64> = lights
        .iter()
        .map(|l| match l.kind {
            LIGHT_POINT => 4.0 * PI * mean(l.emission),
            _ => PI * f64::from(l.area) * mean(l.emission),
        })
        .collect();
    let total: f64 = powers.iter().sum();
    for (l, power) in lights.iter().zip(&powers) {
        let stated = f64::from(l.photon_pdf);
        assert!(
            (stated - power / total).abs() <= 1e-6 * (power / total) + 2.0 / 4294967296.0,
            "stated probability {stated}, power share {}",
            power / total
        );
    }
    let domain = Domain::Discrete {
        count: lights.len(),
    };
    if let Some(r) = check_on_device(
        Routine::SelectLight,
        [[0.0; 4]; PARAMS],
        domain,
        Coordinates::Native,
    ) {
        assert_passes(Routine::SelectLight, &r);
        assert_eq!(
            r.in_zero_bins, 0,
            "a light without power was selected: {r:?}"
        );
    }
}

/// The CDF select_light searches (0.32 fixed point starts in GpuLight.photon_cdf_start) splits
/// the 2^32 values of `u` into intervals whose widths are the stated probabilities (photon_pdf,
/// to f32 rounding): so the stated probability is the true one, down to the 2^-32 steps the
/// chi-square test above cannot resolve.
#[test]
fn light_cdf_intervals_are_as_wide_as_the_stated_probabilities() {
    let lights = test_lights();
    let starts: Vec<u64> = lights
        .iter()
        .map(|l| u64::from(l.photon_cdf_start))
        .collect();
    assert_eq!(starts[0], 0, "the first interval starts at {}", starts[0]);
    for (i, l) in lights.iter().enumerate() {
        let end = starts.get(i + 1).copied().unwrap_or(1 << 32);
        assert!(end >= starts[i], "light {i}: the CDF decreases");
        let width = (end - starts[i]) as f64;
        let stated = f64::from(l.photon_pdf) * 4294967296.0;
        assert!(
            (stated - width).abs() <= width * f64::from(f32::EPSILON),
            "light {i}: selected for {width} of the 2^32 values of u, stated {stated}"
        );
    }
}

/// The harness on the device catches a wrong sampler: uniform hemisphere samples tested
/// against the cosine pdf.
#[test]
fn uniform_hemisphere_fails_against_the_cosine_pdf_on_the_device() {
    let params = [direction(0.3, -0.5, 0.8), [0.0; 4]];
    if let Some(r) = check_on_device(
        Routine::UniformHemisphereAsCosine,
        params,
        SPHERE,
        Coordinates::Native,
    ) {
        assert!(
            !r.passes(),
            "a uniform hemisphere passed as cosine-weighted: {r:?}"
        );
        assert!(r.p_value < 1e-12, "{r:?}");
    }
}

// ---- glossy materials, spot and infinite lights, the lens ----

fn ggx_params(w_o: Vec3, alpha: f32) -> [f32; 4] {
    [w_o.x, w_o.y, w_o.z, alpha]
}

/// The bins of a routine's values: the normal lobe for visible normals; about the mirror
/// direction, where the reflected lobe is about twice as wide (theta_i = 2 theta_h head-on),
/// for reflected directions.
fn ggx_domain(routine: Routine, alpha: f32) -> Domain {
    match routine {
        Routine::GgxVndfReflected => ggx_lobe(2.0 * f64::from(alpha)),
        _ => ggx_lobe(f64::from(alpha)),
    }
}

/// The GGX routines at `cases` against their GLSL pdfs, binned to follow the lobe.
fn check_ggx_cases(routine: Routine, cases: &[(f32, f32)]) {
    for &(alpha, theta) in cases {
        let params = [ggx_params(view_at(theta), alpha), [0.0; 4]];
        let domain = ggx_domain(routine, alpha);
        if let Some(r) = check_on_device(routine, params, domain, Coordinates::Native) {
            eprintln!(
                "  {routine:?} alpha {alpha}, view at {theta} degrees: p {:.3}, pdf integral \
                 {:.6}, {} pdf evaluations ({} cells at f32 noise)",
                r.p_value, r.integral, r.evaluations, r.unconverged
            );
            assert!(
                r.passes(),
                "{routine:?} alpha {alpha}, view at {theta} degrees: {r:?}"
            );
        }
    }
}

/// Narrow lobes, visible normals and reflected directions. They failed on equal-cos caps with
/// a fixed midpoint rule (pdf integral 0.967 at alpha 1e-3, 0.956 at 0.02): that rule missed
/// the peak (its width in 1 - cos is alpha^2 / 2), and ggx_d lost D at alpha 1e-3 to f32
/// cancellation in 1 - h.z^2 (see `ggx_pdf_on_the_device_matches_the_f64_formula`).
#[test]
fn ggx_narrow_lobes_on_caps() {
    for routine in [Routine::GgxVndf, Routine::GgxVndfReflected] {
        check_ggx_cases(routine, &NARROW_GGX_CASES);
    }
}

/// sample_ggx_vndf: the microfacet normals against ggx_vndf_pdf (Heitz 2018 eq. 3).
#[test]
fn ggx_visible_normals_match_their_pdf() {
    check_ggx_cases(Routine::GgxVndf, &GGX_CASES);
}

/// The reflected directions 2 (w_o.h) h - w_o against D_{w_o}(h) / (4 w_o.h), binned about
/// the mirror direction; over the whole sphere, directions below the horizon included (the pdf
/// integrates to 1 there).
#[test]
fn ggx_reflected_directions_match_their_pdf() {
    check_ggx_cases(Routine::GgxVndfReflected, &GGX_CASES);
}

/// The lobe's bins catch a wrong sampler: visible normals drawn at 1.1 alpha against the pdf
/// at alpha, narrow and rough.
#[test]
fn ggx_vndf_at_a_wrong_alpha_fails_on_the_device() {
    for (alpha, theta) in [(1e-3, 0.0), (0.25, 30.0)] {
        let params = [ggx_params(view_at(theta), alpha), [0.0; 4]];
        if let Some(r) = check_on_device(
            Routine::GgxVndfWrongAlpha,
            params,
            ggx_lobe(f64::from(alpha)),
            Coordinates::Native,
        ) {
            assert!(
                !r.passes() && r.p_value < 1e-12,
                "alpha 1.1 x {alpha} passed as {alpha}: {r:?}"
            );
        }
    }
}

/// ggx_vndf_pdf on the device against the f64 formula at the lobe's quadrature points (those
/// with w_o . h >= 0.01, away from the clipping where the pdf is a difference of rounded
/// values): within f32 relative 1e-4.
#[test]
fn ggx_pdf_on_the_device_matches_the_f64_formula() {
    let Some(ctx) = common::device() else { return };
    let harness = Harness::new(&ctx, &test_sky());
    let mut failures = Vec::new();
    for (alpha, theta) in NARROW_GGX_CASES.into_iter().chain(GGX_CASES) {
        let w_o = view_at(theta);
        let params = [ggx_params(w_o, alpha), [0.0; 4]];
        let w_o = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let domain = ggx_lobe(f64::from(alpha));
        let quadrature = domain.quadrature();
        let points: Vec<[f32; 4]> = quadrature
            .iter()
            .map(|(p, _, _)| domain.value(*p))
            .collect();
        let pdf = harness.run(Routine::GgxVndf, MODE_PDF, params, &points, points.len());
        let (mut worst, mut at) = (0.0f64, [0.0f32; 4]);
        let (mut integral_f32, mut integral_f64) = (0.0, 0.0);
        for (((p, _, weight), x), value) in quadrature.iter().zip(&points).zip(&pdf) {
            let [s, phi] = *p;
            let sin = (s * (2.0 - s)).sqrt();
            let h = [sin * phi.cos(), sin * phi.sin(), 1.0 - s];
            let expected = ggx_vndf_pdf_f64(w_o, h, f64::from(alpha));
            let got = f64::from(value[0]);
            integral_f32 += weight * got;
            integral_f64 += weight * expected;
            let cos_oh = w_o[0] * h[0] + w_o[1] * h[1] + w_o[2] * h[2];
            if cos_oh >= 0.01 {
                let error = match (expected > 0.0, got == 0.0) {
                    (true, _) => (got - expected).abs() / expected,
                    (false, true) => 0.0,
                    (false, false) => f64::INFINITY,
                };
                if error.is_nan() || error > worst {
                    (worst, at) = (error, *x);
                }
            }
        }
        eprintln!(
            "alpha {alpha}, view {theta}: worst relative error {worst:.3e} at {at:?}; midpoint \
             integral f32 {integral_f32:.6}, f64 {integral_f64:.6}"
        );
        if worst.is_nan() || worst > 1e-4 {
            failures.push((alpha, theta, worst, at));
        }
    }
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
    assert!(
        failures.is_empty(),
        "ggx_vndf_pdf in f32 is off: {failures:?}"
    );
}

/// gltf_brdf_sample against gltf_brdf_pdf, the mixture of the VNDF and cosine lobes, for a
/// dielectric and a metal base at a few roughnesses (alpha = roughness^2).
#[test]
fn gltf_brdf_samples_match_the_mixture_pdf() {
    let cases = [
        // (alpha, metallic, view angle, base colour)
        (0.09, 0.0, 30.0, [0.8, 0.5, 0.2]),
        (0.25, 0.0, 70.0, [0.3, 0.6, 0.9]),
        (1.0, 0.0, 45.0, [0.8, 0.8, 0.8]),
        (0.09, 1.0, 30.0, [0.9, 0.6, 0.3]),
        (0.49, 1.0, 80.0, [0.9, 0.9, 0.9]),
        (0.25, 0.5, 10.0, [0.5, 0.5, 0.5]),
    ];
    for (alpha, metallic, theta, base) in cases {
        let params = [
            ggx_params(view_at(theta), alpha),
            [base[0], base[1], base[2], metallic],
        ];
        if let Some(r) = check_on_device(Routine::GltfBrdf, params, SPHERE, Coordinates::Native) {
            assert!(
                r.passes(),
                "alpha {alpha}, metallic {metallic}, view at {theta} degrees: {r:?}"
            );
        }
    }
}

/// sample_spot_cone: uniform in the cone, 1 / (2 pi (1 - cos_outer)) inside, none outside (the
/// cap's bins end at the cone's edge).
#[test]
fn spot_cone_directions_are_uniform_in_the_cone() {
    for angle in [0.05f32, 0.5, 1.2] {
        let cos_outer = angle.cos();
        let domain = Domain::Sphere {
            n_cos: 16,
            n_phi: 16,
            cos_min: f64::from(cos_outer),
        };
        let params = [[cos_outer, 0.0, 0.0, 0.0], [0.0; 4]];
        if let Some(r) = check_on_device(Routine::SpotCone, params, domain, Coordinates::Native) {
            assert!(r.passes(), "outer angle {angle}: {r:?}");
            // A few directions round to just outside the cone's edge in f32 (22 of 2^20 at
            // 0.5 rad); more would be a sampler that leaves the cone.
            assert!(r.in_zero_bins <= 100, "directions outside the cone: {r:?}");
        }
    }
}

#[test]
fn uniform_disc_points_are_uniform() {
    check_passes(
        Routine::UniformDisc,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Disc,
    );
}

/// The thin lens's concentric map (Shirley & Chiu 1997) is uniform on the disc, for random
/// points and for the lens_sample sequence of one pixel (a Kronecker lattice: its statistic is
/// far below the chi-square's mean, which the test allows).
#[test]
fn concentric_disc_and_lens_points_are_uniform() {
    check_passes(
        Routine::ConcentricDisc,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Disc,
    );
    let params = [[0.27, 0.771, 0.0, 0.0], [0.0; 4]];
    check_passes(Routine::LensPoints, params, SQUARE, Coordinates::Disc);
}

/// sample_bounding_disc: on the plane 1.01 radius behind the centre, perpendicular to the beam,
/// uniform over the disc of the bounding radius (pdf_a 1 / (pi r^2)).
#[test]
fn bounding_disc_points_are_uniform_on_the_disc() {
    for (center, radius, dir) in [
        ([0.5, -2.0, 3.0], 4.0, Vec3::new(0.3, -0.9, 0.2)),
        ([0.0, 0.0, 0.0], 0.25, Vec3::new(0.0, 0.0, -1.0)),
    ] {
        let d = dir.normalize();
        let params = [
            [center[0], center[1], center[2], radius],
            [d.x, d.y, d.z, 0.0],
        ];
        if let Some(r) = check_on_device(Routine::BoundingDisc, params, SQUARE, Coordinates::Disc) {
            assert!(r.passes(), "radius {radius}, dir {d}: {r:?}");
        }
    }
}

/// sample_environment over an equirectangular map: its (u, v) against environment_sample_pdf_w
/// times the map's Jacobian 2 pi^2 sin(theta) (the bins, 1/16 of the square, lie inside texels),
/// and the pdf it returns is environment_sample_pdf_w of its direction.
#[test]
fn environment_map_samples_match_their_pdf() {
    let Some(r) = check_on_device(
        Routine::EnvironmentUv,
        [[0.0; 4]; PARAMS],
        SQUARE,
        Coordinates::Native,
    ) else {
        return;
    };
    assert_passes(Routine::EnvironmentUv, &r);
    let ctx = common::device().expect("the device answered above");
    let harness = Harness::new(&ctx, &test_sky());
    let samples = harness.run(
        Routine::EnvironmentUv,
        MODE_SAMPLE,
        [[0.0; 4]; PARAMS],
        &[],
        1 << 16,
    );
    harness.destroy();
    // sample_environment returns the pdf of the texel its direction maps back to (f32
    // trigonometry may round it across a texel edge), which environment_sample_pdf_w
    // evaluates; both are 0 at a pole (sin theta = 0, v rounded to 0 or 1), where callers drop
    // the sample.
    for s in &samples {
        let (returned, evaluated) = (s[2], s[3]);
        assert!(
            (returned - evaluated).abs() <= 1e-4 * evaluated || returned == evaluated,
            "sample_environment's pdf {returned}, environment_sample_pdf_w {evaluated} at {s:?}"
        );
    }
    common::assert_no_validation_messages(&ctx);
}

/// sample_environment's directions (the map's +Y on +z) on sphere bins against
/// environment_sample_pdf_w: the 1 / sin(theta) of its solid-angle pdf at the poles and the
/// texels' row edges inside the rings are left to the adaptive quadrature.
#[test]
fn environment_map_directions_match_their_pdf() {
    check_passes(
        Routine::EnvironmentDirection,
        [[0.0; 4]; PARAMS],
        SPHERE,
        Coordinates::Native,
    );
}

// ---- the rough dielectric: a moment test (the sampler has no pdf) ----

/// Walter et al. 2007 on the CPU, local frame, w_o.z > 0, eta = eta_t / eta_i on w_o's side:
/// f |cos theta_i| of the reflection (eq. 20) or of the transmission (eq. 21 with w_o as the
/// incident direction, so without the radiance factor the sampler leaves to its caller), with
/// GGX D (eq. 33), the height-correlated Smith G2 (Heitz 2014 eq. 99) and the exact Fresnel.
fn walter_bsdf_cos(w_o: [f64; 3], w_i: [f64; 3], alpha: f64, eta: f64) -> f64 {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let a2 = alpha * alpha;
    let d = |h: [f64; 3]| {
        if h[2] <= 0.0 {
            return 0.0;
        }
        let t = h[2] * h[2] * (a2 - 1.0) + 1.0;
        a2 / (PI * t * t)
    };
    let lambda = |w: [f64; 3]| {
        let c2 = w[2] * w[2];
        ((a2 + (1.0 - a2) * c2).sqrt() / w[2].abs() - 1.0) * 0.5
    };
    let fresnel = |cos_i: f64| common::fresnel_dielectric(cos_i, eta);
    let g2 = 1.0 / (1.0 + lambda(w_o) + lambda(w_i));
    let normalize = |v: [f64; 3]| {
        let l = dot(v, v).sqrt();
        v.map(|c| c / l)
    };
    if w_i[2] > 0.0 {
        let h = normalize([0, 1, 2].map(|k| w_o[k] + w_i[k]));
        fresnel(dot(w_o, h)) * g2 * d(h) / (4.0 * w_o[2])
    } else if w_i[2] < 0.0 {
        // Generalized half vector h_t = -(eta_i w_o + eta_o w_i) (eq. 16), toward +z.
        let mut h = normalize([0, 1, 2].map(|k| -(w_o[k] + eta * w_i[k])));
        if h[2] < 0.0 {
            h = h.map(|c| -c);
        }
        let (oh, ih) = (dot(w_o, h), dot(w_i, h));
        if oh <= 0.0 || ih >= 0.0 {
            return 0.0;
        }
        let denominator = oh + eta * ih;
        oh * ih.abs() * eta * eta * (1.0 - fresnel(oh)) * g2 * d(h)
            / (w_o[2] * denominator * denominator)
    } else {
        0.0
    }
}

/// (reflection, transmission) directional albedo of `walter_bsdf_cos` by the midpoint rule on an
/// n x 2n grid of (cos theta, phi).
fn walter_albedo(w_o: [f64; 3], alpha: f64, eta: f64, n: usize) -> (f64, f64) {
    let (d_cos, d_phi) = (2.0 / n as f64, PI / n as f64);
    let (mut reflection, mut transmission) = (0.0, 0.0);
    for i in 0..n {
        let cos = -1.0 + d_cos * (i as f64 + 0.5);
        let sin = (1.0 - cos * cos).sqrt();
        for j in 0..2 * n {
            let phi = d_phi * (j as f64 + 0.5);
            let w_i = [sin * phi.cos(), sin * phi.sin(), cos];
            let f = walter_bsdf_cos(w_o, w_i, alpha, eta) * d_cos * d_phi;
            if cos > 0.0 {
                reflection += f;
            } else {
                transmission += f;
            }
        }
    }
    (reflection, transmission)
}

/// rough_dielectric_sample returns weight = f |cos| / pdf = G2 / G1 (Heitz 2018 §2): every
/// weight is in (0, 1], the mean weights of reflection and of transmission equal the
/// directional albedos of the Walter BSDF (quadrature), and so do the weights summed over each
/// sphere bin (Pearson-like statistic with each bin's variance from its squared weights).
#[test]
fn rough_dielectric_weights_match_the_walter_bsdf() {
    let Some(ctx) = common::device() else { return };
    let harness = Harness::new(&ctx, &test_sky());
    // (alpha, eta, view angle): into glass, out of glass (total internal reflection beyond
    // 42 degrees of h), grazing.
    let cases = [
        (0.3, 1.5, 30.0),
        (0.6, 1.5, 75.0),
        (0.3, 1.0 / 1.5, 20.0),
        (0.5, 1.0 / 1.5, 60.0),
    ];
    for (alpha, eta, theta) in cases {
        let w_o = view_at(theta);
        let params = [ggx_params(w_o, alpha), [eta, 0.0, 0.0, 0.0]];
        let samples = harness.run(
            Routine::RoughDielectric,
            MODE_SAMPLE,
            params,
            &[],
            SAMPLES as usize,
        );
        let w_o64 = [w_o.x, w_o.y, w_o.z].map(f64::from);
        let n = samples.len() as f64;
        let domain = SPHERE;
        let mut bin_sum = vec![0.0; domain.bin_count()];
        let mut bin_square = vec![0.0; domain.bin_count()];
        let (mut sums, mut squares) = ([0.0; 2], [0.0; 2]);
        for s in &samples {
            let weight = f64::from(s[3]);
            if weight == -1.0 {
                continue; // the path ends
            }
            assert!(
                weight > 0.0 && weight <= 1.0 + 1e-6,
                "alpha {alpha}, eta {eta}: weight {weight} at {s:?}"
            );
            let bin = domain
                .bin_of([s[0], s[1], s[2], 0.0])
                .unwrap_or_else(|| panic!("not a unit direction: {s:?}"));
            bin_sum[bin] += weight;
            bin_square[bin] += weight * weight;
            let side = (s[2] < 0.0) as usize;
            sums[side] += weight;
            squares[side] += weight * weight;
        }
        let (reflection, transmission) =
            walter_albedo(w_o64, f64::from(alpha), f64::from(eta), 1000);
        let (coarse_r, coarse_t) = walter_albedo(w_o64, f64::from(alpha), f64::from(eta), 500);
        // The quadrature's error, estimated by halving the grid, joins the tolerance.
        let quadrature_error = [
            (reflection - coarse_r).abs(),
            (transmission - coarse_t).abs(),
        ];
        assert!(
            quadrature_error.iter().all(|e| *e < 1e-3),
            "the quadrature has not converged: {reflection} / {coarse_r}, {transmission} / {coarse_t}"
        );
        for (side, expected) in [(0, reflection), (1, transmission)] {
            let mean = sums[side] / n;
            let standard_error = ((squares[side] / n - mean * mean) / n).sqrt();
            eprintln!(
                "alpha {alpha}, eta {eta:.3}, view {theta}: {} mean weight {mean:.5} +- \
                 {standard_error:.5}, albedo {expected:.5}",
                ["reflection", "transmission"][side]
            );
            assert!(
                (mean - expected).abs() <= 4.0 * standard_error + quadrature_error[side],
                "alpha {alpha}, eta {eta}, view {theta}: {} mean weight {mean} +- \
                 {standard_error}, albedo {expected}",
                ["reflection", "transmission"][side]
            );
        }
        // Per bin: E[sum of weights] = n * integral of f |cos| over the bin.
        let quadrature = domain.quadrature();
        let values: Vec<f64> = quadrature
            .iter()
            .map(|(p, _, _)| {
                let v = domain.value(*p).map(f64::from);
                walter_bsdf_cos(w_o64, [v[0], v[1], v[2]], f64::from(alpha), f64::from(eta))
            })
            .collect();
        let expected = bin_probabilities(&domain, &quadrature, &values);
        let (mut statistic, mut dof) = (0.0, 0usize);
        for b in 0..domain.bin_count() {
            // Bins with a few hundred weighted samples (about a Gaussian sum).
            if n * expected[b] > 200.0 && bin_square[b] > 0.0 {
                let deviation = bin_sum[b] - n * expected[b];
                statistic += deviation * deviation / bin_square[b];
                dof += 1;
            }
        }
        let p = chi_square_survival(statistic, dof as f64);
        eprintln!("  bins: statistic {statistic:.1} on {dof} bins, p = {p:.3}");
        assert!(
            dof > 50 && p >= SIGNIFICANCE,
            "alpha {alpha}, eta {eta}, view {theta}: binned weights {statistic} on {dof} bins, p {p}"
        );
    }
    harness.destroy();
    common::assert_no_validation_messages(&ctx);
}
