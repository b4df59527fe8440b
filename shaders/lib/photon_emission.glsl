// Photon emission: where a light's photon starts, where it goes and the flux it carries, from
// the light and two uniform samples (photon_pass.comp draws them; shaders/tests/agreement_test.comp
// gives them, so tests/host_shader_agreement_device.rs can hold the light probe's emission and the
// host's flux bound, src/render/scene_data/lights.rs, against this one definition). Requires
// bindings.glsl, sampling.glsl, trace.glsl, light_sampling.glsl, lights.glsl.
#ifndef PHOTON_EMISSION_GLSL
#define PHOTON_EMISSION_GLSL

// The photon that light `light` (picked with probability p_select = photon_pdf) emits from the
// uniform samples u_pos and u_dir: its origin, unit direction and flux Phi_p.
// Phi_p = Le * pi * A / p_select for a cosine-distributed direction from an area light;
// Phi_p = I * 4 pi / p_select for a point light, uniform direction;
// Phi_p = I att(w) / (pdf_w p_select) for a spot light, w uniform in the outer cone;
// Phi_p = E pi r^2 / p_select for a directional light and L(w) pi r^2 / (pdf_w p_select) for the
// environment (L 4 pi pi r^2 / p_select when constant), from a disc of the scene's bounding
// radius r outside it.
void emit_photon_from_light(uint light, vec2 u_pos, vec2 u_dir, out vec3 origin, out vec3 dir, out vec3 flux) {
    float p_select = max(light_selection_pdf(light), 1e-30);
    if (HAS_POINT_LIGHTS && light_kind(light) == LIGHT_POINT) {
        origin = light_at(light).position.xyz;
        dir = sample_uniform_sphere(u_dir);
        flux = light_at(light).emission.rgb * (4.0 * PI / p_select);
    } else if (HAS_SPOT_LIGHTS && light_kind(light) == LIGHT_SPOT) {
        GpuLight l = light_at(light);
        float cos_outer = l.cos_outer;
        vec3 local = sample_spot_cone(cos_outer, u_dir);
        origin = l.position.xyz;
        dir = to_world_frame(l.direction.xyz, local);
        float falloff = spot_falloff(local.z, l.falloff_scale, l.falloff_offset);
        flux = l.emission.rgb * (falloff / (spot_cone_pdf(cos_outer) * p_select));
    } else if (HAS_DIRECTIONAL_LIGHTS && light_kind(light) == LIGHT_DIRECTIONAL) {
        float r = frame.scene_sphere_radius;
        dir = light_at(light).direction.xyz;
        origin = sample_bounding_disc(frame.scene_sphere_centre.xyz, r, dir, u_pos);
        flux = light_at(light).emission.rgb * (PI * r * r / p_select);
    } else if (has_environment() && light_kind(light) == LIGHT_ENVIRONMENT) {
        // Toward the scene from a sky direction w: Phi = L(w) pi r^2 / (pdf_w(w) p_select).
        float r = frame.scene_sphere_radius;
        float pdf_env_w;
        vec3 w_sky = sample_environment(u_dir, pdf_env_w);
        dir = -w_sky;
        origin = sample_bounding_disc(frame.scene_sphere_centre.xyz, r, dir, u_pos);
        flux = pdf_env_w > 0.0 ? environment_radiance(w_sky) * (PI * r * r / (pdf_env_w * p_select)) : vec3(0.0);
    } else {
        vec3 light_n;
        vec3 y = sample_triangle_light(light, u_pos, light_n);
        dir = sample_cosine_hemisphere(light_n, u_dir);
        GpuLight l = light_at(light);
        origin = offset_ray_origin(y, triangle_scale(l.position.xyz, l.edge1.xyz, l.edge2.xyz), light_n, light_n);
        flux = light_at(light).emission.rgb * (PI * light_at(light).area / p_select);
    }
}

#endif
