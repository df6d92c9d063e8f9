#version 410 core
// Between pbr.vert and pbr.frag when the edges option is on (HAS_EDGES), one
// triangle at a time: everything pbr.vert hands on is passed through under the
// g_ names pbr.frag then reads, with the triangle's corners in window
// coordinates (include/edges.glsl), as surface.geom does for the course's material.
#ifndef HAS_TEXCOORD1
#define HAS_TEXCOORD1 0
#endif

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_position[];
in vec3 v_normal[];
in vec2 v_texcoord[];
out vec3 g_position;
out vec3 g_normal;
out vec2 g_texcoord;
#if HAS_TEXCOORD1
in vec2 v_texcoord1[];
out vec2 g_texcoord1;
#endif
#if HAS_VERTEX_COLOR
in vec4 v_color[];
out vec4 g_color;
#endif
#if HAS_NORMAL_MAP && HAS_TANGENTS
in vec4 v_tangent[];
out vec4 g_tangent;
#endif
uniform vec4 viewport;  // x, y, width, height
flat out vec2 g_corner0;
flat out vec2 g_corner1;
flat out vec2 g_corner2;

void main() {
    vec2 w[3];
    for (int i = 0; i < 3; ++i) {
        vec2 ndc = gl_in[i].gl_Position.xy / gl_in[i].gl_Position.w;
        w[i] = viewport.xy + (ndc * 0.5 + 0.5) * viewport.zw;
    }
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        g_position = v_position[i];
        g_normal = v_normal[i];
        g_texcoord = v_texcoord[i];
#if HAS_TEXCOORD1
        g_texcoord1 = v_texcoord1[i];
#endif
#if HAS_VERTEX_COLOR
        g_color = v_color[i];
#endif
#if HAS_NORMAL_MAP && HAS_TANGENTS
        g_tangent = v_tangent[i];
#endif
        g_corner0 = w[0];
        g_corner1 = w[1];
        g_corner2 = w[2];
        EmitVertex();
    }
    EndPrimitive();
}
