// The glTF 2.0 metallic-roughness material (renderer/scene/pbr_material.py), its
// textures and the BRDF of the specification's appendix B, lit by the course's
// lights in eye space. Which textures, vertex data and alpha mode a program has is
// compiled in (renderer/render/variants.py, PbrVariant.defines()).
#define ALPHA_OPAQUE 0
#define ALPHA_MASK 1
#define ALPHA_BLEND 2
#ifndef ALPHA_MODE
#define ALPHA_MODE ALPHA_OPAQUE
#endif
#ifndef HAS_BASE_COLOR_MAP
#define HAS_BASE_COLOR_MAP 0
#endif
#ifndef HAS_METALLIC_ROUGHNESS_MAP
#define HAS_METALLIC_ROUGHNESS_MAP 0
#endif
#ifndef HAS_NORMAL_MAP
#define HAS_NORMAL_MAP 0
#endif
#ifndef HAS_OCCLUSION_MAP
#define HAS_OCCLUSION_MAP 0
#endif
#ifndef HAS_EMISSIVE_MAP
#define HAS_EMISSIVE_MAP 0
#endif
#ifndef HAS_TANGENTS
#define HAS_TANGENTS 0
#endif
#ifndef HAS_TEXCOORD1
#define HAS_TEXCOORD1 0
#endif
#ifndef HAS_VERTEX_COLOR
#define HAS_VERTEX_COLOR 0
#endif
#ifndef HAS_ENVIRONMENT
#define HAS_ENVIRONMENT 0
#endif
#include "brdf.glsl"

// Packed in vec4s, one uniform write per material (renderer/gl/draw.py, _pbr_bytes):
//   0 base colour (linear RGBA)       1 emissive rgb, metallic
//   2 ambient rgb, roughness          3 normal scale, occlusion strength, alpha cutoff, -
//   4 texture-coordinate set of the base colour, metallic-roughness, normal, occlusion maps
//   5 that of the emissive map        6, 7, 8 per map and axis (s, t): 1 = mirrored repeat
uniform vec4 pbr_data[9];
#define pbr_base_color (pbr_data[0])
#define pbr_emissive (pbr_data[1].rgb)
#define pbr_metallic (pbr_data[1].a)
#define pbr_ambient (pbr_data[2].rgb)
#define pbr_roughness (pbr_data[2].a)
#define pbr_normal_scale (pbr_data[3].x)
#define pbr_occlusion_strength (pbr_data[3].y)
#define pbr_alpha_cutoff (pbr_data[3].z)

// pbr_brdf, glTF's BRDF for one light, is brdf.glsl's (shared with the ray tracer).

#if HAS_ENVIRONMENT
#include "environment.glsl"
// Image-based ambient: irradiance from nine spherical-harmonic coefficients, and the
// prefiltered chain (level k: roughness k / (levels - 1)) at the reflected direction,
// scaled by Karis' analytic fit of the split-sum BRDF.
uniform sampler2D environment_map;
uniform vec3 environment_sh[9];
uniform float environment_levels;
uniform mat3 eye_to_world;

vec3 environment_irradiance(vec3 n) {
    return environment_sh[0] * 0.282095
        + environment_sh[1] * 0.488603 * n.y + environment_sh[2] * 0.488603 * n.z + environment_sh[3] * 0.488603 * n.x
        + environment_sh[4] * 1.092548 * n.x * n.y + environment_sh[5] * 1.092548 * n.y * n.z
        + environment_sh[6] * 0.315392 * (3.0 * n.z * n.z - 1.0) + environment_sh[7] * 1.092548 * n.x * n.z
        + environment_sh[8] * 0.546274 * (n.x * n.x - n.y * n.y);
}

vec3 environment_light(vec3 N, vec3 V, vec3 base, float metallic, float roughness) {
    vec3 n = eye_to_world * N;
    vec3 r = eye_to_world * reflect(-V, N);
    float n_dot_v = max(dot(N, V), 1e-4);
    vec4 c = roughness * vec4(-1.0, -0.0275, -0.572, 0.022) + vec4(1.0, 0.0425, 1.04, -0.04);
    float a004 = min(c.x * c.x, exp2(-9.28 * n_dot_v)) * c.x + c.y;
    vec2 scale_bias = vec2(-1.04, 1.04) * a004 + c.zw;
    vec3 f0 = mix(vec3(0.04), base, metallic);
    vec3 specular = textureLod(environment_map, equirectangular(r), roughness * environment_levels).rgb
        * (f0 * scale_bias.x + scale_bias.y);
    vec3 diffuse = (1.0 - metallic) * base * max(environment_irradiance(n), vec3(0.0)) / PI;
    return environment_intensity * (diffuse + specular);
}
#endif
