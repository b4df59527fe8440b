//! Normal maps (glTF 2.0 §3.9.3, issue 11 item 4) and KHR_materials_volume (item 5) without a
//! device: the files of other writers import as written, bad tangents and volumes are named
//! errors, a normal map on TEXCOORD_1 is approximated and volume defaults absorb nothing. Their
//! renders against analytic images: normal_maps_volume_device.rs.

mod common;
#[path = "normal_maps_volume/scenes.rs"]
mod scenes;

use common::gltf::{cuboid, sun, Camera, GltfScene};
use common::*;
use glam::Vec3;
use scenes::*;
use serde_json::{json, Value};
use sppm::scene::Scene;

// ---------------------------------------------------------------------------------------------
// Scene building

/// What each writer's file says, as the importer reads it: the map and its scale, the plane's
/// tangents (+X, bitangent sign +1, whether given or generated), the slab's sigma_a.
#[test]
fn external_normal_map_and_volume_files_import() {
    for file in NORMAL_MAP_FIXTURES {
        let scene = fixture(file);
        assert!(scene.has_normal_maps(), "{file}");
        let material = &scene.materials[0];
        assert_eq!(material.normal_scale, FIXTURE_NORMAL_SCALE as f32, "{file}");
        let texture = &scene.textures[material.textures.normal.expect("normal map")];
        assert_eq!(texture.texels[0][..3], FIXTURE_TEXEL, "{file}");
        for t in &scene.triangles {
            for tangent in t.tangents.expect("tangents") {
                let error = (tangent.truncate() - Vec3::X).length();
                assert!(error < 1e-6, "{file}: tangent {tangent}");
                assert_eq!(tangent.w, 1.0, "{file}: bitangent sign");
            }
        }
    }
    for file in VOLUME_FIXTURES {
        let scene = fixture(file);
        assert!(scene.has_volume(), "{file}");
        let sigma = scene.materials[0].absorption;
        for (c, color) in ATTENUATION_COLOR.iter().enumerate() {
            let expected = -color.ln() / SLAB_THICKNESS as f64;
            let error = (sigma[c] as f64 / expected - 1.0).abs();
            assert!(
                error < 1e-6,
                "{file}: sigma_a[{c}] = {}, expected {expected}",
                sigma[c]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input

/// The normal-mapped plane (TANGENT given) and the absorbing slab written to `dir`, each then
/// edited by `edit`, loaded: the error's text, or "loaded".
fn load_edited(dir: &TempDir, name: &str, volume: bool, edit: impl Fn(&mut Value)) -> String {
    let path = if volume {
        let slab = cuboid([-0.5; 3], [0.5; 3], 0);
        GltfScene::new(
            [slab],
            json!([glass(true)]),
            Camera::looking(Vec3::new(0.0, 0.0, 3.0), Vec3::NEG_Z, 0.5),
        )
        .lights([sun(Vec3::NEG_Z, 1.0)])
        .extensions(VOLUME_EXTENSIONS)
        .write(dir, name)
    } else {
        let mut plane = uv_floor(1.0, 0.0, 0);
        plane.tangents = Some(vec![[1.0, 0.0, 0.0, 1.0]; 4]);
        let material = json!([{"normalTexture": {"index": 0}}]);
        GltfScene::new(
            [plane],
            material,
            Camera::looking(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y, 0.3),
        )
        .lights([sun(Vec3::NEG_Y, 1.0)])
        .images([png_of([128, 128, 255])])
        .write(dir, name)
    };
    let mut gltf: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    edit(&mut gltf);
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    match Scene::load(&path, None) {
        Ok(_) => "loaded".into(),
        Err(e) => e.to_string(),
    }
}

/// Every bad normal-map or volume input is an error naming the file and the element.
#[test]
fn bad_tangents_and_volumes_are_named_errors() {
    let dir = TempDir::new("bad-input");
    let tangent_accessor = |gltf: &Value| {
        gltf["meshes"][0]["primitives"][0]["attributes"]["TANGENT"]
            .as_u64()
            .unwrap() as usize
    };
    // TANGENT with w = 0: rewrite the buffer's first tangent.
    let zero_w = load_edited(&dir, "tangent-w", false, |gltf| {
        let view = gltf["accessors"][tangent_accessor(gltf)]["bufferView"]
            .as_u64()
            .unwrap() as usize;
        let offset = gltf["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize;
        let uri = gltf["buffers"][0]["uri"].as_str().unwrap().to_string();
        use base64::Engine;
        let engine = base64::engine::general_purpose::STANDARD;
        let mut bytes = engine.decode(uri.split(',').nth(1).unwrap()).unwrap();
        bytes[offset + 12..offset + 16].copy_from_slice(&0f32.to_le_bytes());
        gltf["buffers"][0]["uri"] = json!(data_uri(&bytes));
    });
    assert!(
        zero_w.contains("(TANGENT)")
            && zero_w.contains("tangent 0")
            && zero_w.contains("w +1 or -1"),
        "{zero_w}"
    );
    assert!(zero_w.contains("tangent-w.gltf"), "{zero_w}");
    // TANGENT as a VEC3.
    let vec3 = load_edited(&dir, "tangent-vec3", false, |gltf| {
        let accessor = tangent_accessor(gltf);
        gltf["accessors"][accessor]["type"] = json!("VEC3");
    });
    assert!(
        vec3.contains("(TANGENT)") && vec3.contains("Vec3"),
        "{vec3}"
    );
    // A normal map without TEXCOORD_0.
    let no_uv = load_edited(&dir, "no-uv", false, |gltf| {
        gltf["meshes"][0]["primitives"][0]["attributes"]
            .as_object_mut()
            .unwrap()
            .remove("TEXCOORD_0");
    });
    assert!(no_uv.contains("no TEXCOORD_0"), "{no_uv}");
    // attenuationColor above 1, attenuationDistance 0 or negative.
    let volume = |gltf: &mut Value, key: &str, value: Value| {
        gltf["materials"][0]["extensions"]["KHR_materials_volume"][key] = value;
    };
    let color = load_edited(&dir, "color", true, |g| {
        volume(g, "attenuationColor", json!([1.5, 0.5, 0.5]))
    });
    assert!(
        color.contains("materials[0]")
            && color.contains("KHR_materials_volume")
            && color.contains("attenuationColor"),
        "{color}"
    );
    for distance in [0.0, -1.0] {
        let message = load_edited(&dir, "distance", true, |g| {
            volume(g, "attenuationDistance", json!(distance))
        });
        assert!(
            message.contains("attenuationDistance") && message.contains("positive"),
            "{message}"
        );
    }
    // Both files load once repaired (the errors above are the edits').
    assert_eq!(load_edited(&dir, "plane", false, |_| {}), "loaded");
    assert_eq!(load_edited(&dir, "slab", true, |_| {}), "loaded");
}

/// A normalTexture on TEXCOORD_1 is rendered with TEXCOORD_0 and counted as approximated, as
/// the other textures on other sets are; a glTF without KHR_materials_volume has no absorption,
/// and an infinite attenuationDistance (the default) none either.
#[test]
fn normal_map_on_texcoord_1_is_approximated_and_volume_defaults_absorb_nothing() {
    let dir = TempDir::new("defaults");
    let mut plane = uv_floor(1.0, 0.0, 0);
    plane.tangents = Some(vec![[1.0, 0.0, 0.0, 1.0]; 4]);
    let path = GltfScene::new(
        [plane],
        json!([{"normalTexture": {"index": 0, "texCoord": 1}}]),
        Camera::looking(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y, 0.3),
    )
    .lights([sun(Vec3::NEG_Y, 1.0)])
    .images([png_of([128, 128, 255])])
    .write(&dir, "texcoord1");
    let scene = Scene::load(&path, None).expect("loads");
    assert_eq!(scene.stats.approximated_materials, 1);
    assert!(scene.has_normal_maps());
    let slab = cuboid([-0.5; 3], [0.5; 3], 0);
    let mut material = glass(true);
    material["extensions"]["KHR_materials_volume"]
        .as_object_mut()
        .unwrap()
        .remove("attenuationDistance");
    let path = GltfScene::new(
        [slab],
        json!([material]),
        Camera::looking(Vec3::new(0.0, 0.0, 3.0), Vec3::NEG_Z, 0.5),
    )
    .lights([sun(Vec3::NEG_Z, 1.0)])
    .extensions(VOLUME_EXTENSIONS)
    .write(&dir, "infinite");
    let scene = Scene::load(&path, None).expect("loads");
    assert_eq!(scene.materials[0].absorption, Vec3::ZERO);
    assert!(!scene.has_volume());
}
