#ifndef OUTPUT_GLSL
#define OUTPUT_GLSL
// The final colour: linear, as OpenGL and the course produce it, or encoded with the
// exact sRGB transfer function (IEC 61966-2-1) when OUTPUT_SRGB is set.
// OUTPUT_HDR: neither, for passes over the image that come after (tone mapping).
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 0
#endif
#ifndef OUTPUT_HDR
#define OUTPUT_HDR 0
#endif

vec3 encode_output(vec3 linear) {
#if OUTPUT_HDR
    vec3 c = linear;
#else
    vec3 c = clamp(linear, 0.0, 1.0);
#endif
#if OUTPUT_SRGB && !OUTPUT_HDR
    vec3 lo = 12.92 * c;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    c = mix(lo, hi, step(vec3(0.0031308), c));
#endif
    return c;
}
#endif  // OUTPUT_GLSL
