//! Scene import and BVH tests (CPU only): the bundled scenes load with the facts in their
//! `scene_info.json`, bad input gives errors naming the file and element, and the BVH finds the
//! same closest hits as a brute-force search.

mod common;

use std::path::{Path, PathBuf};

use common::gltf::{GltfBuffer, Mesh};
use common::{expect_error_any_case, geometry_bytes};
use glam::Vec3;
use serde_json::{json, Value};
use sppm::interface::BvhChild;
use sppm::scene::{bvh, MaterialKind, Scene, SceneError, Triangle};

// ---------------------------------------------------------------------------------------------
// helpers

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .join("scene.gltf")
}

fn load_bundled(name: &str) -> Scene {
    match Scene::load(&bundled(name), None) {
        Ok(scene) => scene,
        Err(e) => panic!("{name}: {e}"),
    }
}

/// A fresh, empty folder for one test, under the target directory (emptied by the next run),
/// not the system's temporary folder, which the tests would fill run after run.
fn temp_folder(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scene-import-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn approx(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() <= 1e-5 * (1.0 + b.abs().max_element())
}

/// Unit quad in the z = 0 plane, counter-clockwise seen from +Z.
const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];
const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// A small valid scene: one emissive mesh, a perspective camera, geometry in a data: URI
/// (accessor 0 the positions, 1 the indices; view 0 the positions, 1 the indices).
fn minimal_gltf(positions: &[[f32; 3]], indices: &[u32]) -> Value {
    minimal_gltf_of(&Mesh::new(positions.to_vec(), indices.to_vec(), 0))
}

/// `minimal_gltf` with `mesh`'s attributes (accessor 0 its positions, then its other attributes,
/// then its indices).
fn minimal_gltf_of(mesh: &Mesh) -> Value {
    let mut buffer = GltfBuffer::default();
    let shape = buffer.primitive(mesh);
    buffer.with_members(json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"name": "test", "nodes": [0, 1]}],
        "nodes": [
            {"name": "shape", "mesh": 0},
            {"name": "cam_node", "camera": 0, "translation": [0.5, 0.5, 3.0]}
        ],
        "cameras": [{"name": "main", "type": "perspective",
                     "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.01}}],
        "meshes": [{"name": "shape", "primitives": [shape]}],
        "materials": [{"name": "lamp",
            "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "emissiveFactor": [1.0, 1.0, 1.0]}],
    }))
}

fn quad_gltf() -> Value {
    minimal_gltf(&QUAD, &QUAD_INDICES)
}

/// Writes `scene.gltf` (and any extra files) into a fresh folder and returns its path.
fn write_scene(test: &str, gltf: &Value, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = temp_folder(test);
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(gltf).unwrap()).unwrap();
    path
}

fn load_test(test: &str, gltf: &Value) -> Result<Scene, SceneError> {
    Scene::load(&write_scene(test, gltf, &[]), None)
}

// ---------------------------------------------------------------------------------------------
// bundled scenes (facts from scenes/*/scene_info.json)

#[test]
fn cornell_loads_with_its_light() {
    let scene = load_bundled("cornell");
    assert_eq!(scene.triangles.len(), 32);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 0);
    assert_eq!(scene.stats.approximated_materials, 0);
    assert_eq!(scene.image_size, Some((256, 256)));
    assert_eq!(scene.image_size(None, None), (256, 256));
    assert!((scene.camera.yfov - 0.686_047_9).abs() < 1e-6);
    assert_eq!(scene.camera.aspect_ratio, Some(1.0));
    assert!(scene.point_lights.is_empty());

    let light = scene.materials.iter().find(|m| m.name == "light").unwrap();
    assert!(
        approx(light.emission, Vec3::new(17.0, 12.0, 4.0)),
        "{:?}",
        light.emission
    );
    assert_eq!(light.kind, MaterialKind::Lambert);
    assert_eq!(scene.emissive_triangle_count(), 2);
    // The light faces down into the box: its counter-clockwise normal is -Y.
    for t in scene
        .triangles
        .iter()
        .filter(|t| scene.materials[t.material as usize].is_emissive())
    {
        let [p0, p1, p2] = t.positions;
        let n = (p1 - p0).cross(p2 - p0).normalize();
        assert!(n.y < -0.99, "light normal {n}");
    }
    // The camera sits in front of the open side and looks into the box (+Z).
    let forward = -scene.camera.world_from_camera.z_axis.truncate();
    assert!(approx(forward, Vec3::Z), "forward {forward}");
    assert!(scene.bounds_min.y.abs() < 1e-3 && (scene.bounds_max.y - 0.5488).abs() < 1e-3);
}

#[test]
fn cornell_spheres_has_mirror_and_glass() {
    let scene = load_bundled("cornell-spheres");
    assert_eq!(scene.triangles.len(), 5772);
    assert_eq!(scene.image_size, Some((256, 256)));
    let mirror = scene.materials.iter().find(|m| m.name == "mirror").unwrap();
    assert_eq!(mirror.kind, MaterialKind::Mirror);
    assert!(approx(mirror.base_color, Vec3::splat(0.95)));
    let glass = scene.materials.iter().find(|m| m.name == "glass").unwrap();
    assert_eq!(glass.kind, MaterialKind::Dielectric { ior: 1.5 });
    assert_eq!(scene.stats.approximated_materials, 0);
    let uses = |name: &str| {
        scene
            .triangles
            .iter()
            .filter(|t| scene.materials[t.material as usize].name == name)
            .count()
    };
    assert_eq!(uses("mirror"), 2880);
    assert_eq!(uses("glass"), 2880);
    assert!(scene.triangles.iter().all(|t| t.normals.is_none()));
    // The glass sphere is wound outward, so its CCW normal tells entering from leaving.
    let glass_triangles: Vec<&Triangle> = scene
        .triangles
        .iter()
        .filter(|t| scene.materials[t.material as usize].name == "glass")
        .collect();
    let center = glass_triangles
        .iter()
        .flat_map(|t| t.positions)
        .fold(Vec3::ZERO, |a, p| a + p)
        / (3 * glass_triangles.len()) as f32;
    for t in glass_triangles {
        let [p0, p1, p2] = t.positions;
        let outward = (p0 + p1 + p2) / 3.0 - center;
        assert!(
            (p1 - p0).cross(p2 - p0).dot(outward) > 0.0,
            "inward glass triangle"
        );
    }
}

#[test]
fn furnace_is_an_emissive_sphere_with_inward_normals() {
    let scene = load_bundled("furnace");
    assert_eq!(scene.triangles.len(), 2000);
    assert_eq!(scene.emissive_triangle_count(), 2000);
    assert_eq!(scene.image_size, Some((256, 256)));
    assert!((scene.camera.yfov - std::f32::consts::FRAC_PI_3).abs() < 1e-6);
    let material = &scene.materials[0];
    assert!(approx(material.emission, Vec3::ONE));
    assert!(approx(material.base_color, Vec3::splat(0.5)));
    for t in &scene.triangles {
        let [p0, p1, p2] = t.positions;
        let centroid = (p0 + p1 + p2) / 3.0;
        assert!(
            (p1 - p0).cross(p2 - p0).dot(centroid) < 0.0,
            "outward triangle"
        );
    }
}

#[test]
fn plane_point_has_its_point_light() {
    let scene = load_bundled("plane-point");
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.image_size, Some((320, 240)));
    assert!((scene.camera.aspect_ratio.unwrap() - 4.0 / 3.0).abs() < 1e-6);
    assert!((scene.camera.yfov - std::f32::consts::FRAC_PI_3).abs() < 1e-6);
    assert_eq!(scene.point_lights.len(), 1);
    let light = &scene.point_lights[0];
    assert!(approx(light.position, Vec3::new(0.4, 1.0, 0.25)));
    assert!(approx(light.intensity, Vec3::new(10.0, 8.0, 6.0)));
    assert_eq!(scene.emissive_triangle_count(), 0);
    // Looking straight down with image-up = -Z.
    let m = scene.camera.world_from_camera;
    assert!(approx(-m.z_axis.truncate(), -Vec3::Y));
    assert!(approx(m.y_axis.truncate(), -Vec3::Z));
    assert!(approx(m.w_axis.truncate(), Vec3::new(0.0, 2.0, 0.0)));
    // The bounds include the light.
    assert!(scene.bounds_max.y >= 1.0);
}

// ---------------------------------------------------------------------------------------------
// valid edge cases

#[test]
fn minimal_scene_loads_from_data_uri() {
    let scene = load_test("minimal", &quad_gltf()).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.camera.name, "main");
    assert_eq!(scene.camera.aspect_ratio, Some(1.5));
    assert_eq!(scene.image_size, None);
    assert_eq!(scene.materials[0].name, "lamp");
    assert_eq!(scene.bounds_min, Vec3::ZERO);
    assert_eq!(scene.bounds_max, Vec3::new(1.0, 1.0, 0.0));
}

#[test]
fn external_buffer_file_loads() {
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!("sub%20dir/../geometry.bin");
    let bytes = geometry_bytes(&QUAD, &QUAD_INDICES);
    let path = write_scene("external", &gltf, &[("geometry.bin", &bytes)]);
    std::fs::create_dir_all(path.parent().unwrap().join("sub dir")).unwrap();
    let scene = Scene::load(&path, None).unwrap();
    assert_eq!(scene.triangles.len(), 2);
}

#[test]
fn glb_binary_chunk_loads() {
    let mut gltf = quad_gltf();
    let bin = geometry_bytes(&QUAD, &QUAD_INDICES);
    gltf["buffers"][0] = json!({"byteLength": bin.len()});
    let mut json_chunk = serde_json::to_vec(&gltf).unwrap();
    while json_chunk.len() % 4 != 0 {
        json_chunk.push(b' ');
    }
    let mut bin_chunk = bin.clone();
    while bin_chunk.len() % 4 != 0 {
        bin_chunk.push(0);
    }
    let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let mut glb = Vec::new();
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend((total as u32).to_le_bytes());
    glb.extend((json_chunk.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(&json_chunk);
    glb.extend((bin_chunk.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(&bin_chunk);
    let dir = temp_folder("glb");
    let path = dir.join("scene.glb");
    std::fs::write(&path, glb).unwrap();
    let scene = Scene::load(&path, None).unwrap();
    assert_eq!(scene.triangles.len(), 2);
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 2.0, 2.0],
        [0.1, 0.2, 0.3],
        [0.3, 0.6, 0.9],
    ];
    // good, repeated vertex, collinear, good again (reversed)
    let indices = [0, 1, 2, 0, 1, 1, 0, 4, 5, 0, 2, 1];
    let scene = load_test("degenerate", &minimal_gltf(&positions, &indices)).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 2);
    assert!(scene.triangles.iter().all(|t| t.area() > 0.4));
}

#[test]
fn node_transforms_compose_and_mirroring_keeps_the_ccw_normal() {
    let mut gltf = quad_gltf();
    // parent: translate; child: mirror in X and scale Z. Object normal +Z stays +Z in world.
    gltf["scenes"][0]["nodes"] = json!([2, 1]);
    gltf["nodes"][0]["scale"] = json!([-2.0, 1.0, 3.0]);
    gltf["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "parent", "translation": [10.0, 0.0, 0.0], "children": [0]}));
    let scene = load_test("mirror", &gltf).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert!(approx(scene.bounds_min, Vec3::new(8.0, 0.0, 0.0)));
    assert!(approx(scene.bounds_max, Vec3::new(10.0, 1.0, 0.0)));
    for t in &scene.triangles {
        let [p0, p1, p2] = t.positions;
        let n = (p1 - p0).cross(p2 - p0).normalize();
        assert!(approx(n, Vec3::Z), "mirrored triangle normal {n}");
    }
}

#[test]
fn normals_use_the_inverse_transpose() {
    // The quad with all normals (1, 0, 1)/sqrt2 on a plane; scale x by 2.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let mesh = Mesh {
        normals: Some(vec![[h, 0.0, h]; 4]),
        ..Mesh::new(QUAD.to_vec(), QUAD_INDICES.to_vec(), 0)
    };
    let mut gltf = minimal_gltf_of(&mesh);
    gltf["nodes"][0]["scale"] = json!([2.0, 1.0, 1.0]);
    let scene = load_test("normals", &gltf).unwrap();
    let expected = Vec3::new(0.5, 0.0, 1.0).normalize();
    for t in &scene.triangles {
        for n in t.normals.unwrap() {
            assert!(approx(n, expected), "normal {n}");
        }
    }
}

#[test]
fn primitive_without_material_gets_the_default_material() {
    let mut gltf = quad_gltf();
    gltf["meshes"][0]["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("material");
    // Keep a light so the scene is valid.
    gltf["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    gltf["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 2.0}]}});
    let scene = load_test("default-material", &gltf).unwrap();
    let material = &scene.materials[scene.triangles[0].material as usize];
    assert_eq!(material.name, "default");
    // The default material (metallic 1, roughness 1) is the glTF reference BRDF, exactly.
    assert_eq!(
        material.kind,
        MaterialKind::MetallicRoughness {
            metallic: 1.0,
            roughness: 1.0
        }
    );
    assert_eq!(material.base_color, Vec3::ONE);
    assert!(!material.is_emissive());
    assert_eq!(scene.stats.approximated_materials, 0);
    assert_eq!(scene.point_lights[0].intensity, Vec3::splat(2.0));
}

#[test]
fn camera_can_be_picked_by_camera_or_node_name() {
    let mut gltf = quad_gltf();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    gltf["cameras"].as_array_mut().unwrap().push(json!({
        "name": "side", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}));
    gltf["nodes"].as_array_mut().unwrap().push(json!({
        "name": "side_node", "camera": 1, "translation": [5.0, 0.0, 0.0], "scale": [3.0, 3.0, 3.0],
        "rotation": [0.0, h, 0.0, h]}));
    gltf["scenes"][0]["nodes"] = json!([0, 1, 2]);
    let path = write_scene("camera-name", &gltf, &[]);
    assert_eq!(Scene::load(&path, None).unwrap().camera.name, "main");
    for name in ["side", "side_node"] {
        let camera = Scene::load(&path, Some(name)).unwrap().camera;
        assert_eq!(camera.name, "side");
        assert_eq!(camera.yfov, 0.5);
        // Scale removed: a rotation of 90 degrees about Y plus the translation.
        let m = camera.world_from_camera;
        assert!(approx(m.x_axis.truncate(), -Vec3::Z), "{m}");
        assert!(approx(m.y_axis.truncate(), Vec3::Y), "{m}");
        assert!(approx(m.z_axis.truncate(), Vec3::X), "{m}");
        assert!(approx(m.w_axis.truncate(), Vec3::new(5.0, 0.0, 0.0)), "{m}");
    }
}

// ---------------------------------------------------------------------------------------------
// bad input: each error names the file and the element

#[test]
fn missing_buffer_file() {
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!("scene.bin");
    let result = load_test("missing-buffer", &gltf);
    expect_error_any_case(result, "buffers[0] uri \"scene.bin\"", "cannot read");
}

#[test]
fn buffer_shorter_than_byte_length() {
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!("scene.bin");
    let bytes = geometry_bytes(&QUAD, &QUAD_INDICES);
    let path = write_scene("short-buffer", &gltf, &[("scene.bin", &bytes[..40])]);
    expect_error_any_case(
        Scene::load(&path, None),
        "buffers[0]",
        "shorter than its byteLength",
    );
}

#[test]
fn index_out_of_range() {
    let gltf = minimal_gltf(&QUAD, &[0, 1, 2, 0, 2, 7]);
    let result = load_test("index-range", &gltf);
    expect_error_any_case(result, "accessor 1 (indices)", "out of range");
}

#[test]
fn accessor_out_of_range_of_its_buffer_view() {
    let mut gltf = quad_gltf();
    gltf["accessors"][0]["count"] = json!(5);
    let result = load_test("accessor-range", &gltf);
    let e = expect_error_any_case(result, "accessor 0 (POSITION)", "bufferView 0");
    assert!(
        e.element.contains("meshes[0] \"shape\" primitives[0]"),
        "{e}"
    );
}

#[test]
fn buffer_view_out_of_range_of_its_buffer() {
    let mut gltf = quad_gltf();
    gltf["bufferViews"][1]["byteOffset"] = json!(1000);
    let result = load_test("view-range", &gltf);
    expect_error_any_case(result, "accessor 1 (indices)", "exceeds buffers[0]");
}

#[test]
fn position_index_out_of_range_does_not_panic() {
    let mut gltf = quad_gltf();
    gltf["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
    let result = load_test("position-index", &gltf);
    expect_error_any_case(
        result,
        "primitives[0] POSITION",
        "accessor 99 does not exist",
    );
}

#[test]
fn nan_vertex() {
    let mut positions = QUAD;
    positions[2][1] = f32::NAN;
    let result = load_test("nan", &minimal_gltf(&positions, &QUAD_INDICES));
    expect_error_any_case(result, "accessor 0 (POSITION)", "vertex 2 is not finite");
}

#[test]
fn unsupported_required_extension() {
    let mut gltf = quad_gltf();
    gltf["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    gltf["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    let result = load_test("extension", &gltf);
    expect_error_any_case(
        result,
        "extensionsRequired[0]",
        "KHR_draco_mesh_compression",
    );
}

#[test]
fn no_light() {
    let mut gltf = quad_gltf();
    gltf["materials"][0]["emissiveFactor"] = json!([0.0, 0.0, 0.0]);
    expect_error_any_case(load_test("no-light", &gltf), "scenes[0]", "no light");
}

/// Lights that emit nothing (zero intensity, a zero-strength or black map) are no light: the
/// import says so, rather than the render's "lights emit no power" later (found by fuzzing).
#[test]
fn lights_that_emit_nothing_are_no_light() {
    let mut gltf = quad_gltf();
    gltf["materials"][0]["emissiveFactor"] = json!([0.0, 0.0, 0.0]);
    gltf["nodes"][1]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    for (kind, intensity) in [("point", 0.0), ("spot", -0.0), ("directional", 0.0)] {
        gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": [
            {"type": kind, "intensity": intensity, "spot": {"outerConeAngle": 0.5}}]}});
        expect_error_any_case(load_test("dark-light", &gltf), "scenes[0]", "no light");
    }
    gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "point", "intensity": 1.0}]}});
    assert!(load_test("dark-light", &gltf).is_ok());

    let mut gltf = quad_gltf();
    gltf["materials"][0]["emissiveFactor"] = json!([0.0, 0.0, 0.0]);
    let mut sky = sppm::output::Image::new(2, 1);
    let write = |sky: &sppm::output::Image, strength: f64| {
        let mut gltf = gltf.clone();
        gltf["scenes"][0]["extras"] =
            json!({"environment": {"map": "sky.exr", "strength": strength}});
        let dir = temp_folder("dark-map");
        sppm::output::write_exr(&dir.join("sky.exr"), sky, &[], &[]).expect("map written");
        let path = dir.join("scene.gltf");
        std::fs::write(&path, serde_json::to_vec(&gltf).expect("JSON")).expect("scene written");
        Scene::load(&path, None)
    };
    expect_error_any_case(write(&sky, 1.0), "scenes[0]", "no light");
    sky.set(1, 0, [0.0, 0.5, 0.0]);
    expect_error_any_case(write(&sky, 0.0), "scenes[0]", "no light");
    assert!(write(&sky, 1.0).is_ok());
}

/// A file without a camera renders from the automatic camera (`AUTO_CAMERA_RULE`): every
/// corner of the triangles' bounding box lies inside its vertical and horizontal field of view
/// (a square image), in front of it.
#[test]
fn no_camera_gives_the_automatic_camera_framing_the_bounds() {
    let mut gltf = quad_gltf();
    gltf["scenes"][0]["nodes"] = json!([0]);
    for (test, gltf) in [
        ("no-camera", gltf.clone()),
        ("no-camera-cube", {
            let mut g = gltf.clone();
            g["nodes"][0]["scale"] = json!([3.0, 0.5, 7.0]);
            g["nodes"][0]["translation"] = json!([-2.0, 4.0, 1.0]);
            g
        }),
    ] {
        let scene = load_test(test, &gltf).expect("a scene without a camera loads");
        let camera = &scene.camera;
        assert!(
            camera.automatic && camera.name == "auto" && camera.lens.is_none(),
            "{test}"
        );
        assert_eq!(camera.yfov, sppm::scene::AUTO_CAMERA_YFOV);
        let camera_from_world = camera.world_from_camera.inverse();
        let tan_half = (0.5 * camera.yfov).tan();
        let (min, max) = (
            scene
                .triangles
                .iter()
                .flat_map(|t| t.positions)
                .fold(Vec3::INFINITY, Vec3::min),
            scene
                .triangles
                .iter()
                .flat_map(|t| t.positions)
                .fold(Vec3::NEG_INFINITY, Vec3::max),
        );
        for corner in 0..8 {
            let pick = |bit: usize, lo: f32, hi: f32| if corner >> bit & 1 == 1 { hi } else { lo };
            let world = Vec3::new(
                pick(0, min.x, max.x),
                pick(1, min.y, max.y),
                pick(2, min.z, max.z),
            );
            let p = camera_from_world.transform_point3(world);
            assert!(p.z < 0.0, "{test}: corner {world} behind the camera");
            let (x, y) = (p.x / -p.z, p.y / -p.z);
            assert!(
                x.abs() <= tan_half && y.abs() <= tan_half,
                "{test}: {world} outside ({x}, {y})"
            );
        }
    }
}

/// `--camera auto` overrides the file's camera; `--camera 1` picks `cameras[1]`; an unknown
/// name lists the cameras, `auto` among them.
#[test]
fn camera_auto_index_and_unknown_name() {
    let mut gltf = quad_gltf();
    gltf["cameras"].as_array_mut().unwrap().push(json!({
        "name": "side", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}));
    gltf["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "side_node", "camera": 1}));
    gltf["scenes"][0]["nodes"] = json!([0, 1, 2]);
    let path = write_scene("camera-choice", &gltf, &[]);
    assert!(Scene::load(&path, Some("auto")).unwrap().camera.automatic);
    let by_index = Scene::load(&path, Some("1")).unwrap().camera;
    assert!(!by_index.automatic && by_index.name == "side");
    assert_eq!(Scene::load(&path, Some("0")).unwrap().camera.name, "main");
    let e = expect_error_any_case(
        Scene::load(&path, Some("front")),
        "camera",
        "named \"front\"",
    );
    let text = e.to_string();
    for listed in ["cameras[0] \"main\"", "cameras[1] \"side\"", "auto"] {
        assert!(text.contains(listed), "{listed} not in {text}");
    }
}

fn with_environment(value: &str, strength: f32) -> sppm::scene::LoadOptions {
    sppm::scene::LoadOptions {
        camera: None,
        environment: Some(sppm::scene::EnvironmentOverride {
            value: value.to_string(),
            strength,
        }),
    }
}

/// `--environment` lights a scene that has no light of its own (and replaces a scene's
/// environment): a grey radiance, r,g,b times the strength, or an EXR map; black is no light;
/// bad values name the option. The scene's content hash changes with it (checkpoints).
#[test]
fn environment_from_the_command_line() {
    let mut gltf = quad_gltf();
    gltf["materials"][0]["emissiveFactor"] = json!([0.0, 0.0, 0.0]);
    let path = write_scene("environment-option", &gltf, &[]);
    let e = expect_error_any_case(Scene::load(&path, None), "scenes[0]", "no light");
    assert!(e.to_string().contains("--environment 1"), "{e}");
    let grey = Scene::load_with(&path, &with_environment("1", 1.0)).unwrap();
    let radiance = |s: &Scene| s.environment.as_ref().map(|e| e.radiance);
    assert_eq!(radiance(&grey), Some(Vec3::ONE));
    let coloured = Scene::load_with(&path, &with_environment("0.5, 1,2", 2.0)).unwrap();
    assert_eq!(radiance(&coloured), Some(Vec3::new(1.0, 2.0, 4.0)));
    assert_ne!(grey.content_hash, coloured.content_hash);
    let map_path = path.with_file_name("sky.exr");
    let sky = sppm::output::Image::from_pixels(4, 2, vec![[0.25, 0.5, 1.0]; 8]).unwrap();
    sppm::output::write_exr(&map_path, &sky, &[], &[]).unwrap();
    let mapped =
        Scene::load_with(&path, &with_environment(map_path.to_str().unwrap(), 3.0)).unwrap();
    let environment = mapped.environment.as_ref().expect("a map");
    assert_eq!(environment.radiance, Vec3::splat(3.0));
    assert_eq!(
        environment.map.as_ref().map(|m| (m.width, m.height)),
        Some((4, 2))
    );
    for (value, strength, message) in [
        ("0", 1.0, "no light"),
        ("1", 0.0, "no light"),
        (
            "1,2",
            1.0,
            "give one radiance, three (r,g,b) or an .exr file",
        ),
        ("-1", 1.0, "radiance must be non-negative and finite"),
        ("1", f32::NAN, "must be a non-negative finite number"),
        (
            "missing.exr",
            1.0,
            "neither a radiance (1), r,g,b, nor a usable .exr map",
        ),
    ] {
        let result = Scene::load_with(&path, &with_environment(value, strength));
        let element = if message == "no light" {
            "scenes[0]"
        } else {
            "--environment"
        };
        expect_error_any_case(result, element, message);
    }
}

#[test]
fn no_triangles() {
    let positions = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]];
    let result = load_test("no-triangles", &minimal_gltf(&positions, &[0, 1, 2]));
    expect_error_any_case(result, "scenes[0]", "no triangles (1 degenerate triangle");
}

#[test]
fn buffer_uri_leaving_the_folder() {
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!("../outside.bin");
    let path = write_scene("outside", &gltf, &[]);
    // The file exists, so only the URI check can refuse it.
    let bytes = geometry_bytes(&QUAD, &QUAD_INDICES);
    let outside = path.parent().unwrap().parent().unwrap().join("outside.bin");
    std::fs::write(&outside, &bytes).unwrap();
    let result = Scene::load(&path, None);
    let _ = std::fs::remove_file(&outside);
    expect_error_any_case(
        result,
        "buffers[0] uri \"../outside.bin\"",
        "leaves the scene's folder",
    );
}

#[test]
fn buffer_uri_absolute_path() {
    let dir = temp_folder("absolute-target");
    let bytes = geometry_bytes(&QUAD, &QUAD_INDICES);
    let target = dir.join("geometry.bin");
    std::fs::write(&target, &bytes).unwrap();
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!(target.to_str().unwrap());
    expect_error_any_case(
        load_test("absolute", &gltf),
        "buffers[0] uri",
        "absolute paths",
    );
}

#[test]
fn buffer_uri_with_another_scheme() {
    let mut gltf = quad_gltf();
    gltf["buffers"][0]["uri"] = json!("https://example.com/x.bin");
    expect_error_any_case(
        load_test("scheme", &gltf),
        "buffers[0] uri",
        "scheme \"https:\"",
    );
}

#[test]
fn invalid_json() {
    let dir = temp_folder("invalid-json");
    let path = dir.join("scene.gltf");
    std::fs::write(&path, b"{ \"asset\": { \"version\": \"2.0\" }, oops }").unwrap();
    expect_error_any_case(Scene::load(&path, None), "JSON", "line 1");
}

#[test]
fn malformed_glb() {
    let dir = temp_folder("bad-glb");
    let path = dir.join("scene.glb");
    // Header length below the header's own size, then a chunk length past the end.
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(4u32.to_le_bytes());
    std::fs::write(&path, &glb).unwrap();
    let e = Scene::load(&path, None).unwrap_err();
    assert!(
        e.to_string().contains("scene.glb: GLB: header length 4"),
        "{e}"
    );
    glb.truncate(8);
    glb.extend(40u32.to_le_bytes());
    glb.extend(1000u32.to_le_bytes());
    glb.extend(b"JSON");
    glb.extend([b' '; 20]);
    std::fs::write(&path, &glb).unwrap();
    let e = Scene::load(&path, None).unwrap_err();
    assert!(e.to_string().contains("scene.glb: GLB: "), "{e}");
}

#[test]
fn gltf_1_is_rejected() {
    let mut gltf = quad_gltf();
    gltf["asset"]["version"] = json!("1.0");
    expect_error_any_case(load_test("version", &gltf), "asset.version", "only 2.x");
}

#[test]
fn invalid_reference_is_reported_by_validation() {
    let mut gltf = quad_gltf();
    gltf["meshes"][0]["primitives"][0]["material"] = json!(7);
    expect_error_any_case(
        load_test("bad-material", &gltf),
        "meshes[0].primitives[0].material",
        "index",
    );
}

#[test]
fn orthographic_camera() {
    let mut gltf = quad_gltf();
    gltf["cameras"][0] = json!({"name": "ortho", "type": "orthographic",
        "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}});
    let e = expect_error_any_case(load_test("ortho", &gltf), "camera", "orthographic");
    assert!(e.to_string().contains("\"ortho\""), "{e}");
}

#[test]
fn spot_light() {
    let mut gltf = quad_gltf();
    gltf["materials"][0]["emissiveFactor"] = json!([0.0, 0.0, 0.0]);
    gltf["nodes"][1]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"name": "lamp_spot", "type": "spot", "intensity": 2.0, "spot": {"outerConeAngle": 0.5}}]}});
    // The only light is the spot (the quad is not emissive); it looks down the node's -Z.
    let scene = load_test("spot", &gltf).expect("a spot light loads");
    assert_eq!(scene.spot_lights.len(), 1);
    let light = &scene.spot_lights[0];
    assert_eq!(light.name, "lamp_spot");
    assert!(approx(light.position, Vec3::new(0.5, 0.5, 3.0)));
    assert!(approx(light.direction, Vec3::NEG_Z));
    assert!(approx(light.intensity, Vec3::splat(2.0)));
    // KHR_lights_punctual defaults: innerConeAngle 0.
    assert_eq!((light.inner_cone_angle, light.outer_cone_angle), (0.0, 0.5));
}

#[test]
fn directional_light() {
    let mut gltf = quad_gltf();
    gltf["nodes"][1]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    gltf["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"name": "sun", "type": "directional"}]}});
    let scene = load_test("sun", &gltf).expect("a directional light loads");
    assert_eq!(scene.directional_lights.len(), 1);
    let light = &scene.directional_lights[0];
    assert_eq!(light.name, "sun");
    assert!(approx(light.direction, Vec3::NEG_Z));
    assert!(approx(light.illuminance, Vec3::ONE));
}

#[test]
fn unknown_camera_name() {
    let path = write_scene("camera-unknown", &quad_gltf(), &[]);
    let e = expect_error_any_case(Scene::load(&path, Some("nope")), "camera", "\"nope\"");
    let text = e.to_string();
    assert!(
        text.contains("\"main\"") && text.contains("\"cam_node\""),
        "{text}"
    );
}

#[test]
fn unsupported_primitive_mode() {
    let mut gltf = quad_gltf();
    gltf["meshes"][0]["primitives"][0]["mode"] = json!(1);
    let result = load_test("mode", &gltf);
    expect_error_any_case(
        result,
        "meshes[0] \"shape\" primitives[0]",
        "Lines is not supported",
    );
}

#[test]
fn absurd_image_size() {
    let mut gltf = quad_gltf();
    gltf["scenes"][0]["extras"] = json!({"width": 100000, "height": 10});
    expect_error_any_case(
        load_test("size", &gltf),
        "scenes[0].extras",
        "width must be",
    );
    gltf["scenes"][0]["extras"] = json!({"width": 0, "height": 10});
    expect_error_any_case(
        load_test("size", &gltf),
        "scenes[0].extras",
        "width must be",
    );
    gltf["scenes"][0]["extras"] = json!({"width": 64, "height": 48});
    assert_eq!(load_test("size", &gltf).unwrap().image_size, Some((64, 48)));
}

#[test]
fn node_cycle() {
    let mut gltf = quad_gltf();
    gltf["nodes"][0]["children"] = json!([1]);
    gltf["nodes"][1]["children"] = json!([0]);
    expect_error_any_case(load_test("cycle", &gltf), "nodes[", "reached twice");
}

/// The environment map is read block by block (src/scene/gltf_import/environment_map.rs): its
/// texels must be what the whole-image reader (`output::read_exr`) returns, and the values
/// written, for scan lines in either order and tiles, several compressions, f16 and f32.
#[test]
fn environment_map_blocks_assemble_the_whole_image() {
    use exr::prelude::*;
    // Sides that no block size divides; quarter steps, exact in f16.
    let (width, height) = (37usize, 21usize);
    let texel = |x: usize, y: usize| {
        [
            x as f32 * 0.25,
            y as f32 * 0.5 + 0.125,
            ((x * 7 + y * 3) % 11) as f32,
        ]
    };
    let encodings = [
        (
            Compression::Uncompressed,
            Blocks::ScanLines,
            LineOrder::Increasing,
        ),
        (Compression::RLE, Blocks::ScanLines, LineOrder::Decreasing),
        (Compression::ZIP16, Blocks::ScanLines, LineOrder::Increasing),
        (
            Compression::PIZ,
            Blocks::Tiles(Vec2(16, 8)),
            LineOrder::Increasing,
        ),
        (
            Compression::ZIP1,
            Blocks::Tiles(Vec2(8, 8)),
            LineOrder::Decreasing,
        ),
    ];
    let mut gltf = quad_gltf();
    gltf["scenes"][0]["extras"] = json!({"environment": {"map": "sky.exr"}});
    for (compression, blocks, line_order) in encodings {
        for half in [false, true] {
            let encoding = Encoding {
                compression,
                blocks,
                line_order,
            };
            let mut bytes = std::io::Cursor::new(Vec::new());
            let written = if half {
                let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                    let [r, g, b] = texel(x, y);
                    (f16::from_f32(r), f16::from_f32(g), f16::from_f32(b))
                });
                let layer = Layer::new(
                    (width, height),
                    LayerAttributes::default(),
                    encoding,
                    channels,
                );
                Image::from_layer(layer).write().to_buffered(&mut bytes)
            } else {
                let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                    let [r, g, b] = texel(x, y);
                    (r, g, b)
                });
                let layer = Layer::new(
                    (width, height),
                    LayerAttributes::default(),
                    encoding,
                    channels,
                );
                Image::from_layer(layer).write().to_buffered(&mut bytes)
            };
            written.expect("EXR written");
            let label = format!("{compression:?} {blocks:?} {line_order:?} half {half}");
            let path = write_scene("env-blocks", &gltf, &[("sky.exr", bytes.get_ref())]);
            let scene = Scene::load(&path, None).unwrap_or_else(|e| panic!("{label}: {e}"));
            let map = scene
                .environment
                .and_then(|e| e.map)
                .unwrap_or_else(|| panic!("{label}: no map"));
            let whole = sppm::output::read_exr(&path.with_file_name("sky.exr")).expect("read_exr");
            assert_eq!(
                (map.width, map.height),
                (whole.width, whole.height),
                "{label}"
            );
            assert_eq!(map.texels, whole.pixels, "{label}: against read_exr");
            let expected: Vec<[f32; 3]> = (0..height)
                .flat_map(|y| (0..width).map(move |x| texel(x, y)))
                .collect();
            assert_eq!(map.texels, expected, "{label}: against the values written");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// BVH

/// Small deterministic generator (PCG32) for reproducible rays.
struct Pcg(u64);

impl Pcg {
    fn next_f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = (((self.0 >> 18) ^ self.0) >> 27) as u32;
        let r = x.rotate_right((self.0 >> 59) as u32);
        (r >> 8) as f32 / (1u32 << 24) as f32
    }

    fn direction(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.next_f32();
        let phi = std::f32::consts::TAU * self.next_f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// Möller-Trumbore, both sides; distance of the hit in (0, t_max) or None.
fn intersect(t: &Triangle, origin: Vec3, dir: Vec3, t_max: f32) -> Option<f32> {
    let [p0, p1, p2] = t.positions;
    common::moller_trumbore((p0, p1 - p0, p2 - p0), origin, dir, t_max)
}

/// Slab test: entry distance if the ray meets the box before `t_max`.
fn hit_box(child: &BvhChild, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
    let t0 = (Vec3::from(child.aabb_min) - origin) * inv_dir;
    let t1 = (Vec3::from(child.aabb_max) - origin) * inv_dir;
    let t_enter = t0.min(t1).max_element().max(0.0);
    let t_exit = t0.max(t1).min_element().min(t_max);
    (t_enter <= t_exit).then_some(t_enter)
}

/// The traversal the shaders use (shaders/lib/trace.glsl): per node, slab-test both child slots,
/// intersect the hit leaves as one range (sibling leaves are adjacent), then go to the nearer
/// inner child still in front of the closest hit and push the farther one on a fixed-size stack.
/// Returns (distance, index in the reordered list) and the deepest stack use.
fn traverse(
    bvh: &bvh::Bvh,
    reordered: &[Triangle],
    origin: Vec3,
    dir: Vec3,
) -> (Option<(f32, usize)>, usize) {
    let mut best: Option<(f32, usize)> = None;
    let mut stack = [0u32; 64];
    let mut stack_size = 0;
    let mut deepest = 0;
    if bvh.nodes.is_empty() {
        return (None, 0);
    }
    let inv_dir = dir.recip();
    let t_best = |best: &Option<(f32, usize)>| best.map_or(f32::INFINITY, |b| b.0);
    let mut node_index = 0u32;
    loop {
        let [left, right] = &bvh.nodes[node_index as usize].children;
        let t_left = hit_box(left, origin, inv_dir, t_best(&best));
        let t_right = hit_box(right, origin, inv_dir, t_best(&best));
        let left_leaf = t_left.is_some() && left.count > 0;
        let right_leaf = t_right.is_some() && right.count > 0;
        let first = if left_leaf { left.index } else { right.index };
        let end = match (left_leaf, right_leaf) {
            (_, true) => right.index + right.count,
            (true, false) => left.index + left.count,
            (false, false) => first,
        };
        if left_leaf && right_leaf {
            assert!(
                left.index + left.count == right.index || left == right,
                "sibling leaves are not adjacent"
            );
        }
        for i in first..end {
            if let Some(t) = intersect(&reordered[i as usize], origin, dir, t_best(&best)) {
                best = Some((t, i as usize));
            }
        }
        let in_front = |t: Option<f32>| t.is_some_and(|t| t < t_best(&best));
        let left_inner = left.count == 0 && in_front(t_left);
        let right_inner = right.count == 0 && in_front(t_right);
        node_index = match (left_inner, right_inner) {
            (true, true) => {
                let (near, far) = if t_left <= t_right {
                    (left.index, right.index)
                } else {
                    (right.index, left.index)
                };
                stack[stack_size] = far;
                stack_size += 1;
                deepest = deepest.max(stack_size);
                near
            }
            (true, false) => left.index,
            (false, true) => right.index,
            (false, false) if stack_size > 0 => {
                stack_size -= 1;
                stack[stack_size]
            }
            (false, false) => break,
        };
    }
    (best, deepest)
}

fn brute_force(triangles: &[Triangle], origin: Vec3, dir: Vec3) -> Option<(f32, usize)> {
    let mut best: Option<(f32, usize)> = None;
    for (i, t) in triangles.iter().enumerate() {
        let t_max = best.map_or(f32::INFINITY, |b| b.0);
        if let Some(d) = intersect(t, origin, dir, t_max) {
            best = Some((d, i));
        }
    }
    best
}

/// Structure: a permutation, children in range, boxes that contain their contents, sibling
/// leaves adjacent, every node reachable once.
fn check_structure(bvh: &bvh::Bvh, triangles: &[Triangle]) {
    let mut seen = vec![0u32; triangles.len()];
    for &i in &bvh.triangle_order {
        seen[i as usize] += 1;
    }
    assert!(
        seen.iter().all(|&n| n == 1),
        "triangle_order is not a permutation"
    );
    let reordered = bvh.reorder(triangles);

    let mut covered = vec![0u32; triangles.len()];
    let mut visited = vec![0u32; bvh.nodes.len()];
    let mut depth_seen = 0;
    let mut stack = vec![(0usize, 1u32)];
    while let Some((index, depth)) = stack.pop() {
        depth_seen = depth_seen.max(depth);
        visited[index] += 1;
        let [left, right] = &bvh.nodes[index].children;
        // One leaf for the whole tree: node 0 holds it twice.
        let children: &[&BvhChild] = if index == 0 && left == right && left.count > 0 {
            &[left]
        } else {
            &[left, right]
        };
        if left.count > 0 && right.count > 0 && left != right {
            assert_eq!(
                left.index + left.count,
                right.index,
                "node {index}: sibling leaves not adjacent"
            );
        }
        for c in children {
            let (lo, hi) = (Vec3::from(c.aabb_min), Vec3::from(c.aabb_max));
            let contains = |p: Vec3| p.cmpge(lo).all() && p.cmple(hi).all();
            if c.count > 0 {
                for i in c.index..c.index + c.count {
                    covered[i as usize] += 1;
                    assert!(reordered[i as usize].positions.iter().all(|&p| contains(p)));
                }
            } else {
                let child = c.index as usize;
                assert!(child > 0 && child < bvh.nodes.len());
                for g in &bvh.nodes[child].children {
                    assert!(contains(Vec3::from(g.aabb_min)) && contains(Vec3::from(g.aabb_max)));
                }
                stack.push((child, depth + 1));
            }
        }
    }
    assert!(
        covered.iter().all(|&n| n == 1),
        "leaves do not cover each triangle once"
    );
    assert!(
        visited.iter().all(|&n| n == 1),
        "nodes unreachable or reached twice"
    );
    // Leaves list their triangles in depth-first order, left subtree first (the light order
    // follows the triangle order, so it must not depend on the node layout).
    let [left, right] = bvh.nodes[0].children;
    let mut slots = if left == right {
        vec![left]
    } else {
        vec![right, left]
    };
    let mut next = 0;
    while let Some(c) = slots.pop() {
        if c.count > 0 {
            assert_eq!(c.index, next, "leaves out of depth-first order");
            next += c.count;
        } else {
            let [l, r] = bvh.nodes[c.index as usize].children;
            slots.extend([r, l]);
        }
    }
    assert_eq!(next as usize, triangles.len());
    assert_eq!(depth_seen, bvh.max_depth);
    assert!(
        bvh.max_depth <= 64,
        "deeper than the shader stack: {}",
        bvh.max_depth
    );
}

fn check_rays(name: &str, scene: &Scene, rays: usize) {
    let bvh = bvh::build(&scene.triangles);
    check_structure(&bvh, &scene.triangles);
    let reordered = bvh.reorder(&scene.triangles);
    let mut rng = Pcg(0x853c49e6748fea9b ^ rays as u64);
    let size = scene.bounds_max - scene.bounds_min;
    let camera = scene.camera.world_from_camera.w_axis.truncate();
    let mut hits = 0;
    for k in 0..rays {
        let origin = if k % 4 == 0 {
            camera
        } else {
            let r = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            scene.bounds_min - 0.1 * size + 1.2 * size * r
        };
        let dir = rng.direction();
        let (bvh_hit, deepest) = traverse(&bvh, &reordered, origin, dir);
        assert!(deepest < bvh.max_depth.max(1) as usize);
        let brute_hit = brute_force(&scene.triangles, origin, dir);
        match (bvh_hit, brute_hit) {
            (None, None) => {}
            (Some((t_bvh, i_bvh)), Some((t_brute, i_brute))) => {
                hits += 1;
                // Equal distances; the triangle may differ only on a shared edge (a tie).
                assert_eq!(t_bvh, t_brute, "{name}: ray {k} from {origin} along {dir}");
                let original = bvh.triangle_order[i_bvh] as usize;
                if original != i_brute {
                    let other = intersect(&scene.triangles[original], origin, dir, f32::INFINITY);
                    assert_eq!(other, Some(t_brute), "{name}: ray {k} hit another triangle");
                }
            }
            (a, b) => panic!("{name}: ray {k} from {origin} along {dir}: bvh {a:?}, brute {b:?}"),
        }
    }
    assert!(
        hits > rays / 4,
        "{name}: only {hits} of {rays} rays hit; test too weak"
    );
}

#[test]
fn bvh_matches_brute_force_on_bundled_scenes() {
    for name in ["cornell", "cornell-spheres", "furnace", "plane-point"] {
        let scene = load_bundled(name);
        check_rays(name, &scene, 4000);
    }
}

#[test]
fn bvh_of_one_and_zero_triangles() {
    let triangle = Triangle {
        positions: [Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: None,
        texcoords: None,
        material: 0,
        attributes: Default::default(),
        tangents: None,
    };
    let one = bvh::build(&[triangle]);
    // The root is a leaf: node 0 holds it in both slots.
    assert_eq!(one.nodes.len(), 1);
    assert_eq!(one.triangle_order, vec![0]);
    assert_eq!(one.max_depth, 1);
    let leaf = BvhChild {
        aabb_min: [0.0, 0.0, 0.0],
        index: 0,
        aabb_max: [1.0, 1.0, 0.0],
        count: 1,
    };
    assert_eq!(one.nodes[0].children, [leaf, leaf]);
    check_structure(&one, &[triangle]);
    let (hit, _) = traverse(&one, &[triangle], Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
    assert_eq!(hit, Some((1.0, 0)));

    let empty = bvh::build(&[]);
    assert!(empty.nodes.is_empty() && empty.triangle_order.is_empty());
    assert_eq!(empty.max_depth, 0);
}

#[test]
fn bvh_of_many_small_triangles_is_valid() {
    // A grid of 64 x 64 quads: deep enough to exercise several levels and full leaves.
    let mut triangles = Vec::new();
    for i in 0..64 {
        for j in 0..64 {
            let p = Vec3::new(i as f32, (i * j % 7) as f32 * 0.1, j as f32);
            let quad = [p, p + Vec3::X, p + Vec3::X + Vec3::Z, p + Vec3::Z];
            for [a, b, c] in [[0, 1, 2], [0, 2, 3]] {
                triangles.push(Triangle {
                    positions: [quad[a], quad[b], quad[c]],
                    normals: None,
                    texcoords: None,
                    material: 0,
                    attributes: Default::default(),
                    tangents: None,
                });
            }
        }
    }
    let bvh = bvh::build(&triangles);
    check_structure(&bvh, &triangles);
    assert!(bvh.max_depth > 5);
}

#[test]
fn corrupted_accessors_and_views_give_errors_not_panics() {
    let source = bundled("plane-point");
    let original: Value = serde_json::from_slice(&std::fs::read(&source).unwrap()).unwrap();
    let bin = std::fs::read(source.with_file_name("scene.bin")).unwrap();
    let values = [
        json!(0),
        json!(1),
        json!(3),
        json!(13),
        json!(4096),
        json!(4294967295u64),
        json!(-1),
        json!(5121),
        json!(5126),
        json!("VEC2"),
        json!(null),
    ];
    let targets = [
        (
            "accessors",
            ["bufferView", "byteOffset", "componentType", "count", "type"],
        ),
        (
            "bufferViews",
            ["buffer", "byteOffset", "byteLength", "byteStride", "target"],
        ),
    ];
    let mut loads = 0;
    for (array, fields) in targets {
        for index in 0..original[array].as_array().unwrap().len() {
            for field in fields {
                for value in &values {
                    let mut gltf = original.clone();
                    gltf[array][index][field] = value.clone();
                    let path = write_scene("corrupt", &gltf, &[("scene.bin", &bin)]);
                    if let Err(e) = Scene::load(&path, None) {
                        assert!(e.to_string().contains("scene.gltf: "), "{e}");
                    }
                    loads += 1;
                }
            }
        }
    }
    assert_eq!(loads, 2 * 2 * 5 * values.len());
}
