//! The frame constants (FrameConstants, shaders/lib/interface.glsl) of a scene posed at a
//! shutter time: camera basis, lens, image and grid sizes, radius rule, light totals; and the
//! camera ray they give, as shaders/lib/camera.glsl traces it (`camera_ray`, held against the
//! shader by tests/host_shader_agreement_device.rs).

use super::*;

/// The frame constants of `scene` as posed at shutter time `time` (0 without motion).
pub(super) fn frame_constants(
    scene: &Scene,
    settings: &RenderSettings,
    data: &SceneData,
    time: f32,
    capacity: PhotonCapacity,
) -> FrameConstants {
    let m = scene.camera.world_from_camera;
    let origin = m.w_axis.truncate();
    let right = m.x_axis.truncate().normalize_or_zero();
    let up = m.y_axis.truncate().normalize_or_zero();
    let forward = -m.z_axis.truncate().normalize_or_zero();
    let tan_y = (scene.camera.yfov * 0.5).tan();
    let tan_x = tan_y * settings.width as f32 / settings.height as f32;
    let pixels = settings.width * settings.height;
    let points = settings.hit_point_count() as u32;
    let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
    let scale = flux_to_fixed_scale(data.max_photon_flux);
    let (aperture, focus) = scene
        .camera
        .lens
        .map_or((0.0, 1.0), |l| (l.aperture_radius, l.focus_distance));
    FrameConstants {
        camera_origin: v4(origin, 0.0),
        camera_right: v4(right * tan_x, 0.0),
        camera_up: v4(up * tan_y, 0.0),
        camera_forward: v4(forward, 0.0),
        lens_right: v4(right * aperture, 0.0),
        lens_up: v4(up * aperture, 0.0),
        scene_sphere_centre: v4(data.scene_sphere_centre, 0.0),
        environment_radiance: v4(Vec3::from(data.environment_radiance), 0.0),
        focus_distance: focus,
        shutter_time: time,
        pixel_angle: 2.0 * tan_y / settings.height as f32,
        seed: settings.seed,
        scene_sphere_radius: data.scene_sphere_radius,
        total_light_power: data.total_power,
        light_count: data.lights.len() as u32,
        environment_light: data.environment_light,
        environment_map_width: data.environment_map_size[0],
        environment_map_height: data.environment_map_size[1],
        width: settings.width,
        height: settings.height,
        pixel_count: pixels,
        hit_point_count: points,
        hit_points_per_pixel: settings.hit_points_per_pixel(),
        max_path_depth: settings.max_depth,
        triangle_count: data.triangles.len() as u32,
        photons_per_pass: settings.photons_per_iteration,
        photon_capacity: capacity.photons,
        grid_entry_capacity: capacity.entries,
        hash_cells: capacity.hash_cells,
        flux_to_fixed: scale,
        fixed_to_flux: 1.0 / scale,
        initial_radius: settings.initial_radius.unwrap_or(0.0),
        initial_radius_pixels: settings.radius_pixels,
        alpha: settings.effective_alpha(),
        kernel_second_moment: settings.kernel.second_moment() as f32,
        photon_paths_per_invocation: 1,
        camera_paths_per_invocation: 1,
        pad_end0: 0,
        pad_end1: 0,
        pad_end2: 0,
    }
}

/// The primary ray (origin, unit direction) through film point `ndc` (x right, y up, in
/// [-1, 1]) with lens sample `lens_u` in [0, 1)^2: shaders/lib/camera.glsl's `camera_ray` on the
/// host, a thin lens when `thin_lens` (the plan's lens), else the pinhole.
pub fn camera_ray(
    frame: &FrameConstants,
    thin_lens: bool,
    ndc: Vec2,
    lens_u: Vec2,
) -> (Vec3, Vec3) {
    let v3 = |v: [f32; 4]| Vec3::new(v[0], v[1], v[2]);
    let pinhole =
        v3(frame.camera_forward) + ndc.x * v3(frame.camera_right) + ndc.y * v3(frame.camera_up);
    let origin = v3(frame.camera_origin);
    if !thin_lens {
        return (origin, pinhole.normalize());
    }
    let lens = concentric_disc(lens_u);
    let focus_point = origin + frame.focus_distance * pinhole;
    let origin = origin + lens.x * v3(frame.lens_right) + lens.y * v3(frame.lens_up);
    (origin, (focus_point - origin).normalize())
}

/// Shirley & Chiu's (1997) concentric map of the unit square onto the unit disc, as
/// camera.glsl's `sample_concentric_disc`.
fn concentric_disc(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let quarter = 0.25 * std::f32::consts::PI;
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, quarter * (o.y / o.x))
    } else {
        (o.y, 2.0 * quarter - quarter * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}
