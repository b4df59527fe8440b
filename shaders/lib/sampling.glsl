// Pure sampling routines; pdfs are with respect to solid angle (pdf_w) or area (pdf_a).
#ifndef SAMPLING_GLSL
#define SAMPLING_GLSL

#define PI 3.14159265358979323846
#define INV_PI 0.31830988618379067154

// Orthonormal basis around unit n (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
void make_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// Cosine-weighted hemisphere around n (Malley's method); pdf_w = cos(theta) / pi.
vec3 sample_cosine_hemisphere(vec3 n, vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    vec3 t, b;
    make_basis(n, t, b);
    float z = sqrt(max(0.0, 1.0 - u.x));
    return normalize(t * (r * cos(phi)) + b * (r * sin(phi)) + n * z);
}

// pdf_w of sample_cosine_hemisphere: cos(theta) / pi above the surface, 0 below.
float cosine_hemisphere_pdf(vec3 n, vec3 w) { return max(dot(n, w), 0.0) * INV_PI; }

// Uniform direction on the sphere; pdf_w = 1 / (4 pi).
vec3 sample_uniform_sphere(vec2 u) {
    float z = 1.0 - 2.0 * u.x;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), z);
}

float uniform_sphere_pdf() { return 0.25 * INV_PI; }

// Uniform point on a triangle as barycentrics (b1, b2) (Heitz 2019 low-distortion map would
// also do; the square-root map is exact): pdf_a = 1 / area.
vec2 sample_triangle_barycentrics(vec2 u) {
    float s = sqrt(u.x);
    return vec2(1.0 - s, u.y * s);
}

// pdf of sample_triangle_barycentrics with respect to d b1 d b2: 2 on the triangle
// b1, b2 >= 0, b1 + b2 <= 1 (area 1/2), 0 elsewhere.
float triangle_barycentrics_pdf(vec2 b) {
    return (b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0) ? 2.0 : 0.0;
}

// Veach's power heuristic (beta = 2) for two strategies with one sample each, as
// 1 / (1 + (pdf_b / pdf_a)^2) so that huge pdfs (grazing or tiny lights) cannot overflow.
float power_heuristic(float pdf_a, float pdf_b) {
    if (!(pdf_a > 0.0)) return 0.0;
    float r = pdf_b / pdf_a;
    return isinf(pdf_a) ? 1.0 : 1.0 / (1.0 + r * r);
}

bool all_finite(vec3 v) { return !any(isnan(v)) && !any(isinf(v)); }

float max_component(vec3 v) { return max(v.x, max(v.y, v.z)); }
float mean_component(vec3 v) { return (v.x + v.y + v.z) * (1.0 / 3.0); }

#endif
