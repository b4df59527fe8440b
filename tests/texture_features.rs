//! Alpha (glTF 2.0 §3.9.4 alphaMode MASK and BLEND), KHR_texture_transform, TEXCOORD_1 and
//! COLOR_0 without a device: the transform matrix of the extension's example, texture coordinate
//! sets and alpha import or fail by name, and the cut-outs of other writers
//! (tests/fixtures/external) import as written. Renders: texture_features_device.rs.

mod common;
#[path = "texture_features/scenes.rs"]
mod scenes;

use common::*;
use scenes::*;
use serde_json::{json, Value};
use sppm::render::RenderPlan;
use sppm::scene::{AlphaMode, Scene, TextureCoordinates};

// ---- import (CPU) ----

/// The extension's own example: offset (0, 1), rotation pi/2, scale 0.5 "utilizes only the lower
/// left quadrant of the source image, rotated clockwise 90 degrees".
#[test]
fn transform_matrix_follows_the_extension_example() {
    let t = TextureCoordinates::from_transform(
        0,
        glam::Vec2::new(0.0, 1.0),
        std::f32::consts::FRAC_PI_2,
        glam::Vec2::splat(0.5),
    );
    let cases = [
        ((0.0, 0.0), (0.0, 1.0)),
        ((1.0, 0.0), (0.0, 0.5)),
        ((0.0, 1.0), (0.5, 1.0)),
        ((1.0, 1.0), (0.5, 0.5)),
    ];
    for ((u, v), (want_u, want_v)) in cases {
        let got = t.apply(glam::Vec2::new(u, v));
        assert!(
            (got.x - want_u).abs() < 1e-6 && (got.y - want_v).abs() < 1e-6,
            "({u}, {v}) -> {got}, want ({want_u}, {want_v})"
        );
        let (ru, rv) = transformed_example(u as f64, v as f64);
        assert!((ru - want_u as f64).abs() < 1e-9 && (rv - want_v as f64).abs() < 1e-9);
    }
}

/// `transformed`'s formula with the example's numbers (checks the test's own formula too).
fn transformed_example(u: f64, v: f64) -> (f64, f64) {
    let (s, c) = std::f64::consts::FRAC_PI_2.sin_cos();
    (c * 0.5 * u + s * 0.5 * v, -s * 0.5 * u + c * 0.5 * v + 1.0)
}

fn import_case(
    dir: &TempDir,
    name: &str,
    material: Value,
    attributes: &[(&str, usize, Vec<f32>)],
) -> Result<Scene, sppm::scene::SceneError> {
    let b = striped_unit_quad(dir, attributes);
    let mut root = texture_json();
    root["materials"] = json!([material]);
    root["scene_extras"] = json!({"environment": {"color": [1.0, 1.0, 1.0]}});
    let path = b.write(dir, name, root);
    Scene::load(&path, None)
}

fn textured(tex_coord: Value) -> Value {
    json!({"name": "paint", "pbrMetallicRoughness": {"baseColorTexture": tex_coord}})
}

#[test]
fn texture_coordinate_sets_and_alpha_import_or_fail_by_name() {
    let dir = TempDir::new("import");
    let uv = || ("TEXCOORD_0", 2, screen_uv());
    // texCoord 2 (and KHR_texture_transform's override to 2) are errors naming material and slot.
    for info in [
        json!({"index": 0, "texCoord": 2}),
        json!({"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 2}}}),
    ] {
        let e =
            import_case(&dir, "set2", textured(info), &[uv()]).expect_err("texCoord 2 is refused");
        let text = e.to_string();
        assert!(
            text.contains("materials[0] \"paint\" baseColorTexture") && text.contains("texCoord 2"),
            "{text}"
        );
    }
    // TEXCOORD_1 read but missing: the primitive's error names the material and the slot.
    let e = import_case(
        &dir,
        "missing1",
        textured(json!({"index": 0, "texCoord": 1})),
        &[uv()],
    )
    .expect_err("missing TEXCOORD_1");
    let text = e.to_string();
    assert!(
        text.contains("meshes[0] primitives[0]")
            && text.contains("\"paint\" baseColorTexture reads TEXCOORD_1"),
        "{text}"
    );
    // TEXCOORD_1 alone suffices for a texture on set 1.
    let scene = import_case(
        &dir,
        "set1",
        textured(json!({"index": 0, "texCoord": 1})),
        &[("TEXCOORD_1", 2, screen_uv())],
    )
    .expect("set 1 loads");
    assert_eq!(scene.materials[0].texture_coordinates.base_color.set, 1);
    let uvs = scene.triangles[0]
        .attributes
        .texcoords1
        .expect("TEXCOORD_1 kept");
    assert_eq!(uvs[0], glam::Vec2::new(0.0, 1.0));
    assert!(scene.triangles[0].texcoords.is_none());
    // A rotation beyond f32 (the parser's error), COLOR_0 above 1, a negative alphaCutoff:
    // errors by name.
    let bad_transform =
        textured(json!({"index": 0, "extensions": {"KHR_texture_transform": {"rotation": 1e39}}}));
    let e = import_case(&dir, "huge", bad_transform, &[uv()]).expect_err("rotation beyond f32");
    assert!(e.to_string().contains("number out of range"), "{e}");
    let e = import_case(
        &dir,
        "color",
        json!({}),
        &[(
            "COLOR_0",
            3,
            vec![0.5, 0.5, 0.5, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )],
    )
    .expect_err("COLOR_0 above 1");
    assert!(e.to_string().contains("(COLOR_0): colour 1"), "{e}");
    let e = import_case(
        &dir,
        "cutoff",
        json!({"alphaMode": "MASK", "alphaCutoff": -0.5}),
        &[],
    )
    .expect_err("negative cutoff");
    assert!(
        e.to_string().contains("materials[0]") && e.to_string().contains("alphaCutoff -0.5"),
        "{e}"
    );
    // Defaults: MASK cuts at 0.5; VEC3 COLOR_0 has alpha 1; an emissive MASK material is opaque
    // and counted as approximated.
    let scene = import_case(
        &dir,
        "defaults",
        json!({"alphaMode": "MASK"}),
        &[("COLOR_0", 3, vec![0.25; 12])],
    )
    .expect("loads");
    assert_eq!(
        scene.materials[0].alpha_mode,
        AlphaMode::Mask { cutoff: 0.5 }
    );
    assert_eq!(
        scene.triangles[0].attributes.colors.expect("COLOR_0")[0],
        glam::Vec4::new(0.25, 0.25, 0.25, 1.0)
    );
    let scene = import_case(
        &dir,
        "emissive",
        json!({"alphaMode": "BLEND", "emissiveFactor": [1.0, 1.0, 1.0]}),
        &[],
    )
    .expect("loads");
    assert_eq!(scene.materials[0].alpha_mode, AlphaMode::Opaque);
    assert_eq!(scene.stats.approximated_materials, 1);
    let plan = RenderPlan::new(&scene, &settings(8, 8, 64));
    assert!(!plan.has_alpha && !plan.has_vertex_colors);
}

/// Both writers' files import as the layout says: a MASK screen (cutoff 0.5) whose texture is
/// scaled 4 x by KHR_texture_transform, and the floor's COLOR_0 (pygltflib: normalized bytes,
/// glTF-Transform: floats) at its corners.
#[test]
fn external_cutouts_import_as_written() {
    for (file, scene) in external_cutouts() {
        let screen = scene
            .materials
            .iter()
            .find(|m| m.name == "screen")
            .expect("screen");
        assert_eq!(screen.alpha_mode, AlphaMode::Mask { cutoff: 0.5 }, "{file}");
        assert_eq!(
            screen.texture_coordinates.base_color.transform,
            [[4.0, 0.0, 0.0], [0.0, 4.0, 0.0]],
            "{file}"
        );
        let floor = scene
            .triangles
            .iter()
            .find(|t| t.attributes.colors.is_some())
            .expect("COLOR_0");
        for (corner, color) in floor
            .positions
            .iter()
            .zip(floor.attributes.colors.expect("colors"))
        {
            let want = FLOOR_COLORS[(corner.z > 0.0) as usize];
            assert!(
                (color - glam::Vec4::from(want)).abs().max_element() < 1e-6,
                "{file}: {color} at {corner}"
            );
        }
    }
}
