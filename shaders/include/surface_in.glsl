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

#if HAS_EDGES
flat in vec2 g_corner0;  // the triangle's corners in window coordinates (surface.geom)
flat in vec2 g_corner1;
flat in vec2 g_corner2;
uniform vec3 edge_color;
uniform float edge_width;  // pixels

float line_distance(vec2 p, vec2 a, vec2 b) {
    vec2 d = b - a;
    float n = length(d);
    return n > 0.0 ? abs(d.x * (p.y - a.y) - d.y * (p.x - a.x)) / n : length(p - a);
}
#endif

// The colour with the triangle's edges drawn over it, antialiased: full edge colour
// within edge_width / 2 of an edge, fading out over the next pixel.
vec3 with_edges(vec3 color) {
#if HAS_EDGES
    vec2 p = gl_FragCoord.xy;
    float d = min(min(line_distance(p, g_corner0, g_corner1), line_distance(p, g_corner1, g_corner2)),
                  line_distance(p, g_corner2, g_corner0));
    float cover = clamp(0.5 * edge_width + 0.5 - d, 0.0, 1.0);
    return mix(color, edge_color, cover);
#else
    return color;
#endif
}
#endif  // SURFACE_IN_GLSL
