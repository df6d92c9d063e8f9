// The course's lighting equation, evaluated in eye space (the eye at the origin):
//   I = A + E + sum_i att_i L_i (D max(N.L, 0) + S max(N.H, 0)^s)
// with att_i = 1 / (kc + kl d + kq d^2) for point lights and 1 for directional ones,
// H the half vector between the direction to the light and the direction to the eye.
#include "lights.glsl"

vec3 blinn_phong(vec3 position, vec3 normal, vec3 ambient, vec3 diffuse, vec3 specular,
                 vec3 emission, float shininess) {
    vec3 N = normalize(normal);
    vec3 V = normalize(-position);
    vec3 color = ambient + emission;
    for (int i = 0; i < num_lights; ++i) {
        vec4 lp = light_position[i];
        vec3 L;
        float attenuation = 1.0;
        if (lp.w == 0.0) {
            L = normalize(lp.xyz);
        } else {
            vec3 to_light = lp.xyz - position;
            float d = length(to_light);
            L = to_light / d;
            vec3 k = light_attenuation[i];
            attenuation = 1.0 / (k.x + k.y * d + k.z * d * d);
        }
        vec3 H = normalize(L + V);
        float n_dot_l = max(dot(N, L), 0.0);
        float n_dot_h = max(dot(N, H), 0.0);
        // pow(0, 0) is undefined in GLSL; OpenGL's fixed pipeline treats it as 1.
        float spec = (shininess == 0.0) ? 1.0 : pow(n_dot_h, shininess);
        color += attenuation * light_color[i] * (diffuse * n_dot_l + specular * spec);
    }
    return color;
}
