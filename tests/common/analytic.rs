//! Analytic images: the renderer's pinhole camera in f64 on the CPU (held against
//! `sppm::render::camera_ray`, and that against camera.glsl, by
//! tests/host_shader_agreement_device.rs), and pixel means over stratified film points.

use glam::DVec3;
use sppm::output::Image;
use sppm::scene::Scene;

/// The camera ray through film point (fx, fy) in [0, 1]^2 (y down) of a `width` x `height`
/// image: origin and unit direction, tan(yfov / 2) up, the aspect times that across.
pub fn pinhole_ray(scene: &Scene, width: u32, height: u32, fx: f64, fy: f64) -> (DVec3, DVec3) {
    let m = scene.camera.world_from_camera.as_dmat4();
    let tan_y = (scene.camera.yfov as f64 * 0.5).tan();
    let tan_x = tan_y * width as f64 / height as f64;
    let (nx, ny) = (2.0 * fx - 1.0, 1.0 - 2.0 * fy);
    let dir = -m.z_axis.truncate()
        + m.x_axis.truncate() * (nx * tan_x)
        + m.y_axis.truncate() * (ny * tan_y);
    (m.w_axis.truncate(), dir.normalize())
}

/// Film point `s` of `grid` x `grid` cell centres in pixel (x, y), row by row.
pub fn film_point(x: u32, y: u32, s: u32, grid: u32, width: u32, height: u32) -> (f64, f64) {
    let fx = (x as f64 + ((s % grid) as f64 + 0.5) / grid as f64) / width as f64;
    let fy = (y as f64 + ((s / grid) as f64 + 0.5) / grid as f64) / height as f64;
    (fx, fy)
}

/// Per pixel, the mean of `radiance(origin, dir)` over the camera rays through a `grid` x `grid`
/// of cell centres in the pixel.
pub fn analytic_image(
    scene: &Scene,
    width: u32,
    height: u32,
    grid: u32,
    radiance: impl Fn(DVec3, DVec3) -> [f64; 3],
) -> Image {
    let mut image = Image::new(width, height);
    let samples = grid * grid;
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f64; 3];
            for s in 0..samples {
                let (fx, fy) = film_point(x, y, s, grid, width, height);
                let (origin, dir) = pinhole_ray(scene, width, height, fx, fy);
                let value = radiance(origin, dir);
                for k in 0..3 {
                    sum[k] += value[k] / samples as f64;
                }
            }
            image.set(x, y, sum.map(|v| v as f32));
        }
    }
    image
}
