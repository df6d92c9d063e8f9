#version 330 core
// Transforms a vertex to clip space and hands eye-space position and normal on.
// For flat and Gouraud shading it also evaluates the lighting equation here, per
// vertex, clamping each colour to [0, 1] as OpenGL's fixed pipeline does; flat
// shading then holds the provoking (last) vertex's colour across the primitive.
// Attribute locations are fixed so one vertex array object serves every program.
#include "material.glsl"
#include "lighting.glsl"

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
out vec3 v_primary;    // per-vertex lighting: ambient + emission + diffuse
out vec3 v_secondary;  // per-vertex lighting: specular
flat out vec3 v_primary_flat;
flat out vec3 v_secondary_flat;

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
    v_texcoord = in_texcoord;
    v_color = in_color;
    v_primary = vec3(0.0);
    v_secondary = vec3(0.0);
    if (shading_mode != SHADING_PHONG) {
        vec3 diffuse = use_vertex_color ? in_color.rgb : material_diffuse;
        vec3 d, s;
        light_sums(v_position, v_normal, diffuse, material_specular, material_shininess, material_roughness,
                   illumination, d, s);
        v_primary = clamp(material_ambient + material_emission + d, 0.0, 1.0);
        v_secondary = clamp(s, 0.0, 1.0);
    }
    v_primary_flat = v_primary;
    v_secondary_flat = v_secondary;
    gl_Position = projection * eye;
}
