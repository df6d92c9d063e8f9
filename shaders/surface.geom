#version 410 core
// Between the vertex (or tessellation) stages and mesh.frag, one triangle at a time:
// HAS_EDGES hands on the triangle's three corners in window coordinates, unchanged
// across it (flat), so that the fragment stage measures its distance in pixels to
// the three edges from gl_FragCoord and draws them over the surface
// (include/surface_in.glsl, with_edges), antialiased and of constant width in pixels.
// (Not heights interpolated without perspective: a triangle clipped at the side of
// the view gets new corners, and llvmpipe does not interpolate noperspective values
// at them linearly in window space.)
// FACE_NORMALS replaces the vertex normals by the triangle's geometric normal (turned
// to the side the vertex normals are on), so a smooth mesh is lit faceted.
// Everything else is passed on, under the names surface_in.glsl reads (g_...).
#include "material.glsl"
#ifndef HAS_TEXCOORDS
#define HAS_TEXCOORDS 0
#endif
#ifndef HAS_EDGES
#define HAS_EDGES 0
#endif
#ifndef FACE_NORMALS
#define FACE_NORMALS 0
#endif

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

#if SHADING == SHADING_PHONG
in vec3 v_position[];
in vec3 v_normal[];
out vec3 g_position;
out vec3 g_normal;
#if HAS_VERTEX_COLOR
in vec3 v_color[];
out vec3 g_color;
#endif
#elif SHADING == SHADING_GOURAUD
in vec3 v_primary[];
in vec3 v_secondary[];
out vec3 g_primary;
out vec3 g_secondary;
#else
flat in vec3 v_primary[];
flat in vec3 v_secondary[];
flat out vec3 g_primary;
flat out vec3 g_secondary;
#endif
#if HAS_TEXTURE || HAS_TEXCOORDS
in vec2 v_texcoord[];
out vec2 g_texcoord;
#endif
#if HAS_EDGES
uniform vec4 viewport;  // x, y, width, height
flat out vec2 g_corner0;
flat out vec2 g_corner1;
flat out vec2 g_corner2;
#endif

void main() {
#if HAS_EDGES
    vec2 w[3];
    for (int i = 0; i < 3; ++i) {
        vec2 ndc = gl_in[i].gl_Position.xy / gl_in[i].gl_Position.w;
        w[i] = viewport.xy + (ndc * 0.5 + 0.5) * viewport.zw;
    }
#endif
#if FACE_NORMALS && SHADING == SHADING_PHONG
    vec3 face = cross(v_position[1] - v_position[0], v_position[2] - v_position[0]);
    vec3 smooth_sum = v_normal[0] + v_normal[1] + v_normal[2];
    if (dot(face, smooth_sum) < 0.0) face = -face;
    if (dot(face, face) == 0.0) face = smooth_sum;
#endif
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
#if SHADING == SHADING_PHONG
        g_position = v_position[i];
#if FACE_NORMALS
        g_normal = face;
#else
        g_normal = v_normal[i];
#endif
#if HAS_VERTEX_COLOR
        g_color = v_color[i];
#endif
#else
        g_primary = v_primary[i];
        g_secondary = v_secondary[i];
#endif
#if HAS_TEXTURE || HAS_TEXCOORDS
        g_texcoord = v_texcoord[i];
#endif
#if HAS_EDGES
        g_corner0 = w[0];
        g_corner1 = w[1];
        g_corner2 = w[2];
#endif
        EmitVertex();
    }
    EndPrimitive();
}
