#ifndef SURFACE_OUT_GLSL
#define SURFACE_OUT_GLSL
// What the last stage before rasterisation (or before a geometry stage) hands on for
// a lit surface: mesh.vert and bezier.tese include this, and so may a user's own
// vertex shader. For Phong shading: eye-space position and normal (and the vertex
// colour); for flat and Gouraud shading the lighting equation is evaluated here,
// per vertex, each colour clamped to [0, 1] as OpenGL's fixed pipeline does (flat
// shading holds the provoking, last, vertex's colour across the primitive; an unlit
// material, UNLIT, keeps its vertex or diffuse colour). Texture
// coordinates go on when the material has a texture (HAS_TEXTURE) or the program
// asks for them (HAS_TEXCOORDS: a user's shader on a mesh that has them).
#include "material.glsl"
#include "lighting.glsl"
#ifndef HAS_TEXCOORDS
#define HAS_TEXCOORDS 0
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
#if HAS_TEXTURE || HAS_TEXCOORDS
out vec2 v_texcoord;
#endif

// position and normal in eye space; diffuse: the material's or the vertex's colour
void emit_surface(vec3 position, vec3 normal, vec2 texcoord, vec3 diffuse) {
#if SHADING == SHADING_PHONG
    v_position = position;
    v_normal = normal;
#if HAS_VERTEX_COLOR
    v_color = diffuse;
#endif
#elif UNLIT
    v_primary = clamp(diffuse, 0.0, 1.0);
    v_secondary = vec3(0.0);
#else
    vec3 d, s;
    light_sums(position, normal, diffuse, material_specular, material_shininess, material_roughness, d, s);
    v_primary = clamp(material_ambient + material_emission + d, 0.0, 1.0);
    v_secondary = clamp(s, 0.0, 1.0);
#endif
#if HAS_TEXTURE || HAS_TEXCOORDS
    v_texcoord = texcoord;
#endif
}
#endif  // SURFACE_OUT_GLSL
