//! Shading normals (issue 11 item 3): a low-poly sphere with smooth vertex normals against the
//! true sphere, photons only against NEE on it, the adjoint correction of photon paths
//! (Veach 1997 §5.3) on a floor whose normals lean, and normals bent past 90 degrees in a
//! furnace. Device tier: scenes are written here as glTF in a temp dir, and the references are
//! computed here on the CPU.

mod common;

use std::f64::consts::PI;

use common::analytic::{film_point, pinhole_ray};
use common::gltf::{lambert, sun, Camera, GltfScene, Mesh};
use common::metrics::{mean_ratio_where, relative_rmse_where};
use common::*;
use glam::{DVec3, Quat, Vec3};
use serde_json::{json, Value};
use sppm::output::Image;
use sppm::scene::Scene;

// ---------------------------------------------------------------------------------------------
// Scene building

/// UV sphere of radius 1 at the origin: `segments` around +Y, `rings` from pole to pole, every
/// vertex on the true sphere, wound outward (or inward), NORMAL from `normal(position)` if given.
fn uv_sphere(
    segments: u32,
    rings: u32,
    inward: bool,
    normal: Option<&dyn Fn(Vec3) -> Vec3>,
    material: usize,
) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..=rings {
        let theta = PI * i as f64 / rings as f64;
        for j in 0..=segments {
            let phi = 2.0 * PI * j as f64 / segments as f64;
            positions.push(
                DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                )
                .as_vec3(),
            );
        }
    }
    let row = segments + 1;
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (
                i * row + j,
                i * row + j + 1,
                (i + 1) * row + j,
                (i + 1) * row + j + 1,
            );
            let mut quad = Vec::new();
            if i > 0 {
                quad.push([a, b, c]);
            }
            if i + 1 < rings {
                quad.push([b, d, c]);
            }
            for [p, q, r] in quad {
                // Wound so the counter-clockwise normal points out (or in).
                let [p0, p1, p2] = [p, q, r].map(|k| positions[k as usize]);
                let outward = (p1 - p0).cross(p2 - p0).dot(p0 + p1 + p2) > 0.0;
                indices.extend(if outward != inward {
                    [p, q, r]
                } else {
                    [p, r, q]
                });
            }
        }
    }
    let normals = normal.map(|f| positions.iter().map(|p| f(*p).to_array()).collect());
    Mesh {
        normals,
        ..Mesh::new(
            positions.iter().map(|p| p.to_array()).collect(),
            indices,
            material,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// CPU references

/// Per pixel, over a 4 x 4 grid of film points in the pixel: the mean of `radiance(origin, dir)`,
/// and whether `keep(origin, dir)` holds at all 16 (the pixels a comparison uses).
fn reference_image(
    scene: &Scene,
    size: u32,
    radiance: impl Fn(DVec3, DVec3) -> f64,
    keep: impl Fn(DVec3, DVec3) -> bool,
) -> (Image, Vec<bool>) {
    let mut image = Image::new(size, size);
    let mut mask = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let (mut sum, mut kept) = (0.0, true);
            for s in 0..16 {
                let (fx, fy) = film_point(x, y, s, 4, size, size);
                let (origin, dir) = pinhole_ray(scene, size, size, fx, fy);
                sum += radiance(origin, dir) / 16.0;
                kept &= keep(origin, dir);
            }
            image.set(x, y, [sum as f32; 3]);
            mask.push(kept);
        }
    }
    (image, mask)
}

/// Relative RMSE of `image` against `reference` over the masked pixels and their channels, and
/// the number of pixels.
fn masked_error(image: &Image, reference: &Image, mask: &[bool]) -> (f64, usize) {
    let pixels = mask.iter().filter(|k| **k).count();
    (relative_rmse_where(image, reference, mask), pixels)
}

/// The nearer intersection of the ray with the unit sphere at the origin.
fn unit_sphere_hit(origin: DVec3, dir: DVec3) -> Option<DVec3> {
    let b = origin.dot(dir);
    let disc = b * b - (origin.length_squared() - 1.0);
    (disc > 0.0).then(|| origin + dir * (-b - disc.sqrt()))
}

// ---------------------------------------------------------------------------------------------
// The smooth low-poly sphere under a sun

const SPHERE_ALBEDO: f32 = 0.8;
const SUN_LUX: f32 = 3.0;

/// The direction the sun's light travels in: from the upper left, in front of the sphere.
fn sun_travel() -> DVec3 {
    DVec3::new(0.5, -0.6, -0.6).normalize()
}

fn sphere_camera() -> Camera {
    Camera::looking(Vec3::new(0.0, 0.0, 4.0), Vec3::NEG_Z, 0.6)
}

/// A 16 x 8 UV sphere (224 triangles) under the sun, with exact vertex normals or none, of
/// `material`.
fn sphere_scene_of(dir: &TempDir, name: &str, smooth: bool, material: Value) -> Scene {
    let normal = |p: Vec3| p.normalize();
    let mesh = uv_sphere(
        16,
        8,
        false,
        smooth.then_some(&normal as &dyn Fn(Vec3) -> Vec3),
        0,
    );
    let path = GltfScene::new([mesh], json!([material]), sphere_camera())
        .lights([sun(sun_travel().as_vec3(), SUN_LUX)])
        .write(dir, name);
    Scene::load(&path, None).expect("sphere scene loads")
}

fn sphere_scene(dir: &TempDir, smooth: bool) -> Scene {
    let name = if smooth { "smooth" } else { "flat" };
    sphere_scene_of(dir, name, smooth, lambert(SPHERE_ALBEDO, 0.0))
}

/// The true sphere: (a / pi) E max(0, n . l); the comparison keeps pixels whose 16 film points
/// all see it at n . v >= 0.35 (away from the silhouette) and n . l >= 0.3 (away from the
/// terminator, where the facets' own shadow line differs from the sphere's).
fn analytic_sphere(scene: &Scene, size: u32) -> (Image, Vec<bool>) {
    let l = -sun_travel();
    let radiance = |origin: DVec3, dir: DVec3| {
        unit_sphere_hit(origin, dir).map_or(0.0, |n| {
            SPHERE_ALBEDO as f64 / PI * SUN_LUX as f64 * n.dot(l).max(0.0)
        })
    };
    let keep = |origin: DVec3, dir: DVec3| {
        unit_sphere_hit(origin, dir).is_some_and(|n| -n.dot(dir) >= 0.35 && n.dot(l) >= 0.3)
    };
    reference_image(scene, size, radiance, keep)
}

const SPHERE_SIZE: u32 = 48;

/// NEE on the smooth 16 x 8 sphere against the true sphere: interpolated normals shade it as the
/// sphere is shaded, the facets' own normals do not.
#[test]
fn smooth_low_poly_sphere_matches_the_analytic_sphere() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("sphere-nee");
    let smooth = sphere_scene(&dir, true);
    assert!(smooth.has_shading_normals());
    let (reference, mask) = analytic_sphere(&smooth, SPHERE_SIZE);
    let nee = render(&ctx, &smooth, settings(SPHERE_SIZE, SPHERE_SIZE, 2_000), 16);
    assert_finite(&nee.image);
    let (smooth_error, pixels) = masked_error(&nee.image, &reference, &mask);

    let flat = sphere_scene(&dir, false);
    assert!(!flat.has_shading_normals());
    let faceted = render(&ctx, &flat, settings(SPHERE_SIZE, SPHERE_SIZE, 2_000), 16);
    let (flat_error, _) = masked_error(&faceted.image, &reference, &mask);
    eprintln!(
        "sphere vs analytic over {pixels} pixels: smooth normals {smooth_error:.4}, facets {flat_error:.4}"
    );
    assert!(pixels >= 300, "only {pixels} pixels compared");
    assert!(
        smooth_error <= 0.03,
        "smooth normals: relative RMSE {smooth_error:.4} > 3%"
    );
    assert!(
        flat_error >= 0.06,
        "facets: relative RMSE {flat_error:.4}, the test does not tell them apart"
    );
    assert_no_validation_messages(&ctx);
}

/// Photons only on the smooth sphere against NEE on it: the density estimate's last segment
/// takes |w_p.n_s| / |w_p.n_g|. Lambert, and the glTF BRDF (dielectric base, roughness 0.6),
/// whose f at the visible point is about n_s too.
#[test]
fn smooth_sphere_photons_only_agree_with_nee() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("sphere-photons");
    let glossy = json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0],
        "metallicFactor": 0.0, "roughnessFactor": 0.6}});
    for (name, material) in [
        ("Lambert", lambert(SPHERE_ALBEDO, 0.0)),
        ("glTF BRDF", glossy),
    ] {
        let scene = sphere_scene_of(&dir, "sphere", true, material);
        let (_, mask) = analytic_sphere(&scene, SPHERE_SIZE);
        let nee = render(&ctx, &scene, settings(SPHERE_SIZE, SPHERE_SIZE, 2_000), 16);
        let photons = render(
            &ctx,
            &scene,
            photons_only(settings(SPHERE_SIZE, SPHERE_SIZE, 30_000)),
            256,
        );
        assert_finite(&photons.image);
        let (error, pixels) = masked_error(&photons.image, &nee.image, &mask);
        eprintln!(
            "sphere, {name}: photons only vs NEE over {pixels} pixels: relative RMSE {error:.4}"
        );
        assert!(
            error <= 0.05,
            "{name}: photons only vs NEE: relative RMSE {error:.4} > 5%"
        );
    }
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// A floor whose normals lean toward a wall: the adjoint correction of photon paths

/// The floor's NORMAL leans this far from +Y toward -X (the wall), everywhere.
const LEAN: f64 = 40.0 * PI / 180.0;
/// The sun's light arrives this far from the zenith, in the plane x = const (edge-on to the
/// wall: no direct light on either of its faces, no shadow).
const SUN_ZENITH: f64 = 30.0 * PI / 180.0;
const FLOOR_ALBEDO: f64 = 0.8;
/// Low, so that light the wall sends back to the floor and the floor returns is small (it is in
/// the reference all the same).
const WALL_ALBEDO: f64 = 0.1;
const FLOOR_X: [f64; 2] = [0.0, 4.0];
const FLOOR_Z: [f64; 2] = [-2.5, 2.5];
const WALL_Y: [f64; 2] = [0.2, 1.2];
const WALL_Z: [f64; 2] = [-0.5, 0.5];

fn lean_normal() -> DVec3 {
    DVec3::new(-LEAN.sin(), LEAN.cos(), 0.0)
}

fn sun_toward() -> DVec3 {
    DVec3::new(0.0, SUN_ZENITH.cos(), -SUN_ZENITH.sin())
}

/// A quad with corners `c[0..4]` in order, wound so its counter-clockwise normal is `facing`.
fn quad(c: [DVec3; 4], facing: DVec3, normals: Option<DVec3>, material: usize) -> Mesh {
    let positions = c.iter().map(|p| p.as_vec3().to_array()).collect();
    let ccw = (c[1] - c[0]).cross(c[2] - c[0]).dot(facing) > 0.0;
    let indices = if ccw {
        vec![0, 1, 2, 0, 2, 3]
    } else {
        vec![0, 2, 1, 0, 3, 2]
    };
    Mesh {
        normals: normals.map(|n| vec![n.as_vec3().to_array(); 4]),
        ..Mesh::new(positions, indices, material)
    }
}

fn leaning_floor_scene(dir: &TempDir) -> Scene {
    let (x, z) = (FLOOR_X, FLOOR_Z);
    let floor = quad(
        [
            DVec3::new(x[0], 0.0, z[0]),
            DVec3::new(x[1], 0.0, z[0]),
            DVec3::new(x[1], 0.0, z[1]),
            DVec3::new(x[0], 0.0, z[1]),
        ],
        DVec3::Y,
        Some(lean_normal()),
        0,
    );
    let (y, z) = (WALL_Y, WALL_Z);
    let wall = quad(
        [
            DVec3::new(0.0, y[0], z[0]),
            DVec3::new(0.0, y[0], z[1]),
            DVec3::new(0.0, y[1], z[1]),
            DVec3::new(0.0, y[1], z[0]),
        ],
        DVec3::X,
        None,
        1,
    );
    let camera = Camera::looking(Vec3::new(3.2, 1.4, 0.0), Vec3::new(-3.2, -0.75, 0.0), 0.75);
    let path = GltfScene::new(
        [floor, wall],
        json!([
            lambert(FLOOR_ALBEDO as f32, 0.0),
            lambert(WALL_ALBEDO as f32, 0.0)
        ]),
        camera,
    )
    .lights([sun((-sun_toward()).as_vec3(), SUN_LUX)])
    .write(dir, "leaning-floor");
    Scene::load(&path, None).expect("floor scene loads")
}

/// Cell centres and areas of a `nu` x `nv` grid on a rectangle: origin + u * du + v * dv.
fn grid(origin: DVec3, du: DVec3, dv: DVec3, nu: usize, nv: usize) -> Vec<(DVec3, f64)> {
    let area = du.cross(dv).length() / (nu * nv) as f64;
    (0..nu * nv)
        .map(|k| {
            let (i, j) = ((k % nu) as f64 + 0.5, (k / nu) as f64 + 0.5);
            (origin + du * (i / nu as f64) + dv * (j / nv as f64), area)
        })
        .collect()
}

/// How the floor sends light on: its radiance toward w, per unit of the sun's (a / pi) E.
#[derive(Clone, Copy, PartialEq)]
enum FloorModel {
    /// The shading-normal BSDF as camera paths see it (and photon paths with the adjoint
    /// correction): (l . n_s), whatever the direction.
    ShadingNormals,
    /// Photons without the correction, cosine-distributed about n_s with weight albedo:
    /// (l . n_g) (w . n_s) / (w . n_g).
    Uncorrected,
    /// The facet's own normal: (l . n_g).
    Geometric,
}

/// The floor and the wall's front, each a Lambert reflector of the other and the floor lit by
/// the sun, solved on the CPU by iterating the two-surface transport (6 rounds; midpoint
/// quadrature on 5 cm cells), radiance in cd/m^2. The floor reflects the wall's light about n_s
/// (its cosine w . n_s), the sun's as `model` says.
struct FloorWall {
    /// Cell centres and areas.
    floor: Vec<(DVec3, f64)>,
    wall: Vec<(DVec3, f64)>,
    /// Per floor cell, its radiance from the wall's light (the same toward every direction).
    floor_from_wall: Vec<f64>,
    /// Per wall cell, its front's radiance.
    wall_radiance: Vec<f64>,
    model: FloorModel,
}

impl FloorWall {
    fn sun_scale() -> f64 {
        FLOOR_ALBEDO / PI * SUN_LUX as f64
    }

    /// Sun-lit radiance of the floor toward direction `w` (unit, away from the floor).
    fn floor_sun(model: FloorModel, w: DVec3) -> f64 {
        let (l, n_s) = (sun_toward(), lean_normal());
        Self::sun_scale()
            * match model {
                FloorModel::ShadingNormals => l.dot(n_s).max(0.0),
                FloorModel::Uncorrected => l.y * w.dot(n_s).max(0.0) / w.y,
                FloorModel::Geometric => l.y,
            }
    }

    fn solve(model: FloorModel) -> FloorWall {
        let floor = grid(
            DVec3::new(FLOOR_X[0], 0.0, FLOOR_Z[0]),
            DVec3::X * (FLOOR_X[1] - FLOOR_X[0]),
            DVec3::Z * (FLOOR_Z[1] - FLOOR_Z[0]),
            80,
            100,
        );
        let wall = grid(
            DVec3::new(0.0, WALL_Y[0], WALL_Z[0]),
            DVec3::Y * (WALL_Y[1] - WALL_Y[0]),
            DVec3::Z * (WALL_Z[1] - WALL_Z[0]),
            20,
            20,
        );
        let mut solution = FloorWall {
            floor_from_wall: vec![0.0; floor.len()],
            wall_radiance: vec![0.0; wall.len()],
            floor,
            wall,
            model,
        };
        for _ in 0..6 {
            solution.wall_radiance = solution
                .wall
                .iter()
                .map(|(x, _)| solution.wall_at(*x))
                .collect();
            solution.floor_from_wall = solution
                .floor
                .iter()
                .map(|(y, _)| solution.floor_from_wall_at(*y))
                .collect();
        }
        solution
    }

    /// Front radiance of the wall at x: (a_w / pi) times the floor's radiance integrated
    /// against cos_wall cos_floor / d^2.
    fn wall_at(&self, x: DVec3) -> f64 {
        let mut irradiance = 0.0;
        for ((y, area), from_wall) in self.floor.iter().zip(&self.floor_from_wall) {
            let d = x - *y;
            let (d2, w) = (d.length_squared(), d.normalize());
            let (cos_wall, cos_floor) = (-w.x, w.y);
            if cos_wall <= 0.0 || cos_floor <= 0.0 {
                continue;
            }
            let radiance = Self::floor_sun(self.model, w) + from_wall;
            irradiance += radiance * cos_wall * cos_floor / d2 * area;
        }
        WALL_ALBEDO / PI * irradiance
    }

    /// The floor's radiance at y from the wall's light: (a_f / pi) times the wall's radiance
    /// integrated against (w . n_s) cos_wall / d^2 (Lambert about n_s, as camera paths see it).
    fn floor_from_wall_at(&self, y: DVec3) -> f64 {
        let n_s = lean_normal();
        let mut sum = 0.0;
        for ((x, area), radiance) in self.wall.iter().zip(&self.wall_radiance) {
            let d = *x - y;
            let (d2, w) = (d.length_squared(), d.normalize());
            let cos_wall = -w.x;
            if cos_wall <= 0.0 || w.y <= 0.0 {
                continue;
            }
            sum += radiance * w.dot(n_s).max(0.0) * cos_wall / d2 * area;
        }
        FLOOR_ALBEDO / PI * sum
    }

    /// The radiance a camera ray sees: the wall's front, or the floor (its sun-lit radiance as
    /// camera paths see it, plus the wall's light).
    fn radiance(&self, origin: DVec3, dir: DVec3) -> f64 {
        match floor_wall_hit(origin, dir) {
            Some((true, x)) => self.wall_at(x),
            Some((false, y)) => {
                Self::floor_sun(FloorModel::ShadingNormals, -dir) + self.floor_from_wall_at(y)
            }
            None => 0.0,
        }
    }
}

/// The first of the wall's front (true) and the floor (false) a ray hits, and where.
fn floor_wall_hit(origin: DVec3, dir: DVec3) -> Option<(bool, DVec3)> {
    let inside = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
    let wall = (dir.x < 0.0)
        .then(|| origin + dir * (-origin.x / dir.x))
        .filter(|p| inside(p.y, WALL_Y) && inside(p.z, WALL_Z));
    let floor = (dir.y < 0.0)
        .then(|| origin + dir * (-origin.y / dir.y))
        .filter(|p| inside(p.x, FLOOR_X) && inside(p.z, FLOOR_Z));
    match (wall, floor) {
        (Some(w), Some(f)) if (w - origin).length() > (f - origin).length() => Some((false, f)),
        (Some(w), _) => Some((true, w)),
        (None, Some(f)) => Some((false, f)),
        (None, None) => None,
    }
}

const FLOOR_SIZE: u32 = 48;

/// The reference image (pixel centres) and two masks: wall pixels away from its edges, floor
/// pixels at least 0.5 m in front of the wall.
fn floor_wall_reference(scene: &Scene, solution: &FloorWall) -> (Image, Vec<bool>, Vec<bool>) {
    let mut image = Image::new(FLOOR_SIZE, FLOOR_SIZE);
    let (mut wall_mask, mut floor_mask) = (Vec::new(), Vec::new());
    for y in 0..FLOOR_SIZE {
        for x in 0..FLOOR_SIZE {
            let centre = |dx: f64, dy: f64| {
                pinhole_ray(
                    scene,
                    FLOOR_SIZE,
                    FLOOR_SIZE,
                    (x as f64 + 0.5 + dx) / FLOOR_SIZE as f64,
                    (y as f64 + 0.5 + dy) / FLOOR_SIZE as f64,
                )
            };
            let (origin, dir) = centre(0.0, 0.0);
            image.set(x, y, [solution.radiance(origin, dir) as f32; 3]);
            let corners = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)].map(|(dx, dy)| {
                let (o, d) = centre(dx, dy);
                floor_wall_hit(o, d)
            });
            wall_mask.push(corners.iter().all(|h| {
                h.is_some_and(|(wall, p)| {
                    wall && p.y > WALL_Y[0] + 0.08
                        && p.y < WALL_Y[1] - 0.08
                        && p.z.abs() < WALL_Z[1] - 0.08
                })
            }));
            floor_mask.push(corners.iter().all(|h| {
                h.is_some_and(|(wall, p)| {
                    !wall && p.x > 0.5 && p.x < FLOOR_X[1] - 0.1 && p.z.abs() < FLOOR_Z[1] - 0.1
                })
            }));
        }
    }
    (image, wall_mask, floor_mask)
}

/// A floor whose NORMAL leans 40 degrees toward a wall, lit by a sun edge-on to the wall: the
/// wall sees only the floor's light, which photon paths carry. With the adjoint correction it
/// matches the shading-normal BSDF as NEE and camera paths see it (the reference solves the two
/// surfaces' transport on the CPU); the floor itself matches it by NEE and by photons alone.
#[test]
fn photons_scattered_by_leaning_normals_take_the_adjoint_correction() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("leaning-floor");
    let scene = leaning_floor_scene(&dir);
    assert!(scene.has_shading_normals());
    let solution = FloorWall::solve(FloorModel::ShadingNormals);
    let (reference, wall_mask, floor_mask) = floor_wall_reference(&scene, &solution);
    // What the reference would be without the correction, and with the facets' normals: the
    // test tells them apart.
    let (uncorrected, _, _) =
        floor_wall_reference(&scene, &FloorWall::solve(FloorModel::Uncorrected));
    let (geometric, _, _) = floor_wall_reference(&scene, &FloorWall::solve(FloorModel::Geometric));
    let (uncorrected_gap, wall_pixels) = masked_error(&uncorrected, &reference, &wall_mask);
    let (geometric_gap, _) = masked_error(&geometric, &reference, &wall_mask);

    let nee = render(&ctx, &scene, settings(FLOOR_SIZE, FLOOR_SIZE, 150_000), 64);
    assert_finite(&nee.image);
    let (wall_error, _) = masked_error(&nee.image, &reference, &wall_mask);
    let wall_mean = mean_ratio_where(&nee.image, &reference, &wall_mask);
    let (floor_nee, floor_pixels) = masked_error(&nee.image, &reference, &floor_mask);
    let photons = render(
        &ctx,
        &scene,
        photons_only(settings(FLOOR_SIZE, FLOOR_SIZE, 150_000)),
        64,
    );
    assert_finite(&photons.image);
    let (floor_photons, _) = masked_error(&photons.image, &reference, &floor_mask);
    eprintln!(
        "leaning floor: wall ({wall_pixels} pixels) {wall_error:.4}, mean {wall_mean:.4}x \
         (references without the correction {uncorrected_gap:.3}, with facet normals \
         {geometric_gap:.3} away); floor ({floor_pixels} pixels) NEE {floor_nee:.5}, photons \
         only {floor_photons:.4}"
    );
    assert!(
        wall_pixels >= 100 && floor_pixels >= 100,
        "{wall_pixels} wall, {floor_pixels} floor pixels"
    );
    assert!(
        wall_error <= 0.06,
        "wall: relative RMSE {wall_error:.4} > 6%"
    );
    assert!(
        (wall_mean - 1.0).abs() <= 0.02,
        "wall: mean {wall_mean:.4}x the reference's"
    );
    assert!(
        uncorrected_gap >= 0.15 && geometric_gap >= 0.15,
        "the references are too close"
    );
    assert!(
        floor_nee <= 0.01,
        "floor, NEE: relative RMSE {floor_nee:.5} > 1%"
    );
    assert!(
        floor_photons <= 0.03,
        "floor, photons only: relative RMSE {floor_photons:.4} > 3%"
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// Normals bent past 90 degrees

/// A unit vector from `n` turned by an angle in [0, 180] degrees about an axis across it, both
/// pseudo-random per position (a hash of its millimetres): about half of them face away from n.
fn bent(n: Vec3, p: Vec3) -> Vec3 {
    let key = (p * 1000.0).round().as_ivec3();
    let mut h = (key.x as u32).wrapping_mul(0x9e37_79b1)
        ^ (key.y as u32).wrapping_mul(0x85eb_ca77)
        ^ (key.z as u32).wrapping_mul(0xc2b2_ae3d);
    let mut next = || {
        h ^= h >> 15;
        h = h.wrapping_mul(0x2c1b_3c6d);
        h ^= h >> 12;
        h = h.wrapping_mul(0x297a_2d39);
        h ^= h >> 15;
        h as f32 / u32::MAX as f32
    };
    let (angle, around) = (
        next() * std::f32::consts::PI,
        next() * std::f32::consts::TAU,
    );
    let tangent = n.any_orthonormal_vector();
    let axis = Quat::from_axis_angle(n, around) * tangent;
    Quat::from_axis_angle(axis, angle) * n
}

/// A closed sphere, emission 1 on the inside, its NORMAL bent at random up to 180 degrees from
/// the true inward normal: the BSDF about a normal turned back to the geometric side, leaks
/// killed. Energy conservation bounds every pixel by Le / (1 - a) (2 for Lambert albedo 0.5, and
/// for a mirror of reflectance 0.5: sum of 0.5^k), by NEE and by photons alone, and the two
/// agree. (Without the adjoint correction and the density estimate's ratio, pixels passed 2.)
#[test]
fn normals_bent_past_ninety_degrees_stay_finite_and_energy_bounded() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("bent");
    let camera = Camera::looking(Vec3::ZERO, Vec3::new(0.3, -0.2, -1.0), 1.2);
    let bent_inward = |p: Vec3| bent(-p.normalize(), p);
    let materials = json!([
        lambert(0.5, 1.0),
        {"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0],
            "metallicFactor": 1.0, "roughnessFactor": 0.0}, "emissiveFactor": [1.0, 1.0, 1.0]},
    ]);
    let mut faced_away = 0;
    let sphere = uv_sphere(12, 6, true, Some(&bent_inward), 0);
    for (p, n) in sphere
        .positions
        .iter()
        .zip(sphere.normals.as_ref().unwrap())
    {
        faced_away += (Vec3::from(*n).dot(-Vec3::from(*p).normalize()) < 0.0) as usize;
    }
    let path = GltfScene::new([sphere], materials.clone(), camera).write(&dir, "lambert");
    let lambert_scene = Scene::load(&path, None).expect("loads");
    assert!(lambert_scene.has_shading_normals());
    let mirror = Mesh {
        material: 1,
        ..uv_sphere(12, 6, true, Some(&bent_inward), 0)
    };
    let path = GltfScene::new([mirror], materials, camera).write(&dir, "mirror");
    let mirror_scene = Scene::load(&path, None).expect("loads");

    let size = 24;
    let nee = render(&ctx, &lambert_scene, settings(size, size, 20_000), 32);
    let photons = render(
        &ctx,
        &lambert_scene,
        photons_only(settings(size, size, 20_000)),
        32,
    );
    let mirror = render(&ctx, &mirror_scene, settings(size, size, 1_000), 8);
    let summary = |image: &Image| {
        let values: Vec<f64> = image.pixels.iter().flatten().map(|v| *v as f64).collect();
        let max = values.iter().cloned().fold(f64::MIN, f64::max);
        let min = values.iter().cloned().fold(f64::MAX, f64::min);
        (values.iter().sum::<f64>() / values.len() as f64, min, max)
    };
    for (name, image) in [
        ("Lambert, NEE", &nee.image),
        ("Lambert, photons only", &photons.image),
        ("mirror", &mirror.image),
    ] {
        assert_finite(image);
        let (mean, min, max) = summary(image);
        eprintln!("bent normals ({faced_away} of the vertex normals face away), {name}: mean {mean:.4}, min {min:.4}, max {max:.4} (bound 2)");
        assert!(
            min >= 1.0 - 1e-3,
            "{name}: a pixel at {min}, below the emission 1 it sees"
        );
        assert!(mean <= 2.0, "{name}: mean {mean} above the bound 2");
        assert!(max <= 2.0, "{name}: a pixel at {max}, above the bound 2");
    }
    let ratio = nee.image.mean_all() / photons.image.mean_all();
    assert!(
        (ratio - 1.0).abs() <= 0.02,
        "Lambert: NEE / photons only = {ratio:.4}"
    );
    assert_no_validation_messages(&ctx);
}
