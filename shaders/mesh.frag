#version 330 core
// The colour of a fragment: per-pixel lighting for Phong shading, the interpolated
// (Gouraud) or held (flat) vertex colours otherwise; the texture modulates the
// primary (ambient + emission + diffuse) colour and the specular is added after;
// the edges of an edges material are drawn over it (include/surface_in.glsl).
// An unlit material (UNLIT) is its vertex or diffuse colour, Gouraud-interpolated.
#include "material.glsl"
#include "lighting.glsl"
#include "texturing.glsl"
#include "output.glsl"
#include "points.glsl"
#include "surface_in.glsl"

out vec4 frag_color;

void main() {
    clip_point();
#if SHADING == SHADING_PHONG
#if HAS_VERTEX_COLOR
    vec3 diffuse = v_color;
#else
    vec3 diffuse = material_diffuse;
#endif
    vec3 d, s;
    light_sums(v_position, v_normal, diffuse, material_specular, material_shininess, material_roughness, d, s);
    vec3 primary = material_ambient + material_emission + d;
    vec3 secondary = s;
#else
    vec3 primary = v_primary;
    vec3 secondary = v_secondary;
#endif
#if HAS_TEXTURE
    primary *= material_texel(v_texcoord);
#endif
    frag_color = vec4(encode_output(with_edges(primary + secondary)), 1.0);
}
