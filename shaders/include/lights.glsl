// Lights, in eye coordinates (already transformed by the model-view where they
// were declared). position.w = 0: a directional light whose xyz points toward the
// light; w = 1: a point light at xyz. attenuation = (kc, kl, kq).
#ifndef MAX_LIGHTS
#define MAX_LIGHTS 64
#endif

uniform int num_lights;
uniform vec4 light_position[MAX_LIGHTS];
uniform vec3 light_color[MAX_LIGHTS];
uniform vec3 light_attenuation[MAX_LIGHTS];
