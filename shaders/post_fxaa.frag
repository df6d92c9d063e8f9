#version 330 core
// FXAA (after Timothy Lottes' FXAA 3.11, the "console" variant): where the local
// luma contrast is high, blend along the edge direction estimated from the luma
// gradient; flat regions are left exactly as they are.
#include "post.glsl"
const float EDGE_THRESHOLD = 0.125;      // relative contrast below which nothing is done
const float EDGE_THRESHOLD_MIN = 0.0312; // absolute contrast below which nothing is done
const float SPAN_MAX = 8.0;
const float REDUCE_MUL = 1.0 / 8.0;
const float REDUCE_MIN = 1.0 / 128.0;

void main() {
    vec2 texel = 1.0 / resolution;
    vec2 p = gl_FragCoord.xy * texel;
    vec3 rgb_m = image_at(ivec2(0)).rgb;
    float nw = luma(image_at(ivec2(-1, 1)).rgb), ne = luma(image_at(ivec2(1, 1)).rgb);
    float sw = luma(image_at(ivec2(-1, -1)).rgb), se = luma(image_at(ivec2(1, -1)).rgb);
    float m = luma(rgb_m);
    float lo = min(m, min(min(nw, ne), min(sw, se)));
    float hi = max(m, max(max(nw, ne), max(sw, se)));
    if (hi - lo < max(EDGE_THRESHOLD_MIN, hi * EDGE_THRESHOLD)) {
        frag_color = vec4(rgb_m, 1.0);
        return;
    }
    // Along the edge: perpendicular to the luma gradient (north is +y here).
    vec2 dir = vec2((nw + ne) - (sw + se), (nw + sw) - (ne + se));
    float reduce = max((nw + ne + sw + se) * 0.25 * REDUCE_MUL, REDUCE_MIN);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-SPAN_MAX), vec2(SPAN_MAX)) * texel;
    vec3 a = 0.5 * (texture(image, p + dir * (1.0 / 3.0 - 0.5)).rgb + texture(image, p + dir * (2.0 / 3.0 - 0.5)).rgb);
    vec3 b = a * 0.5 + 0.25 * (texture(image, p - dir * 0.5).rgb + texture(image, p + dir * 0.5).rgb);
    float lb = luma(b);
    frag_color = vec4((lb < lo || lb > hi) ? a : b, 1.0);
}
