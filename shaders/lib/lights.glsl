// Light selection by power and light sampling. Requires bindings.glsl, sampling.glsl,
// light_sampling.glsl.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

// Light selection: a CDF stored as 0.32 fixed point per light, and the exact width of each
// light's interval beside it, so the pdf used for weights and flux is the probability with which
// `u` (32 random bits) picks the light. Photons use the power CDF (photon_cdf_start, photon_pdf),
// NEE its own (nee_cdf_start, nee_pdf: power, or with a sun or sky half power, half uniform).
uint search_light_cdf(uint u, bool nee) {
    uint lo = 0u;
    uint hi = frame.light_count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1u;
        uint start = nee ? light_at(mid).nee_cdf_start : light_at(mid).photon_cdf_start;
        if (start <= u) lo = mid; else hi = mid - 1u;
    }
    return lo;
}

uint select_light(uint u) { return search_light_cdf(u, false); }
uint select_light_for_nee(uint u) { return search_light_cdf(u, true); }

uint light_kind(uint light) { return light_at(light).kind; }
float light_selection_pdf(uint light) { return light_at(light).photon_pdf; }
float light_nee_selection_pdf(uint light) { return light_at(light).nee_pdf; }

// Uniform point on an emissive triangle: pdf_a = 1 / area. Returns the point; `normal` is the
// unit emitting (counter-clockwise) normal.
vec3 sample_triangle_light(uint light, vec2 u, out vec3 normal) {
    GpuLight l = light_at(light);
    vec2 b = sample_triangle_barycentrics(u);
    normal = normalize(cross(l.edge1.xyz, l.edge2.xyz));
    return l.position.xyz + b.x * l.edge1.xyz + b.y * l.edge2.xyz;
}

// pdf_a of sample_triangle_light at a point p of the light's triangle: 1 / area.
float triangle_light_pdf_a(uint light, vec3 p) { return 1.0 / light_at(light).area; }
// ---- environment (requires light_sampling.glsl) ----

// The map texel holding unit direction `dir`.
uint environment_texel(vec3 dir) {
    uvec2 size = uvec2(frame.environment_map_width, frame.environment_map_height);
    vec2 uv = equirect_uv(dir);
    uvec2 texel = min(uvec2(uv * vec2(size)), size - 1u);
    return texel.y * size.x + texel.x;
}

// Radiance arriving from unit direction `dir` (toward the sky): the constant colour, or the
// map's texel (piecewise constant, as its pdf).
vec3 environment_radiance(vec3 dir) {
    if (environment_is_map()) return environment_texels[environment_texel(dir)].rgb;
    return frame.environment_radiance.rgb;
}

// Solid-angle pdf with which sample_environment picks `dir`.
float environment_sample_pdf_w(vec3 dir) {
    if (environment_is_map()) return equirect_pdf_w(environment_texels[environment_texel(dir)].a, dir);
    return environment_pdf_w();
}

// First index in [first, first + count) whose inclusive CDF value exceeds u (the last if none):
// zero-probability entries are never chosen.
uint environment_cdf_search(uint first, uint count, float u) {
    uint lo = 0u;
    uint hi = count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1u;
        if (environment_cdf[first + mid] > u) hi = mid; else lo = mid + 1u;
    }
    return lo;
}

// A direction toward the sky: uniform for the constant environment; for a map a texel by
// luminance * sin(theta) (the marginal CDF over rows, then the row's CDF over columns; pbrt-v4
// PiecewiseConstant2D), uniform inside it. Returns the direction and its solid-angle pdf.
vec3 sample_environment(vec2 u, out float pdf_w) {
    if (!environment_is_map()) {
        pdf_w = environment_pdf_w();
        return sample_uniform_sphere(u);
    }
    uint width = frame.environment_map_width;
    uint height = frame.environment_map_height;
    uint marginal = width * height;
    uint row = environment_cdf_search(marginal, height, u.x);
    float row_lo = row > 0u ? environment_cdf[marginal + row - 1u] : 0.0;
    float row_hi = environment_cdf[marginal + row];
    float dv = clamp((u.x - row_lo) / max(row_hi - row_lo, 1e-30), 0.0, 1.0);
    uint first = row * width;
    uint column = environment_cdf_search(first, width, u.y);
    float col_lo = column > 0u ? environment_cdf[first + column - 1u] : 0.0;
    float col_hi = environment_cdf[first + column];
    float du = clamp((u.y - col_lo) / max(col_hi - col_lo, 1e-30), 0.0, 1.0);
    vec2 uv = vec2((float(column) + du) / float(width), (float(row) + dv) / float(height));
    vec3 dir = equirect_direction(uv);
    // The pdf of the texel `dir` maps back to, which environment_sample_pdf_w and
    // environment_radiance read: near a texel edge the round trip (trigonometry in f32, 4096 ulp
    // in Vulkan) can land in the neighbour of the texel drawn (6 of 65536 samples with acos),
    // whose pdf the MIS weights and L / pdf must share.
    pdf_w = environment_sample_pdf_w(dir);
    return dir;
}

#endif
