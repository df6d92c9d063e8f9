#ifndef COVERAGE_GLSL
#define COVERAGE_GLSL
// Which fragments of an alpha-tested material the passes other than colour keep
// (depth, the geometry outputs, shadow maps), so that every output of a frame covers
// the pixels the colour pass covers: COVERAGE_MASK keeps alpha >= the cutoff (glTF's
// MASK, as pbr.frag discards), COVERAGE_BLEND any alpha a colour would show
// (the nearest blended surface). Alpha is coverage_data.x (the base colour's alpha)
// times the vertex colour's alpha (HAS_VERTEX_ALPHA) times the base colour map's
// (HAS_COVERAGE_MAP, at texture-coordinate set COVERAGE_TEXCOORD1 ? 1 : 0).
// The vertex stage calls pass_coverage(); the fragment stage covered().
#define COVERAGE_OPAQUE 0
#define COVERAGE_MASK 1
#define COVERAGE_BLEND 2
#ifndef COVERAGE
#define COVERAGE COVERAGE_OPAQUE
#endif
#ifndef HAS_COVERAGE_MAP
#define HAS_COVERAGE_MAP 0
#endif
#ifndef COVERAGE_TEXCOORD1
#define COVERAGE_TEXCOORD1 0
#endif
#ifndef HAS_VERTEX_ALPHA
#define HAS_VERTEX_ALPHA 0
#endif

#if COVERAGE != COVERAGE_OPAQUE
#ifdef COVERAGE_VERTEX_STAGE
#if HAS_COVERAGE_MAP && COVERAGE_TEXCOORD1
layout(location = 5) in vec2 in_texcoord1;
#elif HAS_COVERAGE_MAP
layout(location = 2) in vec2 in_texcoord;
#endif
#if HAS_VERTEX_ALPHA
layout(location = 3) in vec4 in_color;
#endif
out vec2 v_coverage_uv;
out float v_coverage_alpha;

void pass_coverage() {
#if HAS_COVERAGE_MAP && COVERAGE_TEXCOORD1
    v_coverage_uv = in_texcoord1;
#elif HAS_COVERAGE_MAP
    v_coverage_uv = in_texcoord;
#else
    v_coverage_uv = vec2(0.0);
#endif
#if HAS_VERTEX_ALPHA
    v_coverage_alpha = in_color.a;
#else
    v_coverage_alpha = 1.0;
#endif
}
#else
in vec2 v_coverage_uv;
in float v_coverage_alpha;
uniform vec4 coverage_data;  // base colour alpha, cutoff, mirrored repeat along s and t (0 or 1)
uniform sampler2D coverage_map;

bool covered() {
    float alpha = coverage_data.x * v_coverage_alpha;
#if HAS_COVERAGE_MAP
    vec2 st = v_coverage_uv;
    vec2 folded = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    alpha *= textureGrad(coverage_map, mix(st, folded, coverage_data.zw), dFdx(st), dFdy(st)).a;
#endif
#if COVERAGE == COVERAGE_MASK
    return alpha >= coverage_data.y;
#else
    return alpha >= 0.5 / 255.0;  // a blended colour of less than half a level shows nothing
#endif
}
#endif
#else
#ifdef COVERAGE_VERTEX_STAGE
void pass_coverage() {}
#else
bool covered() { return true; }
#endif
#endif
#endif  // COVERAGE_GLSL
