#version 330 core
// The colour of the normal lines (normals.geom).
uniform vec3 normal_color;

out vec4 frag_color;

void main() {
    frag_color = vec4(normal_color, 1.0);
}
