// Rays against the scene's primitives through a bounding volume hierarchy built on
// the CPU (renderer/scene/bvh.py; buffers from renderer/render/raytrace/buffers.py).
//
// A primitive is four vec4s in world space, in leaf order:
//   triangle: v0, e1 = v1 - v0, e2 = v2 - v0, (kind 0, material, vertex data bits, alpha mode)
//   ellipsoid: the rows of the linear map A from world space to its unit sphere
//              with the world-space centre in w (x_unit = A (x - centre)),
//              (kind 1, material, 0, alpha mode)
// (the alpha mode is the material's, ALPHA_*, kept here so that the traversal
// reads the material only for the hits it must test).
// Normals: three vec4s per primitive, a triangle's world-space vertex normals.
// Colours: three vec4s per primitive, a triangle's vertex colours (RGBA) where
// meta.z has bit 1 (they replace a course material's diffuse colour and multiply a
// glTF material's base colour, as in the rasterizer). Texture coordinates: three
// vec4s per primitive, set 0 where meta.z has bit 2 and set 1 where it has bit 4:
// (uv0, uv1), (uv2, set 1's uv0), (set 1's uv1, uv2).
// Materials: MATERIAL_ROWS vec4s each (renderer/render/raytrace/buffers.py,
// material_block): ambient + shininess, diffuse (or base colour) + roughness,
// specular + illumination model, emission + metallic, (kind, alpha mode, alpha
// cutoff, base colour alpha), (uv scale, texture slot or -1, mirrored repeat; a glTF
// material: normal scale, occlusion strength), then a glTF material's maps, one vec4
// each (trace.glsl's PBR_MAP_*): (slot or -1, texture-coordinate set, mirrored s, t).
// Nodes: two vec4s, (lo.xyz, first child or first primitive), (hi.xyz, count);
// count 0 marks an inner node, whose children are nodes `first` and `first + 1`.
// A hit needs t > 0; normals are turned to face the ray's origin. Coverage (glTF's
// alpha modes, as pbr.frag and coverage.glsl have them): alpha is the base colour's
// alpha times the vertex colour's and the base colour map's (trace.glsl); a MASK primitive where alpha is below the cutoff,
// and a BLEND one where it shows less than half a level, is not there for any ray;
// a shadow ray passes through the rest of a BLEND primitive, keeping 1 - alpha of the
// light (transmittance()).

#define INFINITY 1.0e30
#define STACK_SIZE 32

// What the scene has (renderer/gl/compute.py, trace_features): the code of what it
// lacks is left out, since a CPU GL runs every branch any of its SIMD lanes takes.
// Each is on unless the program says otherwise.
#ifndef TRACE_TRIANGLES
#define TRACE_TRIANGLES 1
#endif
#ifndef TRACE_ELLIPSOIDS
#define TRACE_ELLIPSOIDS 1
#endif
#ifndef TRACE_ALPHA  // a primitive whose material is not opaque
#define TRACE_ALPHA 1
#endif
#ifndef TRACE_COLORS  // vertex colours
#define TRACE_COLORS 1
#endif
#ifndef TRACE_TEXTURES  // material texture slots bound (trace.glsl)
#define TRACE_TEXTURES MAX_TRACED_TEXTURES
#endif
#ifndef TRACE_COURSE  // materials of each kind
#define TRACE_COURSE 1
#endif
#ifndef TRACE_UNLIT
#define TRACE_UNLIT 1
#endif
#ifndef TRACE_PBR
#define TRACE_PBR 1
#endif
#ifndef TRACE_MODEL  // the course materials' one illumination model, or -1
#define TRACE_MODEL -1
#endif

struct Primitive {
    vec4 a;
    vec4 b;
    vec4 c;
    ivec4 meta;
};

layout(std430, binding = 0) readonly buffer Primitives { Primitive primitives[]; };
layout(std430, binding = 1) readonly buffer Normals { vec4 vertex_normals[]; };
layout(std430, binding = 2) readonly buffer Nodes { vec4 nodes[]; };
layout(std430, binding = 5) readonly buffer Colors { vec4 vertex_colors[]; };
layout(std430, binding = 3) readonly buffer Materials { vec4 materials[]; };
layout(std430, binding = 6) readonly buffer TexCoords { vec4 vertex_texcoords[]; };

#define MATERIAL_ROWS 11
#define MATERIAL_COURSE 0
#define MATERIAL_UNLIT 1
#define MATERIAL_PBR 2
#ifndef ALPHA_OPAQUE  // pbr.glsl's
#define ALPHA_OPAQUE 0
#define ALPHA_MASK 1
#define ALPHA_BLEND 2
#endif

// The vertex colour of primitive k at barycentrics uv (of v1 and v2), where it has them.
bool vertex_color(int k, vec2 uv, out vec4 color) {
#if !TRACE_COLORS
    color = vec4(1.0);
    return false;
#endif
    if ((primitives[k].meta.z & 1) == 0) {
        color = vec4(1.0);
        return false;
    }
    color = (1.0 - uv.x - uv.y) * vertex_colors[3 * k] + uv.x * vertex_colors[3 * k + 1]
          + uv.y * vertex_colors[3 * k + 2];
    return true;
}

struct Hit {
    float t;
    int primitive;
    int material;
    vec3 normal;
    vec2 uv;  // a triangle's barycentrics of v1 and v2
};

// The base colour map's alpha at a hit of primitive k (1 without one): trace.glsl.
float base_map_alpha(int k, vec2 uv);

// The alpha of primitive k at barycentrics uv: its material's base colour alpha times
// the vertex colour's and the base colour map's.
float alpha_at(int k, vec2 uv) {
    float a = materials[MATERIAL_ROWS * primitives[k].meta.y + 4].w;
    vec4 c;
    if (vertex_color(k, uv, c)) a *= c.a;
    return a * base_map_alpha(k, uv);
}

// Texture-coordinate set `set` (0 or 1) of primitive k at its three vertices, where it has it.
bool vertex_texcoords_of(int k, int set, out vec2 t0, out vec2 t1, out vec2 t2) {
    vec4 a = vertex_texcoords[3 * k], b = vertex_texcoords[3 * k + 1], c = vertex_texcoords[3 * k + 2];
    if (set == 1) {
        t0 = b.zw; t1 = c.xy; t2 = c.zw;
        return (primitives[k].meta.z & 4) != 0;
    }
    t0 = a.xy; t1 = a.zw; t2 = b.xy;
    return (primitives[k].meta.z & 2) != 0;
}

// Texture-coordinate set `set` of primitive k at barycentrics uv, where it has it.
bool vertex_texcoord_set(int k, int set, vec2 uv, out vec2 st) {
    vec2 t0, t1, t2;
    bool has = vertex_texcoords_of(k, set, t0, t1, t2);
    st = has ? (1.0 - uv.x - uv.y) * t0 + uv.x * t1 + uv.y * t2 : vec2(0.0);
    return has;
}

// The texture coordinates (set 0) of primitive k at barycentrics uv, where it has them.
bool vertex_texcoord(int k, vec2 uv, out vec2 st) {
    return vertex_texcoord_set(k, 0, uv, st);
}

// Whether a hit on primitive k at uv is there at all (its coverage), and its alpha.
bool covers(int k, vec2 uv, out float alpha) {
    alpha = 1.0;
#if !TRACE_ALPHA
    return true;
#endif
    int mode = primitives[k].meta.w;
    if (mode == ALPHA_OPAQUE) return true;
    alpha = alpha_at(k, uv);
    if (mode == ALPHA_MASK) {
        bool kept = alpha >= materials[MATERIAL_ROWS * primitives[k].meta.y + 4].z;
        alpha = 1.0;  // what is kept is opaque
        return kept;
    }
    return alpha >= 0.5 / 255.0;
}

// Moller-Trumbore; t, or INFINITY for a miss. uv: barycentrics of v1 and v2.
float hit_triangle(Primitive p, vec3 o, vec3 d, out vec2 uv) {
    vec3 pv = cross(d, p.c.xyz);
    float det = dot(pv, p.b.xyz);
    uv = vec2(0.0);
    if (abs(det) < 1e-20) return INFINITY;
    float inv = 1.0 / det;
    vec3 tv = o - p.a.xyz;
    float u = dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0) return INFINITY;
    vec3 qv = cross(tv, p.b.xyz);
    float v = dot(d, qv) * inv;
    if (v < 0.0 || u + v > 1.0) return INFINITY;
    float t = dot(p.c.xyz, qv) * inv;
    uv = vec2(u, v);
    return t > 0.0 ? t : INFINITY;
}

// The ellipsoid |A (x - centre)| = 1: the nearer root if it is ahead, else the
// farther. Centre-relative and with the discriminant as qa - |e x q|^2 (Lagrange's
// identity), so that float32 keeps the hit point on the surface to about 1e-6 of
// the distance (the textbook b^2 - 4ac loses that to cancellation, and a hit point
// left inside its sphere shadows itself).
vec3 to_unit_sphere(Primitive p, vec3 v) {
    return vec3(dot(p.a.xyz, v), dot(p.b.xyz, v), dot(p.c.xyz, v));
}

float hit_ellipsoid(Primitive p, vec3 o, vec3 d) {
    vec3 q = to_unit_sphere(p, o - vec3(p.a.w, p.b.w, p.c.w));
    vec3 e = to_unit_sphere(p, d);
    float qa = dot(e, e);
    float half_b = dot(q, e);
    vec3 cr = cross(e, q);
    float disc = qa - dot(cr, cr);
    if (disc < 0.0) return INFINITY;
    float h = -half_b - (half_b < 0.0 ? -1.0 : 1.0) * sqrt(disc);  // no cancellation
    float c = dot(q, q) - 1.0;
    float t0 = h / qa;
    float t1 = h != 0.0 ? c / h : t0;
    float near = min(t0, t1);
    float far = max(t0, t1);
    float t = near > 0.0 ? near : far;
    return t > 0.0 ? t : INFINITY;
}

float hit_primitive(int i, vec3 o, vec3 d, out vec2 uv) {
    Primitive p = primitives[i];
#if !TRACE_ELLIPSOIDS
    return hit_triangle(p, o, d, uv);
#endif
#if TRACE_TRIANGLES
    if (p.meta.x == 0) return hit_triangle(p, o, d, uv);
#endif
    uv = vec2(0.0);
    return hit_ellipsoid(p, o, d);
}

// Entry distance of the ray into a node's box, or INFINITY if it misses it
// before t_max.
float enter_box(int node, vec3 o, vec3 inv_d, float t_max) {
    vec3 t0 = (nodes[2 * node].xyz - o) * inv_d;
    vec3 t1 = (nodes[2 * node + 1].xyz - o) * inv_d;
    vec3 near = min(t0, t1);
    vec3 far = max(t0, t1);
    float enter = max(max(near.x, near.y), max(near.z, 0.0));
    float leave = min(min(far.x, far.y), min(far.z, t_max));
    return enter <= leave ? enter : INFINITY;
}

vec3 safe_inverse(vec3 d) {
    vec3 s = vec3(d.x < 0.0 ? -1e-30 : 1e-30, d.y < 0.0 ? -1e-30 : 1e-30, d.z < 0.0 ? -1e-30 : 1e-30);
    return 1.0 / mix(d, s, lessThan(abs(d), vec3(1e-30)));
}

// The nearest primitive hit before t_max (or, with any_hit, the first opaque one
// found, the blended ones before t_max multiplying `transmission` by 1 - alpha):
// its index, or -1. Hits that do not cover (covers()) are passed over. The nearer child is visited first; the farther waits on the
// stack with its entry distance, and is skipped when a hit nearer than that has
// been found by the time it comes off. Inner nodes and leaves are handled in
// loops of their own ("while-while"), so that on a SIMD machine (a CPU GL runs 8
// invocations in lock step) the lanes descending and the lanes testing primitives
// do not take turns every step.
int traverse(vec3 o, vec3 d, float t_max, bool any_hit, out float t_hit, out vec2 uv_hit,
             inout float transmission) {
    vec3 inv_d = safe_inverse(d);
    int stack_node[STACK_SIZE];
    float stack_t[STACK_SIZE];
    int sp = 0;
    int found = -1;
    t_hit = t_max;
    uv_hit = vec2(0.0);
    if (enter_box(0, o, inv_d, t_max) == INFINITY) return -1;
    int node = 0;
    while (node >= 0) {
        int count = floatBitsToInt(nodes[2 * node + 1].w);
        while (count == 0) {  // an inner node: on to the nearer child that the ray enters
            int first = floatBitsToInt(nodes[2 * node].w);
            float ta = enter_box(first, o, inv_d, t_hit);
            float tb = enter_box(first + 1, o, inv_d, t_hit);
            if (ta != INFINITY || tb != INFINITY) {
                bool a_first = ta <= tb;
                if (max(ta, tb) != INFINITY && sp < STACK_SIZE) {
                    stack_node[sp] = a_first ? first + 1 : first;
                    stack_t[sp] = max(ta, tb);
                    ++sp;
                }
                node = a_first ? first : first + 1;
            } else {
                node = -1;
                while (sp > 0) {
                    --sp;
                    if (stack_t[sp] < t_hit) {
                        node = stack_node[sp];
                        break;
                    }
                }
                if (node < 0) break;
            }
            count = floatBitsToInt(nodes[2 * node + 1].w);
        }
        if (node < 0) break;
        int first = floatBitsToInt(nodes[2 * node].w);  // a leaf: its primitives
        for (int k = first; k < first + count; ++k) {
            vec2 uv;
            float t = hit_primitive(k, o, d, uv);
            if (t < t_hit) {
                float alpha;
                if (!covers(k, uv, alpha)) continue;
                if (any_hit && alpha < 1.0) {  // a blended surface: some of the light gets through
                    transmission *= 1.0 - alpha;
                    continue;
                }
                t_hit = t;
                uv_hit = uv;
                found = k;
                if (any_hit) return found;
            }
        }
        node = -1;  // the next waiting node that can still hold something nearer than t_hit
        while (sp > 0) {
            --sp;
            if (stack_t[sp] < t_hit) {
                node = stack_node[sp];
                break;
            }
        }
    }
    return found;
}

bool nearest_hit(vec3 o, vec3 d, out Hit h) {
    float t;
    vec2 uv;
    float unused = 1.0;
    int k = traverse(o, d, INFINITY, false, t, uv, unused);
    h.t = t;
    h.primitive = k;
    h.uv = uv;
    h.material = 0;
    h.normal = vec3(0.0, 0.0, 1.0);
    if (k < 0) return false;
    Primitive p = primitives[k];
    h.material = p.meta.y;
    vec3 geometric;
#if !TRACE_ELLIPSOIDS
    if (true) {
#elif !TRACE_TRIANGLES
    if (false) {
#else
    if (p.meta.x == 0) {
#endif
        geometric = cross(p.b.xyz, p.c.xyz);
        h.normal = (1.0 - uv.x - uv.y) * vertex_normals[3 * k].xyz + uv.x * vertex_normals[3 * k + 1].xyz
                 + uv.y * vertex_normals[3 * k + 2].xyz;
    } else {
        vec3 q = to_unit_sphere(p, o + t * d - vec3(p.a.w, p.b.w, p.c.w));
        geometric = q.x * p.a.xyz + q.y * p.b.xyz + q.z * p.c.xyz;  // A^T q: the normal transforms by M^-T
        h.normal = geometric;
    }
    h.normal = normalize(h.normal);
    if (dot(geometric, d) > 0.0) h.normal = -h.normal;
    return true;
}

// How much light gets from o along d as far as t_max: 0 where an opaque surface
// is in the way, else the product of 1 - alpha of the blended ones.
float transmittance(vec3 o, vec3 d, float t_max) {
    float t;
    vec2 uv;
    float transmission = 1.0;
    if (traverse(o, d, t_max, true, t, uv, transmission) >= 0) return 0.0;
    return transmission;
}

// The alpha a hit blends with (1 unless its material is BLEND).
float blend_alpha(Hit h) {
#if !TRACE_ALPHA
    return 1.0;
#endif
    if (primitives[h.primitive].meta.w != ALPHA_BLEND) return 1.0;
    return alpha_at(h.primitive, h.uv);
}
