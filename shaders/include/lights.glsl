#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL
// Lights, in eye coordinates (already transformed by the model-view where they
// were declared). position.w = 0: a directional light whose xyz points toward the
// light; w = 1: a point or spot light at xyz. attenuation = (kc, kl, kq).
// spot = (direction from the light, cos(cutoff)); cos(cutoff) < -1 means no cone.
// The arrays always hold MAX_LIGHTS entries and num_lights says how many are used,
// so adding or removing lights never needs another program.
#ifndef MAX_LIGHTS
#error MAX_LIGHTS is set by the program's variant key (renderer/scene/light.py holds the number)
#endif
#ifndef HAS_SPOT
#define HAS_SPOT 0
#endif

// One uniform buffer (std140), written once per frame and shared by every program.
uniform int num_lights;
layout(std140) uniform Lights {
    vec4 light_position[MAX_LIGHTS];
    vec4 light_color[MAX_LIGHTS];        // rgb; w: the spot exponent
    vec4 light_attenuation[MAX_LIGHTS];  // kc, kl, kq
    vec4 light_spot[MAX_LIGHTS];         // direction from the light, cos(cutoff)
};
#endif  // LIGHTS_GLSL
