#version 330 core
// Exposure and tone mapping: c' = T(exposure * c), T one of
//   TONEMAP_CLAMP     min(c, 1)
//   TONEMAP_REINHARD  c / (1 + c)
//   TONEMAP_ACES      Narkowicz's fit of the ACES filmic curve,
//                     (c (2.51 c + 0.03)) / (c (2.43 c + 0.59) + 0.14), clamped to [0, 1]
#include "post.glsl"
#define TONEMAP_CLAMP 0
#define TONEMAP_REINHARD 1
#define TONEMAP_ACES 2
#ifndef TONEMAP
#define TONEMAP TONEMAP_REINHARD
#endif
uniform float exposure;

void main() {
    vec4 texel = image_at(ivec2(0));
    vec3 c = max(texel.rgb * exposure, vec3(0.0));
#if TONEMAP == TONEMAP_REINHARD
    c = c / (vec3(1.0) + c);
#elif TONEMAP == TONEMAP_ACES
    c = clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
#else
    c = min(c, vec3(1.0));
#endif
    frag_color = vec4(c, texel.a);
}
