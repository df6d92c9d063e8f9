#version 430 core
// A Whitted ray tracer with the course's HW3 semantics (COURSE-NOTES section 2):
// one ray through each pixel centre, the nearest of the triangles and ellipsoids
// (intersect.glsl, through the BVH), then at every hit
//   I = A + E + sum_i V_i att_i L_i (D max(N.L, 0) + specular_i)  +  S I_R
// with V_i a shadow ray toward light i from P + offset L, I_R the mirror ray from
// P + offset R, up to max_depth reflections (0: none), and misses black. The colour
// is clamped and truncated to 8 bits (the grader's int(255 c)). Lights come in the
// rasterizer's Lights block, in world space; the illumination model is the
// material's. One invocation per pixel of the current tile (tile_origin).
layout(local_size_x = 8, local_size_y = 8) in;

#define HAS_SPOT 1
#include "material.glsl"
#include "lighting.glsl"
#include "output.glsl"
#include "intersect.glsl"

// 4 vec4 per material: ambient + shininess, diffuse + roughness, specular +
// illumination model, emission.
layout(std430, binding = 3) readonly buffer Materials { vec4 materials[]; };
// One RGBA8 word per pixel, top row first.
layout(std430, binding = 4) writeonly buffer Pixels { uint pixels[]; };

uniform ivec2 image_size;
uniform ivec2 tile_origin;
uniform mat4 eye_to_world;       // the inverse of the view matrix
uniform vec4 lens;               // perspective: 1/P00, 1/P11, P02, P12; orthographic: 1/P00, 1/P11, P03, P13
uniform int orthographic;
uniform int max_depth;           // reflections after the primary ray
uniform float ray_offset;        // along the shadow or mirror ray (the course's 0.001)
uniform vec3 background;         // what a primary ray that hits nothing sees
uniform float background_alpha;  // and its alpha (a transparent background: alpha is coverage)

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
    origin = (eye_to_world * vec4(o, 1.0)).xyz;
    dir = normalize(mat3(eye_to_world) * d);
}

vec3 shade(Hit h, vec3 P, vec3 V, out vec3 mirror_weight) {
    int m = 4 * h.material;
    vec3 ambient = materials[m].rgb;
    float shininess = materials[m].a;
    vec3 diffuse = materials[m + 1].rgb;
    if (primitives[h.primitive].meta.z == 1) {  // vertex colours
        int k = 3 * h.primitive;
        diffuse = ((1.0 - h.uv.x - h.uv.y) * vertex_colors[k] + h.uv.x * vertex_colors[k + 1]
                   + h.uv.y * vertex_colors[k + 2]).rgb;
    }
    float alpha = materials[m + 1].a * materials[m + 1].a;
    vec3 specular = materials[m + 2].rgb;
    int model = int(materials[m + 2].a);
    vec3 emission = materials[m + 3].rgb;
    vec3 color = ambient + emission;
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, P, L, radiance)) continue;
        float n_dot_l = max(dot(h.normal, L), 0.0);
        vec3 term = radiance
                  * (diffuse * n_dot_l + specular_term(model, h.normal, L, V, specular, shininess, alpha, n_dot_l));
        if (max(term.r, max(term.g, term.b)) <= 0.0) continue;  // nothing to shadow
        vec4 lp = lights[i].position;
        float reach = lp.w == 0.0 ? INFINITY : length(lp.xyz - P) - ray_offset;
        if (!occluded(P + ray_offset * L, L, reach)) color += term;
    }
    mirror_weight = specular;
    return color;
}

void main() {
    ivec2 pixel = tile_origin + ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= image_size.x || pixel.y >= image_size.y) return;
    vec3 origin, dir;
    camera_ray(vec2(pixel) + 0.5, origin, dir);
    vec3 color = vec3(0.0);
    vec3 weight = vec3(1.0);
    float alpha = 1.0;
    for (int depth = 0; depth <= max_depth; ++depth) {
        Hit h;
        if (!nearest_hit(origin, dir, h)) {
            if (depth == 0) {
                color = background;
                alpha = background_alpha;
            }
            break;
        }
        vec3 P = origin + h.t * dir;
        vec3 mirror_weight;
        color += weight * shade(h, P, -dir, mirror_weight);
        weight *= mirror_weight;
        if (max(weight.r, max(weight.g, weight.b)) <= 0.0) break;
        dir = reflect(dir, h.normal);
        origin = P + ray_offset * dir;
    }
    uvec3 c = uvec3(encode_output(color) * 255.0);  // truncated, as the course's grader
    uint a = uint(round(clamp(alpha, 0.0, 1.0) * 255.0));
    pixels[pixel.y * image_size.x + pixel.x] = c.r | (c.g << 8) | (c.b << 16) | (a << 24);
}
