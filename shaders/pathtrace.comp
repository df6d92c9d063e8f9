#version 430 core
// A unidirectional path tracer over the ray tracer's scene buffers (intersect.glsl,
// renderer/render/raytrace/buffers.py) and the path tracer's light tables
// (renderer/render/pathtrace/lights.py). One invocation per pixel of the current tile
// (tile_origin) adds one sample (sample_index) to the pixel's sums in Accum:
//   accum[3 p]     radiance (linear, unclamped; premultiplied by coverage), coverage
//   accum[3 p + 1] the first hit's base colour (albedo)
//   accum[3 p + 2] the first hit's shading normal, world space, facing the camera
// The camera ray passes through a uniformly chosen point of the pixel (a box filter),
// and with a thin lens (aperture > 0) from a uniformly chosen point of the lens disc
// (diameter `aperture`, in the eye's x-y plane) toward where the pinhole ray meets the
// focus plane (focus_distance along the view axis): what lies on that plane stays
// sharp, a point at distance d blurs to a disc of aperture |d - focus| / d there.
//
// Light transport: at every vertex, next-event estimation of
//   * every delta light (point, spot, directional) of the Lights block, whose light on a
//     surface is pi L_i att_i f cos: the course's convention (a white light head-on on a
//     white Lambertian surface gives 1), so that a PbrMaterial is lit exactly as pbr.frag
//     lights it (brdf.glsl's pbr_brdf is pi f);
//   * one emissive triangle, chosen by power (area times the luminance of its emission)
//     and sampled uniformly by area;
//   * the environment, sampled by the luminance of its texels times their solid angle;
// the last two combined with BSDF sampling by multiple importance sampling (the power
// heuristic). Russian roulette from the third bounce on; no clamping. A sample that is
// not finite (NaN, infinity) is dropped (counted as black).
//
// Materials (the hit's record in Materials, intersect.glsl):
//   MATERIAL_COURSE: Lambertian diffuse/pi (vertex colours replace the diffuse colour, the
//     texture multiplies it and the emission, as the rasterizer's GL_MODULATE does) plus
//     the illumination model's lobe of `specular`, energy-normalised: blinn-phong
//     (s + 8) / (8 pi) (N.H)^s, phong (s + 2) / (2 pi) (R.L)^s, torrance-sparrow
//     lighting.glsl's F D V (the rasterizer's term over pi N.L); `ambient` is ignored
//     (the path tracer computes indirect light); `emission` is emitted radiance.
//   MATERIAL_PBR: glTF's BRDF, brdf.glsl's pbr_brdf / pi, its specular lobe sampled by
//     GGX's visible normals (Heitz 2018); emissive is emitted radiance. Its maps
//     (trace.glsl's pbr_inputs: base colour, metallic-roughness, normal, emissive) are
//     sampled at level 0; the occlusion map is not (indirect light is computed).
//   MATERIAL_UNLIT: emits its colour and reflects nothing.
// A surface emits from its front faces (counter-clockwise, or an ellipsoid's outside),
// and from both where the material shows both (PrimitiveLights.y). glTF's alpha:
// MASK cut-outs are not hit by any ray (intersect.glsl); a BLEND surface of alpha a is
// hit with probability a and passed through otherwise, and passes 1 - a of the light to
// shadow rays (transmittance()).
// max_bounces counts scattering events: 1 is direct light only, 0 emitters seen directly.
layout(local_size_x = 8, local_size_y = 8) in;

#define HAS_SPOT 1
#include "material.glsl"
#include "lighting.glsl"
#include "intersect.glsl"
#include "trace.glsl"
#include "environment.glsl"

#define MAX_LAYERS 16   // BLEND surfaces passed through per path segment, at most
#define MAX_STEPS 256   // segments of one path, at most (bounces and layers)

layout(std430, binding = 4) buffer Accum { vec4 accum[]; };
// Emissive triangles, four vec4s each: (v0, primitive), (e1, cdf: the probability of
// choosing this one or an earlier one), (e2, two-sided), (emission, choice pdf / area).
layout(std430, binding = 7) readonly buffer Emitters { vec4 emitters[]; };
// Per primitive (leaf order): (area pdf with which next-event estimation samples a point
// of it, 0 where it does not; 1 where it emits from both sides; -; -).
layout(std430, binding = 8) readonly buffer PrimitiveLights { vec4 primitive_lights[]; };
// The environment's sampling tables: the CDF over texel rows (bottom row first, as the
// texture holds them), environment_height + 1 values, then each row's CDF over its
// columns, environment_width + 1 values a row.
layout(std430, binding = 9) readonly buffer EnvironmentCdf { float environment_cdf[]; };

uniform ivec2 tile_origin;
uniform int sample_index;
uniform uint seed;
uniform int max_bounces;
uniform float ray_epsilon;       // offsets of new rays from surfaces (a small fraction of the scene's size)
uniform vec3 background;         // what a camera ray that hits nothing sees
uniform float background_alpha;  // and its alpha (a transparent background: alpha is coverage)
uniform int emitter_count;
uniform float aperture;          // the thin lens's diameter (0: a pinhole)
uniform float focus_distance;    // its focus plane's distance along the view axis

#if HAS_ENVIRONMENT
uniform sampler2D environment_image;  // level 0 sampled texel by texel (texelFetch): what the tables sample
uniform int environment_background;   // whether the image is the background (else the colour is)
uniform ivec2 environment_size;
uniform float environment_total;      // sum over texels of luminance x solid angle (unscaled)
#endif

// ------------------------------------------------------------------ random numbers
// PCG (O'Neill): the state is seeded by hashing the pixel, the sample and the seed, and
// stepped once for every number drawn.
uint rng_state;

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

float rand() {
    rng_state = rng_state * 747796405u + 2891336453u;
    uint s = rng_state;
    uint word = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    word = (word >> 22u) ^ word;
    return float(word >> 8) * (1.0 / 16777216.0);
}

// ------------------------------------------------------------------ helpers
float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
float max3(vec3 c) { return max(c.r, max(c.g, c.b)); }
float power_heuristic(float a, float b) { return a * a / max(a * a + b * b, 1e-30); }

// An orthonormal basis (t, b, n) around unit n (Duff et al. 2017).
void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// A direction about unit axis n whose cosine to it is cos_t, at angle phi.
vec3 about(vec3 n, float cos_t, float phi) {
    vec3 t, b;
    basis(n, t, b);
    float sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
    return normalize(sin_t * cos(phi) * t + sin_t * sin(phi) * b + cos_t * n);
}

// The geometric normal at a hit (not normalized to face anything).
vec3 geometric_normal(Hit h, vec3 P) {
    Primitive p = primitives[h.primitive];
    if (p.meta.x == 0) return normalize(cross(p.b.xyz, p.c.xyz));
    vec3 q = to_unit_sphere(p, P - vec3(p.a.w, p.b.w, p.c.w));
    return normalize(q.x * p.a.xyz + q.y * p.b.xyz + q.z * p.c.xyz);
}

// ------------------------------------------------------------------ materials
struct Surface {
    int kind;          // MATERIAL_*
    vec3 diffuse;      // the Lambertian albedo (PBR: the base colour)
    vec3 specular;     // a course material's specular colour
    float shininess;
    int model;         // a course material's ILLUMINATION_*
    float alpha;       // GGX's alpha = roughness^2 (at least 1e-3: GGX is a delta at 0)
    float metallic;
    vec3 emission;
    float p_specular;  // the probability that BSDF sampling picks the specular lobe
    vec3 normal;       // the shading normal (a glTF normal map tilts N)
};

// The surface at a hit whose shading normal (on the side of the viewer) is N.
Surface surface_at(Hit h, vec3 N) {
    int m = MATERIAL_ROWS * h.material;
    Surface s;
    s.kind = int(materials[m + 4].x);
    s.specular = vec3(0.0);
    s.shininess = 0.0;
    s.model = ILLUMINATION_BLINN_PHONG;
    s.metallic = 0.0;
    s.normal = N;
    float roughness = materials[m + 1].a;
    s.alpha = max(roughness * roughness, 1e-3);
    vec4 vc;
    bool colored = vertex_color(h.primitive, h.uv, vc);
    if (s.kind == MATERIAL_PBR) {
        PbrInputs p = pbr_inputs(h, m, N);  // vertex colours and the map multiply the base colour
        s.diffuse = p.base.rgb;
        s.metallic = p.metallic;
        s.alpha = max(p.roughness * p.roughness, 1e-3);
        s.emission = p.emissive;
        s.normal = p.normal;
        bool any_diffuse = (1.0 - s.metallic) * max3(s.diffuse) > 0.0;
        s.p_specular = any_diffuse ? mix(0.25, 1.0, s.metallic) : 1.0;
        return s;
    }
    vec3 texel = course_texel(h, m);
    if (s.kind == MATERIAL_UNLIT) {
        s.diffuse = clamp(colored ? vc.rgb : materials[m + 1].rgb, 0.0, 1.0) * texel;
        s.emission = s.diffuse;
        s.p_specular = 0.0;
        return s;
    }
    s.diffuse = (colored ? vc.rgb : materials[m + 1].rgb) * texel;  // vertex colours replace the diffuse colour
    s.specular = materials[m + 2].rgb;
    s.shininess = materials[m].a;
    s.model = int(materials[m + 2].a);
    s.emission = materials[m + 3].rgb * texel;
    float wd = luminance(s.diffuse), ws = luminance(s.specular);
    s.p_specular = wd + ws > 0.0 ? ws / (wd + ws) : 0.0;
    return s;
}

bool scatters(Surface s) {
    if (s.kind == MATERIAL_UNLIT) return false;
    if (s.kind == MATERIAL_PBR) return true;
    return max3(s.diffuse) > 0.0 || max3(s.specular) > 0.0;
}

// What a course material's specular lobe multiplies lighting.glsl's specular_term by
// to make it a BRDF that conserves energy.
float specular_norm(Surface s, float n_dot_l) {
    if (s.model == ILLUMINATION_BLINN_PHONG) return (s.shininess + 8.0) / (8.0 * PI);
    if (s.model == ILLUMINATION_PHONG) return (s.shininess + 2.0) / (2.0 * PI);
    return 1.0 / (PI * n_dot_l);  // torrance-sparrow: the rasterizer's term is pi F D V N.L
}

// The BRDF f(V, L) (not times the cosine); 0 below the shading hemisphere.
vec3 bsdf(Surface s, vec3 N, vec3 V, vec3 L) {
    float n_dot_l = dot(N, L), n_dot_v = dot(N, V);
    if (n_dot_l <= 0.0 || n_dot_v <= 0.0) return vec3(0.0);
    if (s.kind == MATERIAL_PBR) return pbr_brdf(N, V, L, s.diffuse, s.metallic, s.alpha) / PI;
    vec3 f = s.diffuse / PI;
    if (max3(s.specular) > 0.0)
        f += specular_term(s.model, N, L, V, s.specular, s.shininess, s.alpha, n_dot_l) * specular_norm(s, n_dot_l);
    return f;
}

float smith_g1(float n_dot_v, float alpha) {
    float a2 = alpha * alpha;
    return 2.0 * n_dot_v / (n_dot_v + sqrt(a2 + (1.0 - a2) * n_dot_v * n_dot_v));
}

// The density (solid angle) of L from GGX's distribution of visible normals.
float ggx_pdf(vec3 N, vec3 V, vec3 L, float alpha) {
    float n_dot_v = dot(N, V);
    vec3 H = normalize(V + L);
    return smith_g1(n_dot_v, alpha) * ggx_distribution(max(dot(N, H), 0.0), alpha) / (4.0 * n_dot_v);
}

// A normal from GGX's visible normals seen from V (Heitz 2018), in the frame (t, b, N).
vec3 sample_ggx(vec3 N, vec3 V, float alpha, vec2 u) {
    vec3 t, b;
    basis(N, t, b);
    vec3 Ve = vec3(dot(V, t), dot(V, b), dot(V, N));
    vec3 Vh = normalize(vec3(alpha * Ve.x, alpha * Ve.y, Ve.z));
    float lensq = Vh.x * Vh.x + Vh.y * Vh.y;
    vec3 T1 = lensq > 0.0 ? vec3(-Vh.y, Vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 T2 = cross(Vh, T1);
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float t1 = r * cos(phi);
    float t2 = r * sin(phi);
    float sv = 0.5 * (1.0 + Vh.z);
    t2 = (1.0 - sv) * sqrt(max(0.0, 1.0 - t1 * t1)) + sv * t2;
    vec3 Nh = t1 * T1 + t2 * T2 + sqrt(max(0.0, 1.0 - t1 * t1 - t2 * t2)) * Vh;
    vec3 He = normalize(vec3(alpha * Nh.x, alpha * Nh.y, max(0.0, Nh.z)));
    return normalize(He.x * t + He.y * b + He.z * N);
}

// The density (solid angle) with which sample_bsdf picks L.
float bsdf_pdf(Surface s, vec3 N, vec3 V, vec3 L) {
    float n_dot_l = dot(N, L), n_dot_v = dot(N, V);
    if (n_dot_l <= 0.0 || n_dot_v <= 0.0) return 0.0;
    float diffuse = n_dot_l / PI;
    if (s.p_specular <= 0.0) return diffuse;
    float specular;
    if (s.kind == MATERIAL_PBR || s.model == ILLUMINATION_TORRANCE_SPARROW) {
        specular = ggx_pdf(N, V, L, s.alpha);
    } else if (s.model == ILLUMINATION_BLINN_PHONG) {
        vec3 H = normalize(V + L);
        specular = (s.shininess + 1.0) / (2.0 * PI) * phong_power(max(dot(N, H), 0.0), s.shininess)
                 / (4.0 * max(dot(V, H), 1e-6));
    } else {
        vec3 R = reflect(-V, N);
        specular = (s.shininess + 1.0) / (2.0 * PI) * phong_power(max(dot(R, L), 0.0), s.shininess);
    }
    return mix(diffuse, specular, s.p_specular);
}

// A direction L by the BSDF's lobes (false where none is made above the surface).
bool sample_bsdf(Surface s, vec3 N, vec3 V, out vec3 L) {
    float choice = rand();
    vec2 u = vec2(rand(), rand());
    if (choice < s.p_specular) {
        if (s.kind == MATERIAL_PBR || s.model == ILLUMINATION_TORRANCE_SPARROW) {
            L = reflect(-V, sample_ggx(N, V, s.alpha, u));
        } else if (s.model == ILLUMINATION_BLINN_PHONG) {
            vec3 H = about(N, pow(u.x, 1.0 / (s.shininess + 1.0)), 2.0 * PI * u.y);
            L = reflect(-V, H);
        } else {
            L = about(reflect(-V, N), pow(u.x, 1.0 / (s.shininess + 1.0)), 2.0 * PI * u.y);
        }
    } else {
        L = about(N, sqrt(u.x), 2.0 * PI * u.y);  // cosine-weighted
    }
    return dot(N, L) > 0.0;
}

// ------------------------------------------------------------------ lights
// What a surface emits toward the side `front` says (front faces, or both for two-sided ones).
vec3 emitted(Surface s, int primitive, bool front) {
    if (!front && primitive_lights[primitive].y < 0.5) return vec3(0.0);
    return s.emission;
}

#if HAS_ENVIRONMENT
ivec2 environment_texel(vec3 dir) {
    vec2 uv = equirectangular(dir);
    return clamp(ivec2(floor(uv * vec2(environment_size))), ivec2(0), environment_size - 1);
}

vec3 environment_radiance(vec3 dir) {
    return environment_intensity * texelFetch(environment_image, environment_texel(dir), 0).rgb;
}

// The density (solid angle) with which sample_environment picks dir.
float environment_pdf(vec3 dir) {
    if (environment_total <= 0.0) return 0.0;
    return luminance(texelFetch(environment_image, environment_texel(dir), 0).rgb) / environment_total;
}

// The largest k in [lo, hi) with environment_cdf[k] <= u.
int cdf_search(int lo, int hi, float u) {
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (environment_cdf[mid] <= u) lo = mid; else hi = mid;
    }
    return lo;
}

vec3 sample_environment() {
    int h = environment_size.y, w = environment_size.x;
    int row = cdf_search(0, h, rand());
    int start = h + 1 + row * (w + 1);
    int col = cdf_search(start, start + w, rand()) - start;
    // uniformly in solid angle within the texel: sin(latitude) uniform between its edges
    float y0 = sin((float(row) / float(h) - 0.5) * PI), y1 = sin((float(row + 1) / float(h) - 0.5) * PI);
    float y = mix(y0, y1, rand());
    float lon = ((float(col) + rand()) / float(w) - 0.5) * 2.0 * PI;
    float c = sqrt(max(0.0, 1.0 - y * y));
    return vec3(c * sin(lon), y, -c * cos(lon));
}
#endif

// How far a shadow ray from P may go toward a point at distance d: short of the point.
float short_of(float d) { return d * (1.0 - 1e-4) - ray_epsilon; }

// Next-event estimation at a surface point: every delta light, one emissive triangle and
// one environment direction (the last two weighted by the power heuristic against BSDF
// sampling). P is the point, O the origin of shadow rays (P off the surface), N the
// shading normal, Ng the geometric one (both on the side of V).
vec3 direct_light(Surface s, vec3 P, vec3 O, vec3 N, vec3 Ng, vec3 V) {
    vec3 sum = vec3(0.0);
    for (int i = 0; i < num_lights; ++i) {
        vec3 L, radiance;
        if (!light_incidence(i, P, L, radiance)) continue;
        float n_dot_l = dot(N, L);
        if (n_dot_l <= 0.0 || dot(Ng, L) <= 0.0) continue;
        vec3 term = PI * radiance * bsdf(s, N, V, L) * n_dot_l;
        if (max3(term) <= 0.0) continue;
        vec4 lp = lights[i].position;
        float reach = lp.w == 0.0 ? INFINITY : short_of(length(lp.xyz - O));
        sum += term * transmittance(O, L, reach);
    }
    if (emitter_count > 0) {
        float u = rand();
        int lo = 0, hi = emitter_count;  // the first light whose cdf exceeds u
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            if (emitters[4 * mid + 1].w <= u) lo = mid + 1; else hi = mid;
        }
        int k = min(lo, emitter_count - 1);
        vec4 a = emitters[4 * k], e1 = emitters[4 * k + 1], e2 = emitters[4 * k + 2];
        float r = sqrt(rand()), v = rand();
        vec2 bary = vec2(r * (1.0 - v), r * v);  // uniform over the triangle
        vec3 X = a.xyz + bary.x * e1.xyz + bary.y * e2.xyz;
        vec3 to = X - O;
        float d2 = dot(to, to);
        float d = sqrt(d2);
        vec3 L = to / d;
        vec3 nl = normalize(cross(e1.xyz, e2.xyz));
        float cos_l = -dot(nl, L);  // > 0: its front faces us
        bool front = cos_l > 0.0;
        float n_dot_l = dot(N, L);
        if ((front || e2.w > 0.5) && abs(cos_l) > 0.0 && n_dot_l > 0.0 && dot(Ng, L) > 0.0) {
            Hit lh;
            lh.primitive = floatBitsToInt(a.w);
            lh.material = primitives[lh.primitive].meta.y;
            lh.uv = bary;
            lh.t = d;
            lh.normal = nl;
            vec3 Le = surface_at(lh, nl).emission;
            vec3 f = bsdf(s, N, V, L);
            float light_pdf = emitters[4 * k + 3].w * d2 / abs(cos_l);
            if (max3(Le * f) > 0.0 && light_pdf > 0.0) {
                float w = power_heuristic(light_pdf, bsdf_pdf(s, N, V, L));
                sum += f * Le * n_dot_l * w / light_pdf * transmittance(O, L, short_of(d));
            }
        }
    }
#if HAS_ENVIRONMENT
    if (environment_total > 0.0) {
        vec3 L = sample_environment();
        float env_pdf = environment_pdf(L);
        float n_dot_l = dot(N, L);
        if (env_pdf > 0.0 && n_dot_l > 0.0 && dot(Ng, L) > 0.0) {
            vec3 f = bsdf(s, N, V, L);
            vec3 Le = environment_radiance(L);
            if (max3(Le * f) > 0.0) {
                float w = power_heuristic(env_pdf, bsdf_pdf(s, N, V, L));
                sum += f * Le * n_dot_l * w / env_pdf * transmittance(O, L, INFINITY);
            }
        }
    }
#endif
    return sum;
}

// ------------------------------------------------------------------ paths
void main() {
    ivec2 pixel = tile_origin + ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= image_size.x || pixel.y >= image_size.y) return;
    uint index = uint(pixel.y * image_size.x + pixel.x);
    rng_state = pcg_hash(index + pcg_hash(uint(sample_index) + pcg_hash(seed)));
    vec2 jitter = vec2(rand(), rand());
    vec3 origin, dir;
    camera_ray(vec2(pixel) + jitter, origin, dir);
    if (aperture > 0.0 && orthographic == 0) {
        vec3 forward = -normalize(camera_to_world[2].xyz);
        vec3 focus = origin + dir * (focus_distance / dot(dir, forward));
        float r = 0.5 * aperture * sqrt(rand()), phi = 2.0 * PI * rand();
        origin += r * cos(phi) * normalize(camera_to_world[0].xyz) + r * sin(phi) * normalize(camera_to_world[1].xyz);
        dir = normalize(focus - origin);
    }

    vec3 radiance = vec3(0.0);
    vec3 throughput = vec3(1.0);
    float coverage = 0.0;
    vec3 albedo = vec3(0.0);
    vec3 first_normal = vec3(0.0);
    bool camera_ray_ = true;  // no scattering yet
    float last_pdf = 0.0;     // the BSDF density of the last bounce's direction
    vec3 last_P = origin;
    int bounces = 0;
    int layers = 0;
    for (int step = 0; step < MAX_STEPS; ++step) {
        Hit h;
        if (!nearest_hit(origin, dir, h)) {
#if HAS_ENVIRONMENT
            if (!camera_ray_) {
                float env_pdf = environment_pdf(dir);
                radiance += throughput * environment_radiance(dir) * power_heuristic(last_pdf, env_pdf);
                break;
            }
            if (environment_background == 1) {
                vec3 e = environment_radiance(dir);
                radiance += e;
                albedo = min(e, vec3(1.0));
                coverage = 1.0;
                break;
            }
#endif
            if (camera_ray_) {
                radiance += background_alpha * background;
                albedo = background_alpha * background;
                coverage = background_alpha;
            }
            break;
        }
        vec3 P = origin + h.t * dir;
        float a = blend_alpha(h);
        if (a < 1.0 && layers < MAX_LAYERS && rand() >= a) {  // through a blended surface
            ++layers;
            origin = P + ray_epsilon * dir;
            continue;
        }
        layers = 0;
        vec3 Ng = geometric_normal(h, P);
        bool front = dot(Ng, dir) < 0.0;
        if (!front) Ng = -Ng;
        vec3 V = -dir;
        vec3 N = dot(h.normal, V) > 0.0 ? h.normal : Ng;
        Surface s = surface_at(h, N);
        N = s.normal;
        vec3 E = emitted(s, h.primitive, front);
        if (max3(E) > 0.0) {
            float w = 1.0;
            float area_pdf = primitive_lights[h.primitive].x;
            if (!camera_ray_ && area_pdf > 0.0) {
                vec3 to = P - last_P;
                float light_pdf = area_pdf * dot(to, to) / max(abs(dot(Ng, dir)), 1e-8);
                w = power_heuristic(last_pdf, light_pdf);
            }
            radiance += throughput * E * w;
        }
        if (camera_ray_) {
            coverage = 1.0;
            albedo = s.kind == MATERIAL_UNLIT ? s.emission : s.diffuse;
            first_normal = N;
            camera_ray_ = false;
        }
        if (bounces >= max_bounces || !scatters(s)) break;
        vec3 O = P + ray_epsilon * Ng;
        radiance += throughput * direct_light(s, P, O, N, Ng, V);
        vec3 L;
        if (!sample_bsdf(s, N, V, L) || dot(Ng, L) <= 0.0) break;
        float pdf = bsdf_pdf(s, N, V, L);
        if (pdf <= 0.0) break;
        throughput *= bsdf(s, N, V, L) * dot(N, L) / pdf;
        if (max3(throughput) <= 0.0) break;
        last_pdf = pdf;
        last_P = P;
        ++bounces;
        if (bounces >= 3) {  // Russian roulette
            float q = min(max3(throughput), 0.95);
            if (rand() >= q) break;
            throughput /= q;
        }
        origin = O;
        dir = L;
    }
    if (any(isnan(radiance)) || any(isinf(radiance))) radiance = vec3(0.0);
    uint at = 3u * index;
    accum[at] += vec4(radiance, coverage);
    accum[at + 1u] += vec4(albedo, 0.0);
    accum[at + 2u] += vec4(first_normal, 0.0);
}
