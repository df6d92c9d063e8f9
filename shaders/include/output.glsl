// The final colour: linear, as OpenGL and the course produce it, or encoded with the
// exact sRGB transfer function (IEC 61966-2-1) when output_srgb is set.
uniform bool output_srgb;

vec3 encode_output(vec3 linear) {
    vec3 c = clamp(linear, 0.0, 1.0);
    if (!output_srgb) return c;
    vec3 lo = 12.92 * c;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(lo, hi, step(vec3(0.0031308), c));
}
