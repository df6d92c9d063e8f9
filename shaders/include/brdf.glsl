// What both material kinds share: the lights arriving at a point (direction and
// attenuated colour, OpenGL's attenuation and spot factor), and the microfacet
// terms of the course's torrance-sparrow illumination and of glTF's
// metallic-roughness BRDF (its appendix B): GGX, height-correlated Smith, and that
// BRDF itself (pbr_brdf), which pbr.frag and the ray tracer (raytrace.comp) both use.
#ifndef BRDF_GLSL
#define BRDF_GLSL
#include "lights.glsl"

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

// Light i as seen from an eye-space position: the unit direction toward it and
// its colour times attenuation (and spot factor). False where a spot light's cone
// leaves the point dark.
bool light_incidence(int i, vec3 position, out vec3 L, out vec3 radiance) {
    vec4 lp = lights[i].position;
    float attenuation = 1.0;
    if (lp.w == 0.0) {
        L = normalize(lp.xyz);
    } else {
        vec3 to_light = lp.xyz - position;
        float d = length(to_light);
        L = to_light / d;
        vec3 k = lights[i].attenuation.xyz;
        attenuation = 1.0 / (k.x + k.y * d + k.z * d * d);
#if HAS_SPOT
        vec4 spot = lights[i].spot;
        if (spot.w >= -1.0) {
            float c = dot(-L, spot.xyz);
            if (c < spot.w) {
                radiance = vec3(0.0);
                return false;
            }
            attenuation *= phong_power(max(c, 0.0), lights[i].color.w);
        }
#endif
    }
    radiance = attenuation * lights[i].color.rgb;
    return true;
}

// glTF's BRDF times pi (the course's light convention: a white light head-on on a
// white Lambertian surface gives 1), for one light.
vec3 pbr_brdf(vec3 N, vec3 V, vec3 L, vec3 base, float metallic, float alpha) {
    vec3 H = normalize(L + V);
    float n_dot_l = max(dot(N, L), 0.0);
    float n_dot_v = max(dot(N, V), 1e-4);
    float n_dot_h = max(dot(N, H), 0.0);
    float x = pow(clamp(1.0 - dot(V, H), 0.0, 1.0), 5.0);  // clamped: V = L (a headlight) may round 1 - V.H below 0, and pow of it is NaN
    float specular = ggx_distribution(n_dot_h, alpha) * smith_visibility(n_dot_l, n_dot_v, alpha);
    float f_dielectric = 0.04 + 0.96 * x;
    vec3 f_metal = base + (vec3(1.0) - base) * x;
    vec3 dielectric = (1.0 - f_dielectric) * base / PI + vec3(f_dielectric * specular);
    vec3 metal = f_metal * specular;
    return PI * mix(dielectric, metal, metallic);
}
#endif  // BRDF_GLSL
