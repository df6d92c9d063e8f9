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
// texture can modulate the first and not the second (GL_SEPARATE_SPECULAR_COLOR).
// light_incidence and specular_term are its pieces, shared with the ray tracer
// (raytrace.comp), which chooses the illumination model per material at run time.
#include "lights.glsl"
#include "shadows.glsl"

const float PI = 3.14159265358979;

float ggx_distribution(float n_dot_h, float alpha) {
    float a2 = alpha * alpha;
    float k = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * k * k);
}

// V = G / (4 N.L N.V), height-correlated Smith (glTF 2.0, appendix B).
float smith_visibility(float n_dot_l, float n_dot_v, float alpha) {
    float a2 = alpha * alpha;
    float gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    float gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    float g = gv + gl;
    return g > 0.0 ? 0.5 / g : 0.0;
}

float phong_power(float x, float shininess) {
    // pow(0, 0) is undefined in GLSL; OpenGL's fixed pipeline treats it as 1.
    return shininess == 0.0 ? 1.0 : pow(x, shininess);
}

// Light i seen from `position`: the unit vector L toward it, its distance (0 for a
// directional light, which is infinitely far) and its attenuation times the spot
// factor; false where a spot light's cone leaves the point out.
bool light_incidence(int i, vec3 position, out vec3 L, out float dist, out float attenuation) {
    vec4 lp = lights[i].position;
    attenuation = 1.0;
    dist = 0.0;
    if (lp.w == 0.0) {
        L = normalize(lp.xyz);
        return true;
    }
    vec3 to_light = lp.xyz - position;
    dist = length(to_light);
    L = to_light / dist;
    vec3 k = lights[i].attenuation.xyz;
    attenuation = 1.0 / (k.x + k.y * dist + k.z * dist * dist);
#if HAS_SPOT
    vec4 spot = lights[i].spot;
    if (spot.w >= -1.0) {
        float c = dot(-L, spot.xyz);
        if (c < spot.w) return false;
        attenuation *= phong_power(max(c, 0.0), lights[i].color.w);
    }
#endif
    return true;
}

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
    vec3 F = specular + (vec3(1.0) - specular) * pow(1.0 - v_dot_h, 5.0);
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
        vec3 L;
        float dist, attenuation;
        if (!light_incidence(i, position, L, dist, attenuation)) continue;
#if HAS_SHADOWS
        attenuation *= shadow_visibility(i, position, N, lights[i].position.w == 0.0 ? vec3(0.0)
                                                                               : lights[i].position.xyz - position);
#endif
        float n_dot_l = max(dot(N, L), 0.0);
        vec3 radiance = attenuation * lights[i].color.rgb;
        diffuse_sum += radiance * diffuse * n_dot_l;
        specular_sum += radiance * specular_term(ILLUMINATION, N, L, V, specular, shininess, alpha, n_dot_l);
    }
}
