#version 330 core
// Eye-space depth (distance along the view direction, -z_eye) as a float, exactly,
// rather than through the fixed-point depth buffer.

in vec3 v_position;
in vec3 v_normal;
in vec2 v_texcoord;
in vec4 v_color;

out float frag_depth;

void main() {
    frag_depth = -v_position.z;
}
