#version 430 core
// A Whitted ray tracer with the course's HW3 semantics (COURSE-NOTES section 2):
// one ray through each pixel centre, the nearest of the triangles and ellipsoids
// (intersect.glsl, through the BVH), then at every hit
//   I = A + E + sum_i V_i att_i L_i (D max(N.L, 0) + specular_i)  +  S I_R
// with V_i a shadow ray toward light i from P + offset L, I_R the mirror ray from
// P + offset R, up to max_depth reflections (0: none), and misses black (but see the
// environment below). The colour
// is clamped and truncated to 8 bits (the grader's int(255 c)). Lights come in the
// rasterizer's Lights block, in world space; the illumination model is the
// material's. A glTF material (MATERIAL_PBR) is lit as pbr.frag lights it:
//   I = ambient base + emissive + sum_i V_i att_i L_i pbr_brdf(N, V, L_i) max(N.L_i, 0)
// (brdf.glsl's pbr_brdf, base the base colour times any vertex colour), and casts
// no mirror ray: its specular reflection is the BRDF's rough lobe, which a perfect
// mirror ray does not sample (the rasterizer has no mirror either). An unlit course
// material (MATERIAL_UNLIT) is its vertex or diffuse colour, unlit; a course
// material's texture multiplies all but the specular light (course_texel). glTF's alpha
// modes (intersect.glsl): a MASK surface's cut-outs are not there for any ray; a BLEND
// surface of alpha a gives a of its colour and passes 1 - a of what is behind it
// (main, radiance) and of the light to shadow rays. With the scene's environment
// (HAS_ENVIRONMENT) rays that escape see its image (the primary ones where it is the
// background, mirror rays always) and glTF surfaces get its image-based light as in
// pbr.frag. One invocation per pixel of the current tile (tile_origin).
layout(local_size_x = 8, local_size_y = 8) in;

// BLEND surfaces one ray goes through at most (the next surface is taken as opaque).
#define MAX_LAYERS 16

#ifndef HAS_SPOT  // renderer/gl/compute.py says whether a light is a spot
#define HAS_SPOT 1
#endif
#include "material.glsl"
#include "lighting.glsl"
// pbr.glsl: with HAS_ENVIRONMENT, its environment_light
#include "pbr.glsl"
#include "output.glsl"
#include "intersect.glsl"
// camera_ray, course_texel: shared with the path tracer (pathtrace.comp)
#include "trace.glsl"

// One RGBA8 word per pixel, top row first.
layout(std430, binding = 4) writeonly buffer Pixels { uint pixels[]; };

uniform ivec2 tile_origin;
uniform int max_depth;           // reflections after the primary ray
uniform float ray_offset;        // along the shadow or mirror ray (the course's 0.001)
uniform vec3 background;         // what a primary ray that hits nothing sees
uniform float background_alpha;  // and its alpha (a transparent background: alpha is coverage)

#if HAS_ENVIRONMENT
// The scene's environment (renderer/scene/environment.py): its image, seen by the rays
// that escape, and (pbr.glsl) its prefiltered chain and irradiance lighting glTF
// surfaces; pbr.glsl's eye_to_world is the identity here (the ray tracer works in
// world space).
uniform sampler2D background_map;
uniform int environment_background;  // whether the image is the background (else the colour is)

// What a ray that escapes sees: the image in its direction at level of detail `lod`.
vec3 environment_seen(vec3 dir, float lod) {
    return environment_intensity * textureLod(background_map, equirectangular(dir), lod).rgb;
}

// The image behind a pixel, as background.frag draws it: its level of detail from the
// change of the unwrapped coordinates to the next pixel across and down (the
// rasterizer's derivatives), without the seam's jump in u.
vec3 environment_background_at(vec2 pixel, vec3 dir) {
    vec3 o, dx_dir, dy_dir;
    camera_ray(pixel + vec2(1.0, 0.0), o, dx_dir);
    camera_ray(pixel + vec2(0.0, 1.0), o, dy_dir);
    vec2 uv = equirectangular(dir);
    vec2 dx = equirectangular(dx_dir) - uv, dy = equirectangular(dy_dir) - uv;
    dx.x -= round(dx.x);
    dy.x -= round(dy.x);
    return environment_intensity * textureGrad(background_map, uv, dx, dy).rgb;
}
#endif

// How much of light i reaches P (toward it along L): the shadow ray's transmittance.
float lit(int i, vec3 P, vec3 L) {
    vec4 lp = lights[i].position;
    float reach = lp.w == 0.0 ? INFINITY : length(lp.xyz - P) - ray_offset;
    return transmittance(P + ray_offset * L, L, reach);
}

// The course's lighting equation at a hit of a course material (MATERIAL_COURSE).
vec3 shade_course(Hit h, int m, vec3 P, vec3 V, out vec3 mirror_weight) {
    vec3 ambient = materials[m].rgb;
    float shininess = materials[m].a;
    vec3 diffuse = materials[m + 1].rgb;
    vec4 vc;
    if (vertex_color(h.primitive, h.uv, vc)) diffuse = vc.rgb;  // replaces the diffuse colour
    float alpha = materials[m + 1].a * materials[m + 1].a;
    vec3 specular = materials[m + 2].rgb;
#if TRACE_MODEL >= 0
    int model = TRACE_MODEL;  // every course material's
#else
    int model = int(materials[m + 2].a);
#endif
    vec3 emission = materials[m + 3].rgb;
    vec3 primary = ambient + emission;  // the texture modulates these and the diffuse light
    vec3 secondary = vec3(0.0);         // and not the specular (GL_SEPARATE_SPECULAR_COLOR)
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, P, L, radiance)) continue;
        float n_dot_l = max(dot(h.normal, L), 0.0);
        vec3 d = radiance * diffuse * n_dot_l;
        vec3 s = radiance * specular_term(model, h.normal, L, V, specular, shininess, alpha, n_dot_l);
        if (max(max(d.r, d.g), max(max(d.b, s.r), max(s.g, s.b))) <= 0.0) continue;  // nothing to shadow
        float visible = lit(i, P, L);
        primary += visible * d;
        secondary += visible * s;
    }
    mirror_weight = specular;
    return primary * course_texel(h, m) + secondary;
}

// glTF's metallic-roughness material at a hit (MATERIAL_PBR), as pbr.frag evaluates it,
// its maps sampled at level 0 (trace.glsl's pbr_inputs): no mirror ray (see the top of
// this file).
vec3 shade_pbr(Hit h, int m, vec3 P, vec3 V, out vec3 mirror_weight) {
    PbrInputs p = pbr_inputs(h, m, h.normal);
    vec3 base = p.base.rgb;  // vertex colours and the map multiply the base colour
    float metallic = p.metallic;
    float roughness = p.roughness;
    h.normal = p.normal;
    float alpha = max(roughness * roughness, 1e-3);  // GGX is a delta at alpha 0 (as pbr.frag)
    vec3 color = vec3(0.0);
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, P, L, radiance)) continue;
        float n_dot_l = dot(h.normal, L);
        if (n_dot_l <= 0.0) continue;
        vec3 term = radiance * pbr_brdf(h.normal, V, L, base, metallic, alpha) * n_dot_l;
        if (max(term.r, max(term.g, term.b)) <= 0.0) continue;
        color += lit(i, P, L) * term;
    }
    color += materials[m].rgb * base * p.occlusion;  // ambient, scaled by the base colour and occlusion
#if HAS_ENVIRONMENT
    color += p.occlusion * environment_light(h.normal, V, base, metallic, roughness);  // image-based, as pbr.frag
#endif
    color += p.emissive;
    mirror_weight = vec3(0.0);
    return color;
}

// An unlit course material (MATERIAL_UNLIT): its vertex colour, else its diffuse
// colour, clamped as mesh.vert hands it on; no lights, no shadow rays, no mirror.
vec3 shade_unlit(Hit h, int m, out vec3 mirror_weight) {
    vec3 color = materials[m + 1].rgb;
    vec4 vc;
    if (vertex_color(h.primitive, h.uv, vc)) color = vc.rgb;
    mirror_weight = vec3(0.0);
    return clamp(color, 0.0, 1.0) * course_texel(h, m);
}

vec3 shade(Hit h, vec3 P, vec3 V, out vec3 mirror_weight) {
    int m = MATERIAL_ROWS * h.material;
    int kind = int(materials[m + 4].x);
#if TRACE_PBR
    if (kind == MATERIAL_PBR) return shade_pbr(h, m, P, V, mirror_weight);
#endif
#if TRACE_UNLIT
    if (kind == MATERIAL_UNLIT) return shade_unlit(h, m, mirror_weight);
#endif
#if TRACE_COURSE
    return shade_course(h, m, P, V, mirror_weight);
#else
    mirror_weight = vec3(0.0);
    return vec3(0.0);  // not reached: the scene has no course material
#endif
}

// The light coming back along the ray (origin, dir): its nearest hit shaded, plus
// the mirror ray's light weighted by the material's mirror weight, for at most
// `reflections` reflections (a miss is black); a BLEND surface gives alpha of its
// colour and the ray goes on through it for the rest. Linear, unclamped.
vec3 radiance(vec3 origin, vec3 dir, int reflections) {
    vec3 color = vec3(0.0);
    vec3 weight = vec3(1.0);
    for (int step = 0; step <= reflections + MAX_LAYERS; ++step) {
        Hit h;
        if (!nearest_hit(origin, dir, h)) {
#if HAS_ENVIRONMENT
            color += weight * environment_seen(dir, 0.0);  // level 0: a mirror ray has no footprint here
#endif
            break;
        }
        vec3 P = origin + h.t * dir;
        vec3 mirror_weight;
        vec3 c = shade(h, P, -dir, mirror_weight);
        float a = blend_alpha(h);
        if (a < 1.0) {
            color += weight * a * c;
            weight *= 1.0 - a;
            origin = P + ray_offset * dir;
            continue;
        }
        color += weight * c;
        weight *= mirror_weight;
        if (reflections <= 0 || max(weight.r, max(weight.g, weight.b)) <= 0.0) break;
        --reflections;
        dir = reflect(dir, h.normal);
        origin = P + ray_offset * dir;
    }
    return color;
}

// A pixel: the primary ray's surfaces front to back, each blended over what is
// behind it as the rasterizer blends (premultiplied, each colour encoded first:
// coverage accumulates in alpha) until an opaque one, whose colour holds its mirror
// rays' light (max_depth reflections), or the background.
void main() {
    ivec2 pixel = tile_origin + ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= image_size.x || pixel.y >= image_size.y) return;
    vec3 origin, dir;
    camera_ray(vec2(pixel) + 0.5, origin, dir);
    vec3 color = vec3(0.0);   // premultiplied
    float coverage = 0.0;
    float remaining = 1.0;
    for (int layer = 0; layer <= MAX_LAYERS; ++layer) {
        Hit h;
        if (!nearest_hit(origin, dir, h)) {
#if HAS_ENVIRONMENT
            if (environment_background == 1) {  // drawn opaque, as background.frag
                color += remaining * encode_output(environment_background_at(vec2(pixel) + 0.5, dir));
                coverage += remaining;
                break;
            }
#endif
            color += remaining * background_alpha * encode_output(background);
            coverage += remaining * background_alpha;
            break;
        }
        vec3 P = origin + h.t * dir;
        vec3 mirror_weight;
        vec3 c = shade(h, P, -dir, mirror_weight);
        float a = layer < MAX_LAYERS ? blend_alpha(h) : 1.0;
        if (a < 1.0) {
            color += remaining * a * encode_output(c);
            coverage += remaining * a;
            remaining *= 1.0 - a;
            origin = P + ray_offset * dir;
            continue;
        }
        if (max_depth > 0 && max(mirror_weight.r, max(mirror_weight.g, mirror_weight.b)) > 0.0) {
            vec3 R = reflect(dir, h.normal);
            c += mirror_weight * radiance(P + ray_offset * R, R, max_depth - 1);
        }
        color += remaining * encode_output(c);
        coverage += remaining;
        break;
    }
    // straight colour, as the rasterizer's read-back gives it under a transparent background
    vec3 straight = coverage > 0.0 ? min(color / coverage, vec3(1.0)) : encode_output(background);
    uvec3 c = uvec3(straight * 255.0);  // truncated, as the course's grader
    uint a = uint(round(clamp(coverage, 0.0, 1.0) * 255.0));
    pixels[pixel.y * image_size.x + pixel.x] = c.r | (c.g << 8) | (c.b << 16) | (a << 24);
}
