#version 330 core
// Eye-space depth (distance along the view direction, -z_eye) as a float, exactly,
// rather than through the fixed-point depth buffer.
#include "points.glsl"
#include "coverage.glsl"

#ifndef SURFACE_INPUT
#define SURFACE_INPUT 0
#endif
#if SURFACE_INPUT  // after a user's vertex stages: the surface as surface_out.glsl hands it on
in vec3 v_position;
#define v_depth (-v_position.z)
#else
in float v_depth;
#endif

out float frag_depth;

void main() {
    clip_point();
    if (!covered()) discard;
    frag_depth = v_depth;
}
