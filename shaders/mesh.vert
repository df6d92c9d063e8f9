#version 330 core
// Transforms a vertex to clip space and hands the surface on (include/surface_out.glsl:
// eye-space position and normal for Phong shading; for flat and Gouraud shading the
// lighting equation evaluated here, per vertex, each colour clamped to [0, 1] as
// OpenGL's fixed pipeline does, flat shading holding the provoking (last) vertex's
// colour across the primitive; an unlit material's colour as it is).
// Attribute locations are fixed so one vertex array object serves every program;
// INSTANCED takes the matrices per instance from locations 4-10 and the row of the
// material in include/material.glsl's InstanceMaterials block from location 12 (the
// instance's number in its call: a pooled multi-draw call restarts gl_InstanceID at
// each of its commands, renderer/gl/mesh_pool.py).
#include "surface_out.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_texcoord;
layout(location = 3) in vec4 in_color;

uniform mat4 projection;
#if INSTANCED
layout(location = 4) in mat4 instance_model_view;
layout(location = 8) in mat3 instance_normal_matrix;
#define model_view instance_model_view
#define normal_matrix instance_normal_matrix
#else
uniform mat4 model_view;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3
#endif

void main() {
#if INSTANCED
    v_instance = instance_material;
#endif
    vec4 eye = model_view * vec4(in_position, 1.0);
#if HAS_VERTEX_COLOR
    vec3 diffuse = in_color.rgb;
#else
    vec3 diffuse = material_diffuse;
#endif
    emit_surface(eye.xyz / eye.w, normal_matrix * in_normal, in_texcoord, diffuse);
    gl_Position = projection * eye;
}
