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
#ifndef UNLIT
#define UNLIT 0
#endif

#ifndef INSTANCED
#define INSTANCED 0
#endif

// Packed in four vec4s, so that a material is one uniform write. Instanced draws
// (many objects sharing a mesh in one call) read each instance's from the
// InstanceMaterials block, at most MAX_INSTANCES of them (renderer/scene/mesh.py), by
// the instance's number in its call (an attribute, as a multi-draw call's commands
// restart gl_InstanceID): the fragment stage gets only that number from the vertex
// stage (one flat int costs llvmpipe less than a flat mat4 through every triangle).
#if INSTANCED
#ifndef MAX_INSTANCES
#error "MAX_INSTANCES is defined by the program's variant key (renderer/render/variants.py)"
#endif
struct InstanceMaterial { vec4 data[4]; };
layout(std140) uniform InstanceMaterials { InstanceMaterial instance_materials[MAX_INSTANCES]; };
#ifdef STAGE_VERTEX
layout(location = 12) in int instance_material;  // the instance's row (shaders/mesh.vert)
flat out int v_instance;
#define MATERIAL_DATA (instance_materials[instance_material].data)
#else
flat in int v_instance;
#define MATERIAL_DATA (instance_materials[v_instance].data)
#endif
#else
uniform vec4 material_data[4];
#define MATERIAL_DATA material_data
#endif
#define material_ambient (MATERIAL_DATA[0].rgb)
#define material_shininess (MATERIAL_DATA[0].a)
#define material_diffuse (MATERIAL_DATA[1].rgb)   // replaced by per-vertex colours when HAS_VERTEX_COLOR
#define material_roughness (MATERIAL_DATA[1].a)
#define material_specular (MATERIAL_DATA[2].rgb)
#define material_emission (MATERIAL_DATA[3].rgb)
#define uv_scale vec2(MATERIAL_DATA[2].a, MATERIAL_DATA[3].a)

#if HAS_TEXTURE
// The material's texture (GL_MODULATE with a separate specular colour: it multiplies
// ambient + emission + diffuse; specular is added on top).
uniform sampler2D material_texture;
#endif
#endif  // MATERIAL_GLSL
