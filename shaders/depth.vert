#version 330 core
// Eye-space depth for render_depth: only the position matters.
layout(location = 0) in vec3 in_position;

uniform mat4 model_view;
uniform mat4 projection;

out float v_depth;

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_depth = -eye.z / eye.w;
    gl_Position = projection * eye;
}
