#ifndef MATERIAL_GLSL
#define MATERIAL_GLSL
// The material of the object being drawn (see renderer/material.py). Where the
// lighting equation runs (SHADING) and which formula it uses (ILLUMINATION) are
// compiled in, like the other features of a program variant (HAS_TEXTURE,
// HAS_VERTEX_COLOR, HAS_SPOT, OUTPUT_SRGB): a program does only the work its
// materials need. renderer/render/variants.py names the variant (MeshVariant.defines()
// gives these symbols), renderer/render/passes.py chooses it per object.
#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2
#define ILLUMINATION_PHONG 0
#define ILLUMINATION_BLINN_PHONG 1
#define ILLUMINATION_TORRANCE_SPARROW 2
#define TEXTURE_NONE 0
#define TEXTURE_SAMPLED 1
#define TEXTURE_MIRRORED 2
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

// Packed in four vec4s, so that a material is one uniform write.
uniform vec4 material_data[4];
#define material_ambient (material_data[0].rgb)
#define material_shininess (material_data[0].a)
#define material_diffuse (material_data[1].rgb)   // replaced by per-vertex colours when HAS_VERTEX_COLOR
#define material_roughness (material_data[1].a)
#define material_specular (material_data[2].rgb)
#define material_emission (material_data[3].rgb)
#define uv_scale vec2(material_data[2].a, material_data[3].a)

#if HAS_TEXTURE
// The material's texture (GL_MODULATE with a separate specular colour: it multiplies
// ambient + emission + diffuse; specular is added on top).
uniform sampler2D material_texture;
#endif
#endif  // MATERIAL_GLSL
