// What the ray tracer (raytrace.comp) and the path tracer (pathtrace.comp) share
// besides the scene's primitives (intersect.glsl): the camera's rays and the course
// materials' textures and glTF materials' maps. Include after intersect.glsl.
#ifndef TRACE_GLSL
#define TRACE_GLSL

uniform ivec2 image_size;
uniform mat4 camera_to_world;    // the inverse of the view matrix
uniform vec4 lens;               // perspective: 1/P00, 1/P11, P02, P12; orthographic: 1/P00, 1/P11, P03, P13
uniform int orthographic;

// The ray through a point of the image (in pixels from its top left corner; the
// pixel's centre is + 0.5), from the eye (perspective) or the eye plane
// (orthographic): exactly the ray the rasterizer's projection samples there.
void camera_ray(vec2 pixel, out vec3 origin, out vec3 dir) {
    // pixel centre -> normalized device coordinates (y up), as the rasterizer samples it
    vec2 ndc = vec2(2.0 * pixel.x / float(image_size.x) - 1.0, 1.0 - 2.0 * pixel.y / float(image_size.y));
    vec3 o, d;
    if (orthographic == 1) {
        o = vec3((ndc - lens.zw) * lens.xy, 0.0);
        d = vec3(0.0, 0.0, -1.0);
    } else {
        o = vec3(0.0);
        d = vec3((ndc + lens.zw) * lens.xy, -1.0);
    }
    origin = (camera_to_world * vec4(o, 1.0)).xyz;
    dir = normalize(mat3(camera_to_world) * d);
}

// Course materials' textures: one sampler per slot (renderer/render/raytrace/buffers.py,
// material_block), each picked by a loop over the slots so that every sampler index
// is dynamically uniform, as GLSL 4.30 wants of sampler arrays.
#ifndef MAX_TRACED_TEXTURES
#error MAX_TRACED_TEXTURES is set by renderer/gl/compute.py
#endif
uniform sampler2D material_textures[MAX_TRACED_TEXTURES];

// The texel that modulates a course material at a hit (texturing.glsl's, at level 0
// with the texture's magnification filter; mirrored repeat folded here on a
// clamp-to-edge texture), or white where it has no texture or the mesh no
// texture coordinates.
vec3 course_texel(Hit h, int m) {
#if TRACE_TEXTURES == 0
    return vec3(1.0);
#endif
    int slot = int(materials[m + 5].z);
    vec2 st;
    if (slot < 0 || !vertex_texcoord(h.primitive, h.uv, st)) return vec3(1.0);
    st *= materials[m + 5].xy;
    if (materials[m + 5].w > 0.5) st = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    vec3 texel = vec3(1.0);
    for (int s = 0; s < TRACE_TEXTURES; ++s) {
        if (s == slot) texel = textureLod(material_textures[s], st, 0.0).rgb;
    }
    return texel;
}

// glTF materials' maps: rows MATERIAL_ROWS m + 6 + PBR_MAP_* (buffers.py, PBR_MAPS).
#define PBR_MAP_BASE_COLOR 0
#define PBR_MAP_METALLIC_ROUGHNESS 1
#define PBR_MAP_NORMAL 2
#define PBR_MAP_OCCLUSION 3
#define PBR_MAP_EMISSIVE 4

// Whether material record m (its first row) has map `map` and primitive k its
// texture-coordinate set; st the coordinates at uv (mirrored repeat folded per axis on
// a clamp-to-edge texture, as pbr.frag's sample_map does).
bool pbr_map_coords(int k, int m, int map, vec2 uv, out vec2 st) {
    vec4 info = materials[m + 6 + map];
    st = vec2(0.0);
    if (info.x < 0.0 || !vertex_texcoord_set(k, int(info.y), uv, st)) return false;
    vec2 folded = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    st = mix(st, folded, info.zw);
    return true;
}

// Map `map` of material record m at a hit of primitive k (level 0, the texture's
// magnification filter; sRGB textures decoded by their format), or `none`.
vec4 pbr_map(int k, int m, int map, vec2 uv, vec4 none) {
#if TRACE_TEXTURES == 0
    return none;
#endif
    vec2 st;
    if (!pbr_map_coords(k, m, map, uv, st)) return none;
    int slot = int(materials[m + 6 + map].x);
    vec4 texel = none;
    for (int s = 0; s < TRACE_TEXTURES; ++s) {
        if (s == slot) texel = textureLod(material_textures[s], st, 0.0);
    }
    return texel;
}

float base_map_alpha(int k, vec2 uv) {
#if TRACE_TEXTURES == 0 || !TRACE_PBR
    return 1.0;
#endif
    int m = MATERIAL_ROWS * primitives[k].meta.y;
    if (int(materials[m + 4].x) != MATERIAL_PBR) return 1.0;
    return pbr_map(k, m, PBR_MAP_BASE_COLOR, uv, vec4(1.0)).a;
}

// A glTF material's inputs at a hit (pbr.frag's, but for occlusion): the base colour
// (factor x vertex colour x map), metallic and roughness (factors x the blue and green
// of their map), emissive (factor x map), the occlusion (1 + strength (red - 1)) and the
// shading normal: N (the interpolated normal, on the side of the viewer) tilted by the
// normal map in the triangle's own tangent frame: T and B the gradients of u and v
// over the triangle (the rasterizer's cotangent frame, which its screen derivatives
// give where the mesh has no tangents), scaled together to the longer one's length 1.
struct PbrInputs {
    vec4 base;
    float metallic;
    float roughness;
    vec3 emissive;
    float occlusion;
    vec3 normal;
};

PbrInputs pbr_inputs(Hit h, int m, vec3 N) {
    PbrInputs p;
    int k = h.primitive;
    p.base = vec4(materials[m + 1].rgb, materials[m + 4].w);
    vec4 vc;
    if (vertex_color(k, h.uv, vc)) p.base *= vc;
    p.base *= pbr_map(k, m, PBR_MAP_BASE_COLOR, h.uv, vec4(1.0));
    vec4 mr = pbr_map(k, m, PBR_MAP_METALLIC_ROUGHNESS, h.uv, vec4(1.0));
    p.metallic = materials[m + 3].a * mr.b;
    p.roughness = materials[m + 1].a * mr.g;
    p.emissive = materials[m + 3].rgb * pbr_map(k, m, PBR_MAP_EMISSIVE, h.uv, vec4(1.0)).rgb;
    p.occlusion = 1.0 + materials[m + 5].y * (pbr_map(k, m, PBR_MAP_OCCLUSION, h.uv, vec4(1.0)).r - 1.0);
    p.normal = N;
    vec2 st;
    Primitive q = primitives[k];
    if (TRACE_TEXTURES > 0 && q.meta.x == 0 && pbr_map_coords(k, m, PBR_MAP_NORMAL, h.uv, st)) {
        vec2 t0, t1, t2;
        vertex_texcoords_of(k, int(materials[m + 6 + PBR_MAP_NORMAL].y), t0, t1, t2);
        vec3 e1 = q.b.xyz, e2 = q.c.xyz;
        vec2 d1 = t1 - t0, d2 = t2 - t0;
        float area = dot(N, cross(e1, e2));
        if (abs(area) > 0.0) {
            vec3 p2 = cross(e2, N), p1 = cross(N, e1);
            vec3 T = (p2 * d1.x + p1 * d2.x) / area;  // grad u on the plane through N
            vec3 B = (p2 * d1.y + p1 * d2.y) / area;  // grad v
            float scale = inversesqrt(max(max(dot(T, T), dot(B, B)), 1e-30));
            vec3 t = pbr_map(k, m, PBR_MAP_NORMAL, h.uv, vec4(0.5, 0.5, 1.0, 1.0)).xyz * 2.0 - 1.0;
            t.xy *= materials[m + 5].x;
            p.normal = normalize(mat3(T * scale, B * scale, N) * t);
        }
    }
    return p;
}
#endif  // TRACE_GLSL
