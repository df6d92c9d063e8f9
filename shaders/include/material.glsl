// The material of the object being drawn (see renderer/material.py), and how it is
// lit: shading_mode says where the lighting equation runs, illumination which
// specular formula it uses.
#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2
#define ILLUMINATION_PHONG 0
#define ILLUMINATION_BLINN_PHONG 1
#define ILLUMINATION_TORRANCE_SPARROW 2

uniform vec3 material_ambient;
uniform vec3 material_diffuse;
uniform vec3 material_specular;
uniform vec3 material_emission;
uniform float material_shininess;
uniform float material_roughness;
uniform int shading_mode;
uniform int illumination;
uniform bool use_vertex_color;   // per-vertex colours replace the diffuse colour

// The material's texture (GL_MODULATE with a separate specular colour: it multiplies
// ambient + emission + diffuse; specular is added on top).
uniform bool has_texture;
uniform sampler2D material_texture;
uniform vec2 uv_scale;
uniform bool texture_mirrored;   // GL_MIRRORED_REPEAT, done here on a clamped texture
