#version 330 core
// The colour of a fragment: per-pixel lighting for Phong shading, the interpolated
// (Gouraud) or held (flat) vertex colours otherwise; the texture modulates the
// primary (ambient + emission + diffuse) colour and the specular is added after.
#include "material.glsl"
#include "lighting.glsl"
#include "texturing.glsl"
#include "output.glsl"

in vec3 v_position;
in vec3 v_normal;
in vec2 v_texcoord;
in vec4 v_color;
in vec3 v_primary;
in vec3 v_secondary;
flat in vec3 v_primary_flat;
flat in vec3 v_secondary_flat;

out vec4 frag_color;

void main() {
    vec3 texel = material_texel(v_texcoord);
    vec3 primary, secondary;
    if (shading_mode == SHADING_PHONG) {
        vec3 diffuse = use_vertex_color ? v_color.rgb : material_diffuse;
        vec3 d, s;
        light_sums(v_position, v_normal, diffuse, material_specular, material_shininess, material_roughness,
                   illumination, d, s);
        primary = material_ambient + material_emission + d;
        secondary = s;
    } else if (shading_mode == SHADING_GOURAUD) {
        primary = v_primary;
        secondary = v_secondary;
    } else {
        primary = v_primary_flat;
        secondary = v_secondary_flat;
    }
    frag_color = vec4(encode_output(primary * texel + secondary), 1.0);
}
