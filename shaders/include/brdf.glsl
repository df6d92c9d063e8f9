// What both material kinds share: the lights arriving at a point (direction and
// attenuated colour, OpenGL's attenuation and spot factor), and the microfacet
// terms of the course's torrance-sparrow illumination and of glTF's
// metallic-roughness BRDF (its appendix B): GGX, height-correlated Smith.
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
