//! Glossy materials and textures (DESIGN.md §5) rendered: the glTF reference BRDF, the rough
//! dielectric and baseColor textures, against values computed here on the CPU from the formulas
//! of glTF 2.0 Appendix B (tests/materials/scenes.rs, an implementation independent of
//! shaders/lib/materials.glsl). Scenes are built from code in a temp dir.

mod common;
#[path = "materials/scenes.rs"]
mod scenes;

use std::f64::consts::PI;

use common::analytic::{analytic_image, film_point, pinhole_ray};
use common::gltf::{cuboid, point_light, Camera, GltfScene, Mesh};
use common::*;
use glam::{Quat, Vec3};
use scenes::*;
use serde_json::json;
use sppm::output::Image;
use sppm::render::{DirectLighting, RenderSettings};
use sppm::scene::{MaterialKind, Scene};

// ---------------------------------------------------------------------------------------------
// Scene building

/// UV sphere of radius 1 at the origin, wound so the counter-clockwise normal points inward
/// (the emitting side of a furnace).
fn inward_sphere(material: usize) -> Mesh {
    let (rings, segments) = (24u32, 48u32);
    let mut positions = Vec::new();
    for i in 0..=rings {
        let theta = PI * i as f64 / rings as f64;
        for j in 0..=segments {
            let phi = 2.0 * PI * j as f64 / segments as f64;
            positions.push([
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (theta.sin() * phi.sin()) as f32,
            ]);
        }
    }
    let mut indices = Vec::new();
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (
                i * row + j,
                i * row + j + 1,
                (i + 1) * row + j,
                (i + 1) * row + j + 1,
            );
            // b - a runs along +phi, c - a down: (b - a) x (c - a) points outward, so the
            // triangles are (a, c, b) and (b, c, d).
            if i > 0 {
                indices.extend([a, c, b]);
            }
            if i + 1 < rings {
                indices.extend([b, c, d]);
            }
        }
    }
    Mesh::new(positions, indices, material)
}

const LIGHT_POSITION: [f32; 3] = [0.4, 1.0, 0.25];

const LIGHT_COLOR: [f32; 3] = [1.0, 0.8, 0.6];

const LIGHT_INTENSITY: f32 = 10.0;

/// Per pixel, the mean over a 4 x 4 grid in the pixel of `radiance(point on y = 0, w_o)`.
fn plane_image(
    scene: &Scene,
    width: u32,
    height: u32,
    radiance: impl Fn(Vec3, Vec3) -> [f64; 3],
) -> Image {
    analytic_image(scene, width, height, 4, |origin, dir| {
        let t = -origin.y / dir.y;
        radiance((origin + dir * t).as_vec3(), (-dir).as_vec3())
    })
}

/// f_r(w_o, w_i) I cos / d^2 from the point light (single bounce, no occluders).
fn point_lit(brdf: &Brdf, x: Vec3, w_o: Vec3) -> [f64; 3] {
    let to_light = Vec3::from(LIGHT_POSITION) - x;
    let d2 = to_light.length_squared() as f64;
    let w_i = to_light.normalize();
    let f = brdf.eval_vectors(Vec3::Y, w_o, w_i);
    let cos = w_i.y as f64;
    std::array::from_fn(|k| f[k] * (LIGHT_COLOR[k] * LIGHT_INTENSITY) as f64 * cos / d2)
}

// ---------------------------------------------------------------------------------------------
// Device tier

/// The radiance inside a closed sphere of one BRDF with emission
/// `le`: a chord meets both ends at the same angle to the normal, so L(theta_o) = Le +
/// integral f(theta_o, theta_i, phi) L(theta_i) cos sin dtheta dphi, a 1D integral equation
/// solved here by fixed-point iteration on midpoint quadrature.
fn sphere_furnace_radiance(brdf: &Brdf, le: f64) -> Vec<f64> {
    let (n_theta, n_phi) = (90usize, 90usize);
    let d_theta = 0.5 * PI / n_theta as f64;
    let d_phi = PI / n_phi as f64; // phi in [0, pi], doubled by symmetry
    let theta = |i: usize| (i as f64 + 0.5) * d_theta;
    // kernel[o][i] = sum over phi of f cos sin dtheta dphi (first channel).
    let mut kernel = vec![vec![0.0; n_theta]; n_theta];
    for (o, row) in kernel.iter_mut().enumerate() {
        let v = Vec3::new(theta(o).sin() as f32, 0.0, theta(o).cos() as f32);
        for (i, k) in row.iter_mut().enumerate() {
            let (st, ct) = theta(i).sin_cos();
            for p in 0..n_phi {
                let phi = (p as f64 + 0.5) * d_phi;
                let l = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, ct as f32);
                let f = brdf.eval_vectors(Vec3::Z, v, l)[0];
                *k += 2.0 * f * ct * st * d_theta * d_phi;
            }
        }
    }
    let mut radiance = vec![le; n_theta];
    for _ in 0..200 {
        radiance = kernel
            .iter()
            .map(|row| le + row.iter().zip(&radiance).map(|(k, l)| k * l).sum::<f64>())
            .collect();
    }
    radiance
}

/// Furnace of the reference BRDF, base colour 0.8: metallic 1 at three roughness values and the
/// dielectric-base mix (metallic 0, roughness 0.5, whose one-sample weights can exceed 1, so
/// photon flux may grow: GLOSSY_FLUX_HEADROOM). Every pixel finite and the image within 2%
/// relative RMSE of the CPU solution of the sphere's integral equation: energy neither created
/// nor lost beyond what single-scattering GGX loses.
#[test]
fn glossy_furnace_matches_the_integral_equation_solution() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("metal-furnace");
    let camera = Camera {
        translation: Vec3::new(0.1, 0.05, 0.2),
        rotation: Quat::from_rotation_y(0.3) * Quat::from_rotation_x(-0.2),
        yfov: 1.2,
        aspect_ratio: None,
    };
    let base = [0.8f32; 3];
    for (metallic, roughness) in [(1.0f32, 0.5f32), (1.0, 0.75), (1.0, 1.0), (0.0, 0.5)] {
        let path = GltfScene::new(
            [inward_sphere(0)],
            json!([gltf_material(base, metallic, roughness, 1.0)]),
            camera,
        )
        .write(&dir, &format!("furnace-{metallic}-{roughness}"));
        let scene = Scene::load(&path, None).expect("furnace loads");
        let solution = sphere_furnace_radiance(&Brdf::new(base, metallic, roughness), 1.0);
        // Per pixel: L(theta_o) at the angle the pixel's ray meets the sphere (linear
        // interpolation between the quadrature's midpoints), 4 x 4 samples per pixel.
        let d_theta = 0.5 * PI / solution.len() as f64;
        let at = |theta: f64| {
            let x = (theta / d_theta - 0.5).clamp(0.0, (solution.len() - 1) as f64);
            let i = (x.floor() as usize).min(solution.len() - 2);
            let f = x - i as f64;
            solution[i] * (1.0 - f) + solution[i + 1] * f
        };
        let (w, h) = (16, 16);
        let mut expected = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let mut sum = 0.0;
                for s in 0..16 {
                    let (fx, fy) = film_point(x, y, s, 4, w, h);
                    let (o, d) = pinhole_ray(&scene, w, h, fx, fy);
                    let b = o.dot(d);
                    let t = -b + (b * b - (o.length_squared() - 1.0)).sqrt();
                    let p = o + d * t;
                    // Inward normal -p, w_o = -d: cos theta_o = d . p.
                    let cos = d.dot(p).clamp(-1.0, 1.0);
                    sum += at(cos.acos()) / 16.0;
                }
                expected.set(x, y, [sum as f32; 3]);
            }
        }
        let out = render(&ctx, &scene, settings(w, h, 20_000), 24);
        assert_finite(&out.image);
        let m = metrics(&out.image, &expected);
        let lo = solution.iter().cloned().fold(f64::MAX, f64::min);
        let hi = solution.iter().cloned().fold(0.0, f64::max);
        eprintln!(
            "furnace metallic {metallic} roughness {roughness}: image mean {:.4} vs {:.4} from the integral \
             equation (L(theta) {lo:.4}..{hi:.4}; 5 = Le / (1 - 0.8) without GGX's energy \
             loss), relative RMSE {:.4}",
            m.mean_image, m.mean_reference, m.rel_rmse
        );
        assert!(m.rel_rmse <= 0.02, "relative RMSE {:.4} > 2%", m.rel_rmse);
    }
    assert_no_validation_messages(&ctx);
}

fn glossy_plane_scene(dir: &TempDir, base: [f32; 3], metallic: f32, roughness: f32) -> Scene {
    let path = GltfScene::new(
        [plane(0, None)],
        json!([gltf_material(base, metallic, roughness, 0.0)]),
        looking_down(),
    )
    .lights([point_light(LIGHT_POSITION, LIGHT_COLOR, LIGHT_INTENSITY)])
    .write(dir, "glossy-plane");
    Scene::load(&path, None).expect("glossy plane loads")
}

/// Glossy planes under a point light with NEE against f_r I cos / d^2 from the CPU BRDF:
/// a rough metal, a dielectric-base material (diffuse + specular lobes), and a near-specular
/// metal (alpha 0.0324 < CAMERA_SPECULAR_ALPHA = 0.1) that camera paths pass through with NEE
/// at the vertex instead of storing a visible point.
#[test]
fn glossy_plane_under_a_point_light_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("glossy-nee");
    let (w, h) = (80, 60);
    for (base, metallic, roughness) in [
        ([0.9, 0.6, 0.3], 1.0, 0.5),
        ([0.8, 0.8, 0.8], 0.0, 0.4),
        ([0.9, 0.6, 0.3], 1.0, 0.18),
    ] {
        let scene = glossy_plane_scene(&dir, base, metallic, roughness);
        let brdf = Brdf::new(base, metallic, roughness);
        let expected = plane_image(&scene, w, h, |x, w_o| point_lit(&brdf, x, w_o));
        let out = render(&ctx, &scene, settings(w, h, 10_000), 32);
        assert_finite(&out.image);
        let m = metrics(&out.image, &expected);
        eprintln!(
            "glossy plane NEE metallic {metallic} roughness {roughness}: relative RMSE {:.4}, \
             mean {:.4} vs {:.4}",
            m.rel_rmse, m.mean_image, m.mean_reference
        );
        if roughness * roughness >= 0.1 {
            assert!(m.rel_rmse <= 0.02, "relative RMSE {:.4} > 2%", m.rel_rmse);
        } else {
            // The near-specular highlight spans a few pixels: 32 jittered samples per pixel
            // do not resolve its per-pixel values, but its energy (the image mean) must match.
            let mean_error = (m.mean_image / m.mean_reference - 1.0).abs();
            assert!(
                mean_error <= 0.02,
                "image mean {:.1}% off",
                100.0 * mean_error
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

/// The same rough metal plane with photons carrying all light: the deposit's f_r(w_o, w_p).
#[test]
fn glossy_plane_with_photons_only_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("glossy-photons");
    let (w, h) = (80, 60);
    let (base, metallic, roughness) = ([0.9, 0.6, 0.3], 1.0, 0.6);
    let scene = glossy_plane_scene(&dir, base, metallic, roughness);
    let brdf = Brdf::new(base, metallic, roughness);
    let expected = plane_image(&scene, w, h, |x, w_o| point_lit(&brdf, x, w_o));
    let settings = RenderSettings {
        direct: DirectLighting::Photons,
        ..settings(w, h, 100_000)
    };
    let out = render(&ctx, &scene, settings, 128);
    assert_finite(&out.image);
    let m = metrics(&out.image, &expected);
    eprintln!(
        "glossy plane photons metallic {metallic} roughness {roughness}: relative RMSE {:.4}, \
         mean {:.4} vs {:.4}",
        m.rel_rmse, m.mean_image, m.mean_reference
    );
    assert!(m.rel_rmse <= 0.04, "relative RMSE {:.4} > 4%", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

/// A checkerboard PNG (two colours, 8 x 8-texel cells, 32 x 32) on a Lambert plane under the
/// point light: away from cell edges the pixels are (texel / pi) I cos / d^2 with the texel
/// sRGB-decoded. As an emissive texture seen directly, the pixels are the decoded texels.
#[test]
fn textured_plane_follows_the_srgb_decoded_texels() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("textured");
    write_checker_png(&dir.path("checker.png"));
    let cell = checker_cell;
    let (colors, side) = (CHECKER_COLORS, CHECKER_SIDE);
    let repeats = 20.0f32; // one texture per metre: 0.25 m cells

    // The texture as base colour under the point light, then as emission seen directly (on a
    // black surface, the emitter its own light).
    for emissive in [false, true] {
        let material = if emissive {
            json!([{"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "emissiveFactor": [1.0, 1.0, 1.0], "emissiveTexture": {"index": 0}}])
        } else {
            json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}])
        };
        let light: Vec<_> = (!emissive)
            .then(|| point_light(LIGHT_POSITION, LIGHT_COLOR, LIGHT_INTENSITY))
            .into_iter()
            .collect();
        let path = GltfScene::new([plane(0, Some(repeats))], material, looking_down())
            .lights(light)
            .extra(
                json!({"textures": [{"source": 0, "sampler": 0}], "samplers": [{}],
               "images": [{"uri": "checker.png"}]}),
            )
            .write(&dir, "textured");
        let scene = Scene::load(&path, None).expect("textured plane loads");
        assert_eq!(scene.textures.len(), 1);
        let (w, h) = (80, 60);
        let out = render(&ctx, &scene, settings(w, h, 10_000), 16);
        assert_finite(&out.image);
        // Texel coordinates of a point of the plane (uv (0, 0) at x = z = -10).
        let texel = |x: Vec3| {
            let u = (x.x as f64 + 10.0) / 20.0 * repeats as f64;
            let v = (x.z as f64 + 10.0) / 20.0 * repeats as f64;
            (u.fract() * side as f64, v.fract() * side as f64)
        };
        let mut checked = [0usize; 2];
        let mut worst = 0.0f64;
        for y in 0..h {
            for x in 0..w {
                // Use pixels whose whole footprint stays a texel inside one cell (bilinear
                // filtering blends only across the edges).
                let mut cells = Vec::new();
                let mut expected = [0.0f64; 3];
                for (fx, fy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                    let (origin, dir) = pinhole_ray(
                        &scene,
                        w,
                        h,
                        (x as f64 + fx) / w as f64,
                        (y as f64 + fy) / h as f64,
                    );
                    let p = (origin + dir * (-origin.y / dir.y)).as_vec3();
                    let (tu, tv) = texel(p);
                    let inside = |t: f64| (t % 8.0) > 1.0 && (t % 8.0) < 7.0;
                    cells.push(if inside(tu) && inside(tv) {
                        Some(cell(tu as u32, tv as u32))
                    } else {
                        None
                    });
                    if fx == 0.5 {
                        let to_light = Vec3::from(LIGHT_POSITION) - p;
                        let cos = to_light.normalize().y as f64;
                        let d2 = to_light.length_squared() as f64;
                        expected = std::array::from_fn(|k| {
                            if emissive {
                                1.0
                            } else {
                                (LIGHT_COLOR[k] * LIGHT_INTENSITY) as f64 * cos / d2 / PI
                            }
                        });
                    }
                }
                let Some(Some(c)) = cells.first().copied() else {
                    continue;
                };
                if cells.iter().any(|other| *other != Some(c)) {
                    continue;
                }
                let got = out.image.get(x, y);
                for k in 0..3 {
                    let want = expected[k] * srgb_to_linear(colors[c][k]);
                    worst = worst.max((got[k] as f64 - want).abs() / want);
                }
                checked[c] += 1;
            }
        }
        eprintln!(
            "textured plane (emissive: {emissive}): {} + {} pixels inside cells, worst relative \
         error {:.4}",
            checked[0], checked[1], worst
        );
        assert!(
            checked[0] >= 50 && checked[1] >= 50,
            "too few pixels inside cells: {checked:?}"
        );
        assert!(worst <= 0.03, "a pixel is {:.1}% off", 100.0 * worst);
    }
    assert_no_validation_messages(&ctx);
}

/// A rough glass slab (ior 1.5) filling the view inside the Lambert furnace (albedo 0.5, Le 1):
/// a clear, non-absorbing object leaves the equilibrium Le / (1 - a) = 2 unchanged except for
/// single-scattering GGX's energy loss. No pixel may exceed 2 beyond noise; at roughness 0.1 the
/// loss is negligible and the image stays at 2, at roughness 0.5 it is measured and bounded.
#[test]
fn rough_glass_in_a_furnace_is_finite_and_conserves_energy() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("rough-glass");
    let camera = Camera {
        translation: Vec3::new(0.0, 0.0, 0.6),
        rotation: Quat::IDENTITY,
        yfov: 0.9,
        aspect_ratio: None,
    };
    // (roughness, lowest accepted mean over the central pixels)
    for (roughness, lowest) in [(0.1f32, 0.98), (0.5, 0.85)] {
        let glass = json!({"pbrMetallicRoughness": {"roughnessFactor": roughness,
            "metallicFactor": 0.0},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}});
        let path = GltfScene::new(
            [
                inward_sphere(0),
                cuboid([-0.25, -0.25, 0.0], [0.25, 0.25, 0.1], 1),
            ],
            json!([gltf_material([0.5; 3], 0.0, 1.0, 1.0), glass]),
            camera,
        )
        .extensions(&["KHR_materials_transmission"])
        .write(&dir, &format!("rough-glass-{roughness}"));
        let scene = Scene::load(&path, None).expect("rough glass furnace loads");
        assert!(matches!(
            scene.materials[1].kind,
            MaterialKind::RoughDielectric { .. }
        ));
        let (w, h) = (24, 24);
        let out = render(&ctx, &scene, settings(w, h, 20_000), 32);
        assert_finite(&out.image);
        // The slab (half-width 0.25 m at 0.5 m, atan 0.5 > the half field of view 0.45) covers
        // the whole image; the central pixels look through its large faces.
        let mut central = Vec::new();
        let mut max_px = 0.0f64;
        for y in 0..h {
            for x in 0..w {
                let v = out.image.get(x, y).iter().map(|c| *c as f64).sum::<f64>() / 3.0;
                max_px = max_px.max(v);
                if (6..18).contains(&x) && (6..18).contains(&y) {
                    central.push(v);
                }
            }
        }
        let central_mean = central.iter().sum::<f64>() / central.len() as f64;
        let mean = out.image.mean_all();
        eprintln!(
            "rough glass furnace, roughness {roughness}: central mean {central_mean:.4} (loss \
             {:.1}% of 2), image mean {mean:.4} (loss {:.1}%), brightest pixel {max_px:.4}",
            100.0 * (1.0 - central_mean / 2.0),
            100.0 * (1.0 - mean / 2.0),
        );
        assert!(max_px <= 2.0 * 1.10, "a pixel is {max_px:.4} > 2 + 10%");
        assert!(
            central_mean <= 2.0 * 1.02,
            "energy created: {central_mean:.4} > 2"
        );
        assert!(
            central_mean >= 2.0 * lowest,
            "roughness {roughness}: central mean {central_mean:.4} < {lowest} x 2"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Glossy photon scattering and deposits stay bitwise reproducible (fixed-point sums): the same
/// seed twice gives the same bits, another seed differs.
#[test]
fn glossy_render_is_deterministic() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("glossy-determinism");
    let camera = Camera {
        translation: Vec3::new(0.1, 0.05, 0.2),
        rotation: Quat::IDENTITY,
        yfov: 1.2,
        aspect_ratio: None,
    };
    let path = GltfScene::new(
        [
            inward_sphere(0),
            cuboid([-0.2, -0.2, -0.6], [0.2, 0.2, -0.4], 1),
        ],
        json!([
            gltf_material([0.8; 3], 0.0, 0.5, 1.0),
            gltf_material([0.9, 0.7, 0.4], 1.0, 0.3, 0.0)
        ]),
        camera,
    )
    .write(&dir, "furnace");
    let scene = Scene::load(&path, None).expect("loads");
    let run = |seed| {
        let s = RenderSettings {
            seed,
            ..settings(16, 16, 5_000)
        };
        let out = render(&ctx, &scene, s, 4);
        assert_finite(&out.image);
        out.image
            .pixels
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect::<Vec<u32>>()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert!(a == b, "two runs with seed 3 differ");
    assert_ne!(a, c, "seeds 3 and 4 gave the same image");
    assert_no_validation_messages(&ctx);
}
