// KHR_materials_volume absorption inside dielectrics (SPEC_HAS_VOLUME): Beer-Lambert,
// throughput *= exp(-sigma_a d) over the distance d a path travels inside, with
// sigma_a = -ln(attenuationColor) / attenuationDistance per channel (the host packs it into
// GpuMaterial.absorption). thicknessFactor is not used: the extension allows
// a renderer that traces closed meshes to take the real distance instead.
// Which medium a path is in is the side it took at its last transmission: crossing a
// dielectric surface against its counter-clockwise normal enters that material's volume,
// crossing along it returns to air, reflections keep the medium. One medium at a time: nested
// volumes are approximated (inside an inner volume its absorption applies, and leaving it
// returns to air, not to the outer volume), and a path that escapes the scene from inside an
// open mesh is not absorbed on its way out.
// Requires bindings.glsl.
#ifndef VOLUME_GLSL
#define VOLUME_GLSL

// exp(-sigma_a d); 1 in air (sigma_a 0).
vec3 volume_transmittance(vec3 sigma_a, float distance) {
    return exp(-sigma_a * distance);
}

// The absorption coefficient of the medium after scattering at a surface of `material` (unit
// counter-clockwise normal `ng`) from `dir_in` (toward the surface) to `dir_out`, the path
// having been in `sigma_a` before.
vec3 medium_after_scattering(uint material, vec3 ng, vec3 dir_in, vec3 dir_out, vec3 sigma_a) {
    bool crossed = (dot(dir_in, ng) < 0.0) == (dot(dir_out, ng) < 0.0);
    if (!crossed) return sigma_a;
    return dot(dir_out, ng) < 0.0 ? materials[material].absorption : vec3(0.0);
}

#endif
