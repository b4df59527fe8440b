//! Glossy materials and textures (DESIGN.md §5) without a device: glTF metallic-roughness values
//! load as the reference BRDF, bad or embedded texture images, TEXCOORD_0, the BRDF's albedo and
//! emissive textures as lights. The BRDF and scenes are tests/materials/scenes.rs; renders:
//! materials_device.rs.

mod common;
#[path = "materials/scenes.rs"]
mod scenes;

use std::f64::consts::PI;

use common::gltf::{cuboid, GltfScene, Mesh};
use common::*;
use glam::Vec3;
use scenes::*;
use serde_json::{json, Value};
use sppm::scene::{MaterialKind, Scene};

// ---------------------------------------------------------------------------------------------
// Scene building

// ---------------------------------------------------------------------------------------------
// Loading

#[test]
fn metallic_roughness_values_load_as_the_reference_brdf_and_special_cases_stay() {
    let dir = TempDir::new("kinds");
    let materials = json!([
        gltf_material([0.5; 3], 0.0, 1.0, 1.0),
        gltf_material([0.5; 3], 1.0, 0.0, 0.0),
        gltf_material([0.5; 3], 0.3, 0.6, 0.0),
        {"pbrMetallicRoughness": {"roughnessFactor": 0.4, "metallicFactor": 0.0},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                        "KHR_materials_ior": {"ior": 1.4}}},
    ]);
    let meshes: Vec<Mesh> = (0..4)
        .map(|m| cuboid([m as f32, 0.0, 0.0], [m as f32 + 0.5, 0.5, 0.5], m))
        .collect();
    let path = GltfScene::new(meshes, materials, looking_down()).write(&dir, "kinds");
    let scene = Scene::load(&path, None).expect("loads");
    let kinds: Vec<MaterialKind> = scene.materials.iter().map(|m| m.kind).collect();
    assert_eq!(
        kinds,
        vec![
            MaterialKind::Lambert,
            MaterialKind::Mirror,
            MaterialKind::MetallicRoughness {
                metallic: 0.3,
                roughness: 0.6
            },
            MaterialKind::RoughDielectric {
                ior: 1.4,
                roughness: 0.4
            },
        ]
    );
    assert_eq!(scene.stats.approximated_materials, 0);
}

/// A missing or undecodable image names the file, the material slot and the texture.
#[test]
fn bad_texture_images_name_the_texture() {
    let dir = TempDir::new("bad-texture");
    let material = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
        "emissiveFactor": [1.0, 1.0, 1.0]}]);
    for (image, expected) in [
        (json!({"uri": "missing.png"}), "cannot read"),
        (
            json!({"uri": "data:image/png;base64,AAAA"}),
            "neither PNG nor JPEG",
        ),
    ] {
        let path = GltfScene::new([plane(0, Some(1.0))], material.clone(), looking_down())
            .extra(json!({"textures": [{"source": 0, "name": "checker"}], "images": [image]}))
            .write(&dir, "bad");
        let message = Scene::load(&path, None).unwrap_err().to_string();
        assert!(
            message.contains("bad.gltf")
                && message.contains("baseColorTexture")
                && message.contains("textures[0] \"checker\"")
                && message.contains(expected),
            "{message}"
        );
    }
}

/// An image embedded in a buffer view (as in GLB files) decodes like the external file.
#[test]
fn images_in_buffer_views_decode() {
    let dir = TempDir::new("view-image");
    write_checker_png(&dir.path("checker.png"));
    let png = std::fs::read(dir.path("checker.png")).unwrap();
    let path = GltfScene::new(
        [plane(0, Some(1.0))],
        json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "emissiveFactor": [1.0, 1.0, 1.0]}]),
        looking_down(),
    )
    .extra(json!({"textures": [{"source": 0}], "images": [{"uri": "checker.png"}]}))
    .write(&dir, "view-image");
    let external = Scene::load(&path, None).expect("external image loads");
    let mut gltf: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let uri = data_uri(&png);
    gltf["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": png.len(), "uri": uri}));
    let views = gltf["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": 1, "byteOffset": 0, "byteLength": png.len()}));
    let view = views.len() - 1;
    gltf["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let embedded = Scene::load(&path, None).expect("embedded image loads");
    assert_eq!(embedded.textures.len(), 1);
    assert_eq!(
        (embedded.textures[0].width, embedded.textures[0].height),
        (CHECKER_SIDE, CHECKER_SIDE)
    );
    assert_eq!(embedded.textures[0].texels, external.textures[0].texels);
    let [r, g, b] = CHECKER_COLORS[checker_cell(0, 0)];
    assert_eq!(embedded.textures[0].texels[0], [r, g, b, 255]);
}

/// A textured material on a primitive without TEXCOORD_0 is an error naming the primitive.
#[test]
fn textures_need_texcoord_0() {
    let dir = TempDir::new("no-uv");
    write_checker_png(&dir.path("checker.png"));
    let path = GltfScene::new(
        [plane(0, None)],
        json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "emissiveFactor": [1.0, 1.0, 1.0]}]),
        looking_down(),
    )
    .extra(json!({"textures": [{"source": 0}], "images": [{"uri": "checker.png"}]}))
    .write(&dir, "no-uv");
    let message = Scene::load(&path, None).unwrap_err().to_string();
    assert!(
        message.contains("no-uv.gltf")
            && message.contains("meshes[0] primitives[0]")
            && message.contains("no TEXCOORD_0"),
        "{message}"
    );
}

/// Energy a single-scattering GGX white metal (F = 1) reflects at normal incidence: what the
/// furnace above loses to the missing multiple scattering (printed for the report). At
/// roughness 1 (alpha 1) D = 1 / pi and V = 0.5 / (cos + 1), so the albedo is exactly
/// integral_0^1 c / (c + 1) dc = 1 - ln 2: a check of the CPU BRDF itself.
#[test]
fn ggx_white_metal_albedo_at_normal_incidence() {
    let mut previous = f64::MAX;
    for roughness in [0.25f32, 0.5, 0.75, 1.0] {
        let brdf = Brdf::new([1.0; 3], 1.0, roughness);
        let n = 2000usize;
        let mut albedo = 0.0;
        for i in 0..n {
            let theta = (i as f64 + 0.5) * 0.5 * PI / n as f64;
            let l = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
            // Isotropic at normal incidence: the integral over phi is 2 pi.
            let f = brdf.eval_vectors(Vec3::Z, Vec3::Z, l)[0];
            albedo += 2.0 * PI * f * theta.cos() * theta.sin() * 0.5 * PI / n as f64;
        }
        eprintln!("white GGX metal, roughness {roughness}: albedo at normal incidence {albedo:.4}");
        assert!(albedo <= 1.0 + 1e-3, "GGX creates energy: {albedo}");
        assert!(albedo < previous, "albedo does not fall with roughness");
        previous = albedo;
    }
    let exact = 1.0 - std::f64::consts::LN_2;
    assert!(
        (previous - exact).abs() < 1e-3,
        "roughness 1: {previous} != 1 - ln 2"
    );
}

/// An emitter with an emissive texture is a light emitting the texture's mean over each
/// triangle: for a checkerboard repeated 20 times, the mean of the two decoded colours.
#[test]
fn emissive_texture_lights_emit_the_mean_texel() {
    let dir = TempDir::new("emissive-light");
    write_checker_png(&dir.path("checker.png"));
    let path = GltfScene::new(
        [plane(0, Some(20.0))],
        json!([{"emissiveFactor": [1.0, 0.5, 2.0], "emissiveTexture": {"index": 0}}]),
        looking_down(),
    )
    .extra(json!({"textures": [{"source": 0}], "images": [{"uri": "checker.png"}]}))
    .write(&dir, "emitter");
    let scene = Scene::load(&path, None).expect("emitter loads");
    let data = sppm::render::SceneData::new(&scene).expect("scene data");
    let factor = [1.0, 0.5, 2.0];
    for light in &data.lights {
        for k in 0..3 {
            let want = factor[k]
                * (srgb_to_linear(CHECKER_COLORS[0][k]) + srgb_to_linear(CHECKER_COLORS[1][k]))
                / 2.0;
            let got = light.emission[k] as f64;
            assert!(
                (got / want - 1.0).abs() <= 0.03,
                "channel {k}: light emits {got}, mean texel {want}"
            );
        }
    }
    assert_eq!(data.lights.len(), 2);
}
