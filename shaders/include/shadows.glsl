// Shadow maps (renderer/render/shadows.py): every light's depth maps are tiles of
// one depth texture, the atlas; a directional or spot light has one tile, a point
// light six (a cube whose faces look along the world axes +x, -x, +y, -y, +z, -z).
// shadow_visibility(i, ...) is the share of light i that reaches an eye-space
// point: 1 lit, 0 in shadow, between on a filtered edge. The point is first moved
// along its normal by a texel and a half of its map (normal offset), and the maps
// were drawn with a slope-scaled depth offset, so a lit surface does not shadow
// itself (acne); percentage-closer filtering averages four bilinear comparisons (a 3x3-texel
// footprint).
#ifndef HAS_SHADOWS
#define HAS_SHADOWS 0
#endif
#if HAS_SHADOWS
#define MAX_SHADOW_TILES 32
#define SHADOW_LIGHT_SLOTS 64  // the most lights of any program (MAX_LIGHTS is a program's own capacity)
layout(std140) uniform Shadows {
    mat4 shadow_matrix[MAX_SHADOW_TILES];  // eye space -> atlas texture coordinates and depth
    vec4 shadow_rect[MAX_SHADOW_TILES];    // the tile in the atlas: x0, y0, x1, y1
    vec4 shadow_texel[MAX_SHADOW_TILES];   // x: a texel in world units (at distance 1 if y = 1: perspective)
    ivec4 shadow_light[SHADOW_LIGHT_SLOTS]; // x: the light's first tile (-1: no shadow), y: its tile count
    mat4 shadow_eye_to_world;              // the inverse of the view (cube faces are world axes)
    vec4 shadow_atlas_texel;               // xy: one texel of the atlas in texture coordinates
};
uniform sampler2DShadow shadow_atlas;

float shadow_visibility(int i, vec3 position, vec3 N, vec3 to_light_position) {
    ivec4 s = shadow_light[i];
    if (s.x < 0) return 1.0;
    int tile = s.x;
    if (s.y == 6) {
        vec3 d = mat3(shadow_eye_to_world) * -to_light_position;  // from the light, in world axes
        vec3 a = abs(d);
        if (a.x >= a.y && a.x >= a.z) tile += d.x >= 0.0 ? 0 : 1;
        else if (a.y >= a.z) tile += d.y >= 0.0 ? 2 : 3;
        else tile += d.z >= 0.0 ? 4 : 5;
    }
    vec4 texel = shadow_texel[tile];
    float world_texel = texel.y > 0.5 ? texel.x * length(to_light_position) : texel.x;
    vec4 p = shadow_matrix[tile] * vec4(position + 1.5 * world_texel * N, 1.0);
    vec3 q = p.xyz / p.w;
    vec4 r = shadow_rect[tile];
    if (p.w <= 0.0 || q.z >= 1.0 || any(lessThan(q.xy, r.xy)) || any(greaterThan(q.xy, r.zw))) return 1.0;
    vec2 step = shadow_atlas_texel.xy;
    vec2 lo = r.xy + 1.5 * step;
    vec2 hi = r.zw - 1.5 * step;
    // four bilinear comparisons half a texel off the centre: a 3x3-texel footprint
    float lit = 0.0;
    for (int k = 0; k < 4; ++k) {
        vec2 offset = vec2(k & 1, k >> 1) - 0.5;
        lit += texture(shadow_atlas, vec3(clamp(q.xy + offset * step, lo, hi), q.z));
    }
    return 0.25 * lit;
}
#endif
