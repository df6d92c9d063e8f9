// What the ray tracer (raytrace.comp) and the path tracer (pathtrace.comp) share
// besides the scene's primitives (intersect.glsl): the camera's rays and the course
// materials' textures. Include after intersect.glsl.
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
    int slot = int(materials[m + 5].z);
    vec2 st;
    if (slot < 0 || !vertex_texcoord(h.primitive, h.uv, st)) return vec3(1.0);
    st *= materials[m + 5].xy;
    if (materials[m + 5].w > 0.5) st = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    vec3 texel = vec3(1.0);
    for (int s = 0; s < MAX_TRACED_TEXTURES; ++s) {
        if (s == slot) texel = textureLod(material_textures[s], st, 0.0).rgb;
    }
    return texel;
}
#endif  // TRACE_GLSL
