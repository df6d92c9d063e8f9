#version 330 core
// Geometry for the exact outputs (depth, distance, normals, instance ids): eye-space
// position and normal, interpolated perspective-correctly, single-sampled.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

uniform mat4 model_view;
uniform mat4 projection;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3

out vec3 v_position;   // eye space
out vec3 v_normal;     // eye space, not normalized

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
    gl_Position = projection * eye;
}
