#ifndef SURFACE_IN_GLSL
#define SURFACE_IN_GLSL
// What a fragment shader of a lit surface receives (mesh.frag includes this, and so
// may a user's own fragment shader): v_position and v_normal (eye space, Phong
// shading; v_color with vertex colours), or v_primary and v_secondary (the lit
// colours of flat and Gouraud shading), and v_texcoord where there are texture
// coordinates. Where a geometry stage of ours sits in between (HAS_GEOMETRY: edges,
// face normals) the same names are read from its outputs (g_...), and
// with_edges(colour) draws the triangle's edges over the colour (HAS_EDGES).
#include "material.glsl"
#ifndef HAS_TEXCOORDS
#define HAS_TEXCOORDS 0
#endif
#ifndef HAS_GEOMETRY
#define HAS_GEOMETRY 0
#endif
#ifndef HAS_EDGES
#define HAS_EDGES 0
#endif
#if HAS_GEOMETRY
#define v_position g_position
#define v_normal g_normal
#define v_color g_color
#define v_primary g_primary
#define v_secondary g_secondary
#define v_texcoord g_texcoord
#endif

#if SHADING == SHADING_PHONG
in vec3 v_position;
in vec3 v_normal;
#if HAS_VERTEX_COLOR
in vec3 v_color;
#endif
#elif SHADING == SHADING_GOURAUD
in vec3 v_primary;
in vec3 v_secondary;
#else
flat in vec3 v_primary;
flat in vec3 v_secondary;
#endif
#if HAS_TEXTURE || HAS_TEXCOORDS
in vec2 v_texcoord;
#endif

#include "edges.glsl"
#endif  // SURFACE_IN_GLSL
