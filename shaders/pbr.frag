#version 330 core
// The glTF metallic-roughness material per fragment: base colour, metallic,
// roughness, normal map, occlusion, emissive and alpha as renderer/scene/
// pbr_material.py states them; lit by every light (brdf.glsl's light_incidence).
#include "pbr.glsl"
#include "shadows.glsl"
#include "output.glsl"
#include "edges.glsl"
#ifndef PBR_PATCHES
#define PBR_PATCHES 0
#endif
#if HAS_EDGES  // pbr.geom between the stages hands on the same values as g_...
#define v_position g_position
#define v_normal g_normal
#define v_texcoord g_texcoord
#define v_texcoord1 g_texcoord1
#define v_color g_color
#define v_tangent g_tangent
#endif

in vec3 v_position;
in vec3 v_normal;
in vec2 v_texcoord;
#if HAS_TEXCOORD1
in vec2 v_texcoord1;
#endif
#if HAS_VERTEX_COLOR
in vec4 v_color;
#endif
#if HAS_NORMAL_MAP && HAS_TANGENTS
in vec4 v_tangent;
#endif

out vec4 frag_color;

uniform sampler2D base_color_map;
uniform sampler2D metallic_roughness_map;
uniform sampler2D normal_map;
uniform sampler2D occlusion_map;
uniform sampler2D emissive_map;

// A map sampled at its own texture-coordinate set; axes with mirrored repeat are
// folded here on a clamp-to-edge texture (as texturing.glsl does for the course's
// textures), with the level of detail of the unfolded coordinates.
vec4 sample_map(sampler2D map, vec2 st, vec2 mirrored) {
    vec2 folded = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    return textureGrad(map, mix(st, folded, mirrored), dFdx(st), dFdy(st));
}

vec2 texcoord_set(float set) {
#if HAS_TEXCOORD1
    return set > 0.5 ? v_texcoord1 : v_texcoord;
#else
    return v_texcoord;
#endif
}

void main() {
    vec4 base = pbr_base_color;
#if HAS_VERTEX_COLOR
    base *= v_color;
#endif
#if HAS_BASE_COLOR_MAP
    base *= sample_map(base_color_map, texcoord_set(pbr_data[4].x), pbr_data[6].xy);
#endif
#if ALPHA_MODE == ALPHA_MASK
    if (base.a < pbr_alpha_cutoff) discard;
#endif
    float metallic = pbr_metallic;
    float roughness = pbr_roughness;
#if HAS_METALLIC_ROUGHNESS_MAP
    vec4 mr = sample_map(metallic_roughness_map, texcoord_set(pbr_data[4].y), pbr_data[6].zw);
    metallic *= mr.b;
    roughness *= mr.g;
#endif
    float alpha = max(roughness * roughness, 1e-3);  // GGX is a delta at alpha 0
    vec3 N = normalize(v_normal);
#if PBR_PATCHES
    // The side the interpolated normal shows the eye (against the screen-space
    // surface normal): llvmpipe corrupts its heap when a tessellated program that
    // reads gl_FrontFacing is first drawn as a wireframe.
    float side = dot(v_normal, cross(dFdx(v_position), dFdy(v_position))) < 0.0 ? -1.0 : 1.0;
#else
    float side = gl_FrontFacing ? 1.0 : -1.0;  // back faces are lit from their own side
#endif
    N *= side;
#if HAS_NORMAL_MAP
    vec2 uv = texcoord_set(pbr_data[4].z);
#if HAS_TANGENTS
    vec3 T = v_tangent.xyz * side;
    T = normalize(T - N * dot(N, T));
    vec3 B = cross(N, T) * v_tangent.w * side;
#else
    // A cotangent frame from the screen derivatives of position and texture coordinates.
    vec3 dp1 = dFdx(v_position), dp2 = dFdy(v_position);
    vec2 duv1 = dFdx(uv), duv2 = dFdy(uv);
    vec3 dp2perp = cross(dp2, N), dp1perp = cross(N, dp1);
    vec3 T = dp2perp * duv1.x + dp1perp * duv2.x;
    vec3 B = dp2perp * duv1.y + dp1perp * duv2.y;
    float scale = inversesqrt(max(max(dot(T, T), dot(B, B)), 1e-30));
    T *= scale;
    B *= scale;
#endif
    vec3 t = sample_map(normal_map, uv, pbr_data[7].xy).xyz * 2.0 - 1.0;
    t.xy *= pbr_normal_scale;
    N = normalize(mat3(T, B, N) * t);
#endif
    vec3 V = normalize(-v_position);
    vec3 color = vec3(0.0);
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, v_position, L, radiance)) continue;
#if HAS_SHADOWS
        radiance *= shadow_visibility(i, v_position, N, lights[i].position.w == 0.0 ? vec3(0.0)
                                                                             : lights[i].position.xyz - v_position);
#endif
        float n_dot_l = dot(N, L);
        if (n_dot_l <= 0.0) continue;
        color += radiance * pbr_brdf(N, V, L, base.rgb, metallic, alpha) * n_dot_l;
    }
    float occlusion = 1.0;
#if HAS_OCCLUSION_MAP
    occlusion += pbr_occlusion_strength
        * (sample_map(occlusion_map, texcoord_set(pbr_data[4].w), pbr_data[7].zw).r - 1.0);
#endif
    color += pbr_ambient * base.rgb * occlusion;
#if HAS_ENVIRONMENT
    color += occlusion * environment_light(N, V, base.rgb, metallic, roughness);
#endif
    vec3 emissive = pbr_emissive;
#if HAS_EMISSIVE_MAP
    emissive *= sample_map(emissive_map, texcoord_set(pbr_data[5].x), pbr_data[8].xy).rgb;
#endif
    color += emissive;
#if ALPHA_MODE == ALPHA_BLEND
    // Premultiplied: blended with (ONE, ONE_MINUS_SRC_ALPHA), so the alpha channel
    // accumulates coverage and a transparent background stays exact.
    frag_color = vec4(encode_output(with_edges(color)) * base.a, base.a);
#else
    frag_color = vec4(encode_output(with_edges(color)), 1.0);
#endif
}
