// Direct light at a camera vertex, shared by camera_pass (SPPM, PM) and direct_pass (PPM, at
// the fixed hit points). Requires bindings.glsl, rng.glsl, sampling.glsl, trace.glsl,
// shading_normals.glsl, materials.glsl, light_sampling.glsl, lights.glsl.
#ifndef DIRECT_LIGHT_GLSL
#define DIRECT_LIGHT_GLSL

// Direct light at a reflecting vertex (Lambert or the glTF BRDF; `n` faces w_o): one light
// sample and one BSDF sample combined with the power heuristic (Veach 1997 §9.2; pbrt-v4
// SampleLd), both weighted by the real BSDF value and pdf. Point, spot and directional lights
// have no BSDF strategy; a BSDF-sampled ray that escapes sees the environment. `scale` is the
// vertex's Hit.scale (ray epsilons). `ns` is the shading normal on n's side (n itself without
// shading normals): the BSDF and its cosine |w_i.ns| work about it (radiance transport needs no
// correction, lib/shading_normals.glsl), while a direction that leaves through the true surface
// (w_i.n <= 0) gets nothing and shadow rays start off n's side.
vec3 estimate_direct(vec3 x, float scale, vec3 n, vec3 ns, vec3 w_o, Surface s, inout uvec4 rng, inout uint rays) {
    vec3 radiance = vec3(0.0);
    uint light = select_light_for_nee(rng_next_bits(rng));
    float p_select = light_nee_selection_pdf(light);
    vec2 u_light = rng_next2(rng);
    vec2 u_bsdf = rng_next2(rng);
    bool glossy = HAS_GLOSSY && s.kind == MATERIAL_METALLIC_ROUGHNESS;
    float u_lobe = glossy ? rng_next(rng) : 0.0;
    vec3 origin = offset_ray_origin(x, scale, n, n);
    Hit hit;

    if (HAS_POINT_LIGHTS && light_kind(light) == LIGHT_POINT) {
        vec3 to_light = light_at(light).position.xyz - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = shading_cosine(n, ns, w_i);
        if (cos_x > 0.0 && dist_sq > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-5), true, hit)) {
                // L = f I cos / d^2 (KHR_lights_punctual intensity in cd).
                vec3 f = reflection_f(s.kind, s, ns, w_o, w_i);
                radiance += f * light_at(light).emission.rgb * cos_x / (dist_sq * p_select);
            }
        }
    }

    if (HAS_SPOT_LIGHTS && light_kind(light) == LIGHT_SPOT) {
        GpuLight l = light_at(light);
        vec3 to_light = l.position.xyz - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = shading_cosine(n, ns, w_i);
        // Falloff at the angle between the cone's axis and the direction to x.
        float falloff = spot_falloff(-dot(l.direction.xyz, w_i), l.falloff_scale, l.falloff_offset);
        if (cos_x > 0.0 && dist_sq > 0.0 && falloff > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-5), true, hit)) {
                // L = f I att cos / d^2 (KHR_lights_punctual intensity in cd).
                vec3 f = reflection_f(s.kind, s, ns, w_o, w_i);
                radiance += f * l.emission.rgb * (falloff * cos_x / (dist_sq * p_select));
            }
        }
    }

    if (HAS_DIRECTIONAL_LIGHTS && light_kind(light) == LIGHT_DIRECTIONAL) {
        vec3 w_i = -light_at(light).direction.xyz;
        float cos_x = shading_cosine(n, ns, w_i);
        if (cos_x > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, RAY_T_MAX, true, hit)) {
                // E in lux on a surface facing the light: L = f E cos.
                vec3 f = reflection_f(s.kind, s, ns, w_o, w_i);
                radiance += f * light_at(light).emission.rgb * (cos_x / p_select);
            }
        }
    }

    if (has_environment() && light_kind(light) == LIGHT_ENVIRONMENT) {
        // Light strategy of the environment: uniform directions, or the map's importance sampling.
        float pdf_env_w;
        vec3 w_i = sample_environment(u_light, pdf_env_w);
        float cos_x = shading_cosine(n, ns, w_i);
        if (cos_x > 0.0 && pdf_env_w > 0.0) {
            float pdf_light_w = p_select * pdf_env_w;
            float pdf_bsdf_w = reflection_pdf(s.kind, s, ns, w_o, w_i);
            rays += 1u;
            if (!trace_ray(origin, w_i, RAY_T_MAX, true, hit)) {
                float weight = power_heuristic(pdf_light_w, pdf_bsdf_w);
                vec3 f = reflection_f(s.kind, s, ns, w_o, w_i);
                radiance += f * environment_radiance(w_i) * (cos_x * weight / pdf_light_w);
            }
        }
    }

    if (HAS_AREA_LIGHTS && light_kind(light) == LIGHT_TRIANGLE) {
        vec3 light_n;
        vec3 y = sample_triangle_light(light, u_light, light_n);
        vec3 to_light = y - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = shading_cosine(n, ns, w_i);
        float cos_y = -dot(light_n, w_i);
        if (cos_x > 0.0 && cos_y > 0.0) {
            float pdf_light_w = p_select * dist_sq / (cos_y * light_at(light).area);
            float pdf_bsdf_w = reflection_pdf(s.kind, s, ns, w_o, w_i);
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-4), true, hit)) {
                float weight = power_heuristic(pdf_light_w, pdf_bsdf_w);
                vec3 f = reflection_f(s.kind, s, ns, w_o, w_i);
                radiance += f * light_at(light).emission.rgb * cos_x * weight / pdf_light_w;
            }
        }
    }

    // BSDF strategy: a BSDF-sampled direction that hits an emitter's front or escapes to the
    // environment. (Spec constants copied to locals: see kernel_is_biweight().)
    bool area_lights = HAS_AREA_LIGHTS;
    if (area_lights || has_environment()) {
        vec3 w_i;
        vec3 f_cos_over_pdf;
        float pdf_bsdf_w;
        bool sampled = true;
        if (glossy) {
            vec3 t, b;
            make_basis(ns, t, b);
            vec3 w_o_local = evaluation_w_o(to_local(w_o, t, b, ns));
            vec3 w_i_local;
            sampled = gltf_brdf_sample(s, w_o_local, vec3(u_bsdf, u_lobe), w_i_local);
            pdf_bsdf_w = sampled ? gltf_brdf_pdf(s, w_o_local, w_i_local) : 0.0;
            sampled = sampled && pdf_bsdf_w > 0.0;
            f_cos_over_pdf = sampled ? gltf_brdf_f(s, w_o_local, w_i_local) * (w_i_local.z / pdf_bsdf_w) : vec3(0.0);
            w_i = normalize(from_local(w_i_local, t, b, ns));
        } else {
            // f cos / pdf_w = albedo for a cosine-sampled Lambert direction.
            w_i = sample_cosine_hemisphere(ns, u_bsdf);
            pdf_bsdf_w = max(dot(ns, w_i), 0.0) * INV_PI;
            f_cos_over_pdf = s.base_color;
        }
        // A direction sampled about ns that leaves through the true surface: a leak, no light.
        if (HAS_SHADING_NORMALS) sampled = sampled && dot(n, w_i) > 0.0;
        if (sampled) {
            rays += 1u;
            bool hit_any = trace_ray(origin, w_i, RAY_T_MAX, false, hit);
            if (HAS_AREA_LIGHTS && hit_any) {
                uint hit_light = triangle_light(hit.triangle);
                vec3 ng = triangle_normal(hit.triangle);
                float cos_y = -dot(normalize(ng), w_i);
                if (hit_light != 0u && cos_y > 0.0) {
                    uint l = hit_light - 1u;
                    float pdf_light_w = light_nee_selection_pdf(l) * hit.t * hit.t / (cos_y * light_at(l).area);
                    float weight = power_heuristic(pdf_bsdf_w, pdf_light_w);
                    radiance += f_cos_over_pdf * light_at(l).emission.rgb * weight;
                }
            }
            if (has_environment() && !hit_any) {
                uint l = frame.environment_light;
                float pdf_light_w = light_nee_selection_pdf(l) * environment_sample_pdf_w(w_i);
                radiance += f_cos_over_pdf * environment_radiance(w_i) * power_heuristic(pdf_bsdf_w, pdf_light_w);
            }
        }
    }
    return radiance;
}

// Adds this iteration's L_direct sample of hit point `point` to its sum, with Kahan
// compensation (long runs add 1e5+ iterations). A non-finite sample would poison the sum
// forever; it is dropped (and cannot arise from valid input).
void accumulate_direct(uint point, vec3 radiance) {
    if (!all_finite(radiance)) radiance = vec3(0.0);
    DirectAccum acc = direct_accum[point];
    precise vec3 y = radiance - acc.compensation.rgb;
    precise vec3 t = acc.sum.rgb + y;
    precise vec3 c = (t - acc.sum.rgb) - y;
    acc.compensation.rgb = c;
    acc.sum.rgb = t;
    acc.last = vec4(radiance, 0.0);
    direct_accum[point] = acc;
}

#endif
