#version 330 core
// Transforms a vertex to clip space and hands the surface on (include/surface_out.glsl:
// eye-space position and normal for Phong shading, the lighting equation evaluated
// here for flat and Gouraud shading).
// Attribute locations are fixed so one vertex array object serves every program.
#include "surface_out.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_texcoord;
layout(location = 3) in vec4 in_color;

uniform mat4 model_view;
uniform mat4 projection;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
#if HAS_VERTEX_COLOR
    vec3 diffuse = in_color.rgb;
#else
    vec3 diffuse = material_diffuse;
#endif
    emit_surface(eye.xyz / eye.w, normal_matrix * in_normal, in_texcoord, diffuse);
    gl_Position = projection * eye;
}
