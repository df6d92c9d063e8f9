#version 330 core
// Transforms a vertex to clip space and hands eye-space position and normal to the
// fragment shader. Attribute locations are fixed so one vertex array object per mesh
// works with every program.

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_texcoord;
layout(location = 3) in vec4 in_color;

uniform mat4 model_view;
uniform mat4 projection;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3

out vec3 v_position;   // eye space
out vec3 v_normal;     // eye space, not normalized
out vec2 v_texcoord;
out vec4 v_color;

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
    v_texcoord = in_texcoord;
    v_color = in_color;
    gl_Position = projection * eye;
}
