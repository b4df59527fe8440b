//! Shared helpers of the tests (DESIGN.md §7; tests/README.md lists the tiers and what each
//! module offers).
#![allow(dead_code)]

pub mod analytic;
pub mod chi_square;
pub mod cli;
pub mod gltf;
pub mod kernel;
pub mod metrics;
pub mod reflection;

use std::path::{Path, PathBuf};

use glam::Vec3;

use sppm::gpu::{DescriptorBindings, GpuContext, Validation};
use sppm::interface::PushConstants;
use sppm::output::{compare, read_exr, read_exr_layer, read_reference, Checkpoint, Image, Metrics};
use sppm::render::{DirectLighting, RenderOutput, RenderSettings, Renderer};
use sppm::scene::{Scene, SceneError};

/// The default device with validation on when installed. Without a device the test is skipped,
/// except under CI=true, where it fails: a device test never passes silently.
pub fn device() -> Option<GpuContext> {
    match GpuContext::new(None, Validation::IfInstalled) {
        Ok(ctx) => Some(ctx),
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true and no Vulkan device: {e}")
        }
        Err(e) => {
            eprintln!("skipping device test: {e}");
            None
        }
    }
}

/// The renderer's descriptor set layout (storage buffers, the BVH a storage image, the texel
/// views storage texel buffers) and push-constant block, for a test kernel dispatched on its own.
pub fn kernel_bindings(ctx: &GpuContext) -> DescriptorBindings {
    let kinds = sppm::render::descriptor_kinds();
    DescriptorBindings::new(ctx, &kinds, std::mem::size_of::<PushConstants>() as u32)
        .expect("descriptor bindings")
}

/// The showcase scenes of scenes/ (tools/scenes/make_showcase.py writes them).
pub const SHOWCASE: [&str; 6] = [
    "caustic",
    "lamp-behind-glass",
    "mirror",
    "depth-of-field",
    "motion-blur",
    "textured-environment",
];

pub fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

pub fn load(name: &str) -> Scene {
    Scene::load(&scene_path(name).join("scene.gltf"), None).expect("bundled scene loads")
}

pub fn reference(name: &str, file: &str, width: u32, height: u32) -> Image {
    read_reference(&scene_path(name).join(file), width, height).expect("reference loads")
}

pub fn settings(width: u32, height: u32, photons: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        photons_per_iteration: photons,
        ..RenderSettings::default()
    }
}

/// `settings` with direct light from photons alone (no next-event estimation).
pub fn photons_only(settings: RenderSettings) -> RenderSettings {
    RenderSettings {
        direct: DirectLighting::Photons,
        ..settings
    }
}

pub fn render(
    ctx: &GpuContext,
    scene: &Scene,
    settings: RenderSettings,
    iterations: u32,
) -> RenderOutput {
    let mut renderer = Renderer::new(ctx, scene, settings).expect("renderer");
    renderer
        .render(Some(iterations), None, |_| Ok(false))
        .expect("render");
    renderer.resolve().expect("resolve")
}

/// Loading must fail with an error naming the file (`scene.gltf`), the element and the problem
/// (`message`, to the letter).
pub fn expect_error(result: Result<Scene, SceneError>, element: &str, message: &str) -> SceneError {
    expect_error_where(result, element, |text| text.contains(message), message)
}

/// As `expect_error`, with `message` found in any letter case.
pub fn expect_error_any_case(
    result: Result<Scene, SceneError>,
    element: &str,
    message: &str,
) -> SceneError {
    let wanted = message.to_lowercase();
    expect_error_where(
        result,
        element,
        |text| text.to_lowercase().contains(&wanted),
        message,
    )
}

fn expect_error_where(
    result: Result<Scene, SceneError>,
    element: &str,
    has_message: impl Fn(&str) -> bool,
    message: &str,
) -> SceneError {
    let error = match result {
        Ok(_) => panic!("expected an error naming {element:?}, but the scene loaded"),
        Err(e) => e,
    };
    let text = error.to_string();
    assert!(text.contains("scene.gltf"), "no file name in: {text}");
    assert!(
        error.element.contains(element),
        "element {element:?} not in: {text}"
    );
    assert!(has_message(&text), "{message:?} not in: {text}");
    error
}

/// Vertex bytes (f32 xyz) followed by index bytes (u32): one glTF buffer of a triangle mesh.
pub fn geometry_bytes(positions: &[[f32; 3]], indices: &[u32]) -> Vec<u8> {
    let mut bytes: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    bytes
}

/// `bytes` as a base64 `data:` URI (a glTF buffer inside the JSON).
pub fn data_uri(bytes: &[u8]) -> String {
    use base64::Engine;
    format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// Every channel of every pixel as its bits: images compared for the same bits.
pub fn image_bits(image: &Image) -> Vec<u32> {
    image.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}

/// The layers `sppm render` writes beside the image (with `--error`, the last three).
pub const EXR_LAYERS: [&str; 5] = ["radius", "photon_count", "error_bound", "bias", "noise"];

/// The bits of an EXR's image and of every layer of `EXR_LAYERS` it holds.
pub fn exr_bits(path: &Path) -> Vec<u32> {
    let mut bits = image_bits(&read_exr(path).expect("EXR reads"));
    for layer in EXR_LAYERS {
        if let Ok(image) = read_exr_layer(path, layer) {
            bits.extend(image_bits(&image));
        }
    }
    bits
}

/// How many iterations the checkpoint at `path` holds; None while there is none (or it does
/// not load).
pub fn checkpoint_iterations(path: &Path) -> Option<u32> {
    Checkpoint::read(path)
        .ok()
        .map(|c| c.header.totals.iterations)
}

pub fn metrics(image: &Image, reference: &Image) -> Metrics {
    compare(image, reference).expect("same size")
}

/// Every validation-layer warning or error is a test failure.
pub fn assert_no_validation_messages(ctx: &GpuContext) {
    let messages = ctx.validation_messages();
    assert!(
        messages.is_empty(),
        "{} validation messages, first: {}",
        messages.len(),
        messages[0]
    );
}

pub fn assert_finite(image: &Image) {
    assert_eq!(
        image.non_finite_count(),
        0,
        "non-finite pixel at {:?}",
        image.first_non_finite()
    );
}

/// A fresh, empty folder under cargo's per-test-target temp dir (named after the test binary
/// and the test), removed by `Drop`.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(name: &str) -> TempDir {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
            "{}-{name}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// File names in the folder, sorted.
    pub fn entries(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .expect("readable temp dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Fresnel reflectance of a smooth dielectric, cos_i on the incident side, eta = eta_t / eta_i
/// (an independent CPU version of materials.glsl's).
pub fn fresnel_dielectric(cos_i: f64, eta: f64) -> f64 {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (parallel * parallel + perpendicular * perpendicular)
}

/// An 8-bit sRGB value decoded to linear, as IEC 61966-2-1 defines it.
pub fn srgb_to_linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Moeller-Trumbore (1997) as lib/trace.glsl writes it, both sides: the distance of the hit of
/// the triangle (p0, p0 + e1, p0 + e2) in (0, t_max), or None.
pub fn moller_trumbore(
    (p0, e1, e2): (Vec3, Vec3, Vec3),
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
) -> Option<f32> {
    let pvec = dir.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = origin - p0;
    let u = tvec.dot(pvec) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let v = dir.dot(qvec) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qvec) * inv_det;
    (t > 0.0 && t < t_max).then_some(t)
}
