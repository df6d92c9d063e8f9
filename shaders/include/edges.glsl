#ifndef EDGES_GLSL
#define EDGES_GLSL
// The triangle's edges drawn over a surface's colour (HAS_EDGES), for every
// fragment shader of a lit surface (mesh.frag through surface_in.glsl, pbr.frag):
// the geometry stage (surface.geom, pbr.geom) hands on the triangle's corners in
// window coordinates, flat, and with_edges(colour) measures the fragment's distance
// to the three edges in pixels.
#ifndef HAS_EDGES
#define HAS_EDGES 0
#endif

#if HAS_EDGES
flat in vec2 g_corner0;  // the triangle's corners in window coordinates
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
#endif  // EDGES_GLSL
