// Light selection by power and light sampling. Requires bindings.glsl, sampling.glsl.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

// Light selection by power: the CDF is stored as 0.32 fixed point (GpuLight.selection.x), and
// selection.y is exactly the width of each light's interval, so the pdf used for weights and
// flux is the probability with which `u` (32 random bits) picks the light.
uint select_light(uint u) {
    uint lo = 0u;
    uint hi = frame.sizes.y - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1u;
        if (floatBitsToUint(lights[mid].selection.x) <= u) lo = mid; else hi = mid - 1u;
    }
    return lo;
}

uint light_kind(uint light) { return floatBitsToUint(lights[light].p0_kind.w); }
float light_selection_pdf(uint light) { return lights[light].selection.y; }

// Uniform point on an emissive triangle: pdf_a = 1 / area. Returns the point; `normal` is the
// unit emitting (counter-clockwise) normal.
vec3 sample_triangle_light(uint light, vec2 u, out vec3 normal) {
    GpuLight l = lights[light];
    vec2 b = sample_triangle_barycentrics(u);
    normal = normalize(cross(l.e1_area.xyz, l.e2.xyz));
    return l.p0_kind.xyz + b.x * l.e1_area.xyz + b.y * l.e2.xyz;
}

// pdf_a of sample_triangle_light at a point p of the light's triangle: 1 / area.
float triangle_light_pdf_a(uint light, vec3 p) { return 1.0 / lights[light].e1_area.w; }

#endif
