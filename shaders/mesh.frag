#version 330 core
// Per-pixel Blinn-Phong (Phong shading): the course's HW2 fragment shader.
#include "material.glsl"
#include "blinn_phong.glsl"

in vec3 v_position;
in vec3 v_normal;
in vec2 v_texcoord;
in vec4 v_color;

out vec4 frag_color;

void main() {
    vec3 diffuse = use_vertex_color ? v_color.rgb : material_diffuse;
    vec3 color = blinn_phong(v_position, v_normal, material_ambient, diffuse, material_specular,
                             material_emission, material_shininess);
    frag_color = vec4(color, 1.0);
}
