#version 410 core
// A point of a bicubic Bezier patch at the tessellator's (u, v): the position, the
// normal dP/du x dP/dv from the patch derivatives, and texture coordinates (u, v).
// Where a derivative vanishes or the two are parallel (a patch edge collapsed to a
// point, as at the teapot's lid and bottom poles) the normal is taken a little
// inside the patch, which is its limit there up to O(h). DEPTH_ONLY: eye-space depth
// alone, for render_depth; OBJECT_ID: the object's id handed on too (gbuffer.frag).
layout(quads, equal_spacing, ccw) in;

#ifndef DEPTH_ONLY
#define DEPTH_ONLY 0
#endif
#ifndef OBJECT_ID
#define OBJECT_ID 0
#endif
#if DEPTH_ONLY
out float v_depth;
#else
#include "surface_out.glsl"
uniform mat3 normal_matrix;
#endif
#if OBJECT_ID
uniform int object_id;
flat out int v_object_id;
#endif

in vec3 tc_position[];

uniform mat4 model_view;
uniform mat4 projection;

void bernstein(float t, out vec4 b, out vec4 db) {
    float s = 1.0 - t;
    b = vec4(s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t);
    db = vec4(-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t);
}

void evaluate(float u, float v, out vec3 p, out vec3 du, out vec3 dv) {
    vec4 bu, dbu, bv, dbv;
    bernstein(u, bu, dbu);
    bernstein(v, bv, dbv);
    p = vec3(0.0);
    du = vec3(0.0);
    dv = vec3(0.0);
    for (int i = 0; i < 4; ++i) {
        vec3 row = vec3(0.0), drow = vec3(0.0);
        for (int j = 0; j < 4; ++j) {
            vec3 c = tc_position[4 * i + j];
            row += bu[j] * c;
            drow += dbu[j] * c;
        }
        p += bv[i] * row;
        du += bv[i] * drow;
        dv += dbv[i] * row;
    }
}

void main() {
    float u = gl_TessCoord.x, v = gl_TessCoord.y;
    vec3 p, du, dv;
    evaluate(u, v, p, du, dv);
    vec4 eye = model_view * vec4(p, 1.0);
#if DEPTH_ONLY
    v_depth = -eye.z / eye.w;
#else
    vec3 n = cross(du, dv);
    if (length(n) <= 1e-4 * length(du) * length(dv) || min(length(du), length(dv)) <= 1e-5 * max(length(du), length(dv))) {
        const float h = 1e-3;
        vec3 q, du2, dv2;
        evaluate(u < 0.5 ? u + h : u - h, v < 0.5 ? v + h : v - h, q, du2, dv2);
        n = cross(du2, dv2);
    }
    emit_surface(eye.xyz / eye.w, normal_matrix * n, vec2(u, v), material_diffuse);
#endif
#if OBJECT_ID
    v_object_id = object_id;
#endif
    gl_Position = projection * eye;
}
