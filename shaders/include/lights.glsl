// Lights, in eye coordinates (already transformed by the model-view where they
// were declared). position.w = 0: a directional light whose xyz points toward the
// light; w = 1: a point or spot light at xyz. attenuation = (kc, kl, kq).
// spot = (direction from the light, cos(cutoff)); cos(cutoff) < -1 means no cone.
// The arrays always hold MAX_LIGHTS entries and num_lights says how many are used,
// so adding or removing lights never needs another program.
#ifndef MAX_LIGHTS
#define MAX_LIGHTS 64
#endif
#ifndef HAS_SPOT
#define HAS_SPOT 0
#endif

uniform int num_lights;
uniform vec4 light_position[MAX_LIGHTS];
uniform vec3 light_color[MAX_LIGHTS];
uniform vec3 light_attenuation[MAX_LIGHTS];
#if HAS_SPOT
uniform vec4 light_spot[MAX_LIGHTS];
uniform float light_spot_exponent[MAX_LIGHTS];
#endif
