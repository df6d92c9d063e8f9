#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL
// Lights, in eye coordinates (already transformed by the model-view where they
// were declared). position.w = 0: a directional light whose xyz points toward the
// light; w = 1: a point or spot light at xyz. attenuation = (kc, kl, kq).
// spot = (direction from the light, cos(cutoff)); cos(cutoff) < -1 means no cone.
// MAX_LIGHTS is the capacity of the program's variant (a bucket of 2, 8 or 64, see
// renderer/render/variants.py); num_lights says how many are used. The block is an
// array of 64-byte records, so every capacity reads a prefix of the same buffer and
// all the buckets of a variant are compiled together: changing the lights never
// compiles a program.
#ifndef MAX_LIGHTS
#error MAX_LIGHTS is set by the program's variant key (renderer/scene/light.py holds the largest number)
#endif
#ifndef HAS_SPOT
#define HAS_SPOT 0
#endif

struct Light {
    vec4 position;
    vec4 color;        // rgb; w: the spot exponent
    vec4 attenuation;  // kc, kl, kq
    vec4 spot;         // direction from the light, cos(cutoff)
};

// One uniform buffer (std140), written once per frame and shared by every program.
uniform int num_lights;
layout(std140) uniform Lights {
    Light lights[MAX_LIGHTS];
};
#endif  // LIGHTS_GLSL
