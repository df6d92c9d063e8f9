// The material of the object being drawn (see renderer/material.py). Where the
// lighting equation runs (SHADING) and which formula it uses (ILLUMINATION) are
// compiled in, like the other features of a program variant (HAS_TEXTURE,
// HAS_VERTEX_COLOR, HAS_SPOT, OUTPUT_SRGB): a program does only the work its
// materials need. renderer/gl/draw.py chooses the variant and sets these.
#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2
#define ILLUMINATION_PHONG 0
#define ILLUMINATION_BLINN_PHONG 1
#define ILLUMINATION_TORRANCE_SPARROW 2
#ifndef SHADING
#define SHADING SHADING_PHONG
#endif
#ifndef ILLUMINATION
#define ILLUMINATION ILLUMINATION_BLINN_PHONG
#endif
#ifndef HAS_TEXTURE
#define HAS_TEXTURE 0
#endif
#ifndef HAS_VERTEX_COLOR
#define HAS_VERTEX_COLOR 0
#endif

uniform vec3 material_ambient;
uniform vec3 material_diffuse;   // replaced by the per-vertex colour when HAS_VERTEX_COLOR
uniform vec3 material_specular;
uniform vec3 material_emission;
uniform float material_shininess;
uniform float material_roughness;

#if HAS_TEXTURE
// The material's texture (GL_MODULATE with a separate specular colour: it multiplies
// ambient + emission + diffuse; specular is added on top).
uniform sampler2D material_texture;
uniform vec2 uv_scale;
#endif
