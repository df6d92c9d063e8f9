#version 410 core
// The tessellation levels of a bicubic Bezier patch (16 control points, row by row:
// index % 4 along u, index / 4 along v). tess_level > 0: that level on every edge
// and inside. tess_level == 0 ("auto"): each edge is split so that a segment spans
// about tess_pixels pixels, measured along the edge's control polygon in window
// coordinates, between 1 and tess_max_level. Neighbouring patches share an edge's
// four control points, and the length is summed in an order that does not depend on
// the direction the edge is walked ((first + last segment) + middle one), so both
// patches give the edge the same level: no cracks.
layout(vertices = 16) out;

in vec3 vs_position[];
out vec3 tc_position[];

uniform mat4 model_view;
uniform mat4 projection;
uniform vec2 viewport_size;
uniform float tess_level;
uniform float tess_max_level;
uniform float tess_pixels;

vec2 window(int k) {
    vec4 clip = projection * (model_view * vec4(vs_position[k], 1.0));
    return clip.xy / max(abs(clip.w), 1e-6) * 0.5 * viewport_size;
}

float edge_level(int a, int b, int c, int d) {
    vec2 pa = window(a), pb = window(b), pc = window(c), pd = window(d);
    float pixels = (distance(pa, pb) + distance(pc, pd)) + distance(pb, pc);
    return clamp(ceil(pixels / tess_pixels), 1.0, tess_max_level);
}

void main() {
    tc_position[gl_InvocationID] = vs_position[gl_InvocationID];
    if (gl_InvocationID == 0) {
        vec4 outer;
        if (tess_level > 0.0) {
            outer = vec4(tess_level);
        } else {
            // GL's quad domain: outer 0 is the edge u = 0, 1 is v = 0, 2 is u = 1, 3 is v = 1.
            outer = vec4(edge_level(0, 4, 8, 12), edge_level(0, 1, 2, 3), edge_level(3, 7, 11, 15),
                         edge_level(12, 13, 14, 15));
        }
        gl_TessLevelOuter[0] = outer.x;
        gl_TessLevelOuter[1] = outer.y;
        gl_TessLevelOuter[2] = outer.z;
        gl_TessLevelOuter[3] = outer.w;
        gl_TessLevelInner[0] = max(outer.y, outer.w);  // along u
        gl_TessLevelInner[1] = max(outer.x, outer.z);  // along v
    }
}
