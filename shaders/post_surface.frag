#version 330 core
// Per pixel, for the passes over the image: the eye-space unit normal (RGB, turned
// toward the eye) and the eye-space depth -z_eye (A) of the nearest surface.
#include "surface_in.glsl"

out vec4 frag_surface;

void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    frag_surface = vec4(n, -v_position.z);
}
