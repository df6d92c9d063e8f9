#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL
// The course's lighting equation, in eye space (the eye at the origin):
//   I = A + E + sum_i att_i L_i (D max(N.L, 0) + specular_i)
// att_i = 1 / (kc + kl d + kq d^2) for point and spot lights, 1 for directional ones;
// spot lights are further scaled by OpenGL's spot factor. The specular term is
//   phong:            S max(R.V, 0)^s, R the reflection of L about N
//   blinn-phong:      S max(N.H, 0)^s, H the half vector of L and V
//   torrance-sparrow: pi F D_ggx G max(N.L, 0), GGX with alpha = roughness^2,
//                     G the height-correlated Smith visibility (as in glTF 2.0),
//                     F = S + (1 - S)(1 - V.H)^5 (Schlick).
// light_sums returns the diffuse and the specular sums separately, so that a
// texture can modulate the first and not the second (GL_SEPARATE_SPECULAR_COLOR);
// with HAS_SHADOWS each light is scaled by its shadow maps' visibility
// (shadows.glsl). specular_term is shared with the ray tracer (raytrace.comp),
// which chooses the illumination model per material at run time.
#include "brdf.glsl"
#include "shadows.glsl"

// The specular term of one light (before its radiance) for illumination `model`
// (ILLUMINATION_PHONG, _BLINN_PHONG or _TORRANCE_SPARROW); alpha = roughness^2.
vec3 specular_term(int model, vec3 N, vec3 L, vec3 V, vec3 specular, float shininess, float alpha,
                   float n_dot_l) {
    if (model == ILLUMINATION_PHONG) {
        vec3 R = reflect(-L, N);
        return specular * phong_power(max(dot(R, V), 0.0), shininess);
    }
    vec3 H = normalize(L + V);
    if (model == ILLUMINATION_BLINN_PHONG) {
        return specular * phong_power(max(dot(N, H), 0.0), shininess);
    }
    if (n_dot_l <= 0.0) return vec3(0.0);
    float n_dot_v = max(dot(N, V), 1e-4);
    float n_dot_h = max(dot(N, H), 0.0);
    float v_dot_h = max(dot(V, H), 0.0);
    vec3 F = specular + (vec3(1.0) - specular) * pow(max(1.0 - v_dot_h, 0.0), 5.0);  // V = L: 1 - 1 may round below 0, and pow of it is NaN
    return PI * F * ggx_distribution(n_dot_h, alpha) * smith_visibility(n_dot_l, n_dot_v, alpha) * n_dot_l;
}

void light_sums(vec3 position, vec3 normal, vec3 diffuse, vec3 specular, float shininess, float roughness,
                out vec3 diffuse_sum, out vec3 specular_sum) {
    vec3 N = normalize(normal);
    vec3 V = normalize(-position);
    diffuse_sum = vec3(0.0);
    specular_sum = vec3(0.0);
    float alpha = roughness * roughness;
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, position, L, radiance)) continue;
#if HAS_SHADOWS
        radiance *= shadow_visibility(i, position, N, lights[i].position.w == 0.0 ? vec3(0.0)
                                                                            : lights[i].position.xyz - position);
#endif
        float n_dot_l = max(dot(N, L), 0.0);
        diffuse_sum += radiance * diffuse * n_dot_l;
        specular_sum += radiance * specular_term(ILLUMINATION, N, L, V, specular, shininess, alpha, n_dot_l);
    }
}
#endif  // LIGHTING_GLSL
