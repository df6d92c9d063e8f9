#version 330 core
// Geometry for the exact outputs (depth, distance, normals, instance ids): eye-space
// position and normal, interpolated perspective-correctly, single-sampled.
// INSTANCED takes the matrices and the id per instance from locations 4-11.
#define COVERAGE_VERTEX_STAGE
#include "coverage.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

uniform mat4 projection;
#if INSTANCED
layout(location = 4) in mat4 instance_model_view;
layout(location = 8) in mat3 instance_normal_matrix;
layout(location = 11) in int instance_object_id;
#define model_view instance_model_view
#define normal_matrix instance_normal_matrix
#define object_id instance_object_id
#else
uniform mat4 model_view;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3
uniform int object_id;
#endif

out vec3 v_position;   // eye space
out vec3 v_normal;     // eye space, not normalized
flat out int v_object_id;

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
    v_object_id = object_id;
    pass_coverage();
    gl_Position = projection * eye;
}
