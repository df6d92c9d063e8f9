#version 330 core
// Transforms a vertex to clip space. For Phong shading it hands eye-space position
// and normal on; for flat and Gouraud shading it evaluates the lighting equation
// here, per vertex, clamping each colour to [0, 1] as OpenGL's fixed pipeline does,
// and flat shading holds the provoking (last) vertex's colour across the primitive.
// Attribute locations are fixed so one vertex array object serves every program;
// INSTANCED takes the matrices (and the material) per instance from locations 4-14.
#include "material.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_texcoord;
layout(location = 3) in vec4 in_color;

uniform mat4 projection;
#if INSTANCED
layout(location = 4) in mat4 instance_model_view;
layout(location = 8) in mat3 instance_normal_matrix;
#define model_view instance_model_view
#define normal_matrix instance_normal_matrix
#else
uniform mat4 model_view;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3
#endif

#if SHADING == SHADING_PHONG
out vec3 v_position;   // eye space
out vec3 v_normal;     // eye space, not normalized
#if HAS_VERTEX_COLOR
out vec3 v_color;
#endif
#elif SHADING == SHADING_GOURAUD
out vec3 v_primary;    // ambient + emission + diffuse
out vec3 v_secondary;  // specular
#else
flat out vec3 v_primary;
flat out vec3 v_secondary;
#endif
#if HAS_TEXTURE
out vec2 v_texcoord;
#endif

void main() {
#if INSTANCED
    v_material = instance_material;
#endif
    vec4 eye = model_view * vec4(in_position, 1.0);
    vec3 position = eye.xyz / eye.w;
    vec3 normal = normal_matrix * in_normal;
#if HAS_VERTEX_COLOR
    vec3 diffuse = in_color.rgb;
#else
    vec3 diffuse = material_diffuse;
#endif
#if SHADING == SHADING_PHONG
    v_position = position;
    v_normal = normal;
#if HAS_VERTEX_COLOR
    v_color = diffuse;
#endif
#else
    vec3 d, s;
    light_sums(position, normal, diffuse, material_specular, material_shininess, material_roughness, d, s);
    v_primary = clamp(material_ambient + material_emission + d, 0.0, 1.0);
    v_secondary = clamp(s, 0.0, 1.0);
#endif
#if HAS_TEXTURE
    v_texcoord = in_texcoord;
#endif
    gl_Position = projection * eye;
}
