#version 330 core
// Eye-space depth (distance along the view direction, -z_eye) as a float, exactly,
// rather than through the fixed-point depth buffer.
#include "points.glsl"
#include "coverage.glsl"

in float v_depth;

out float frag_depth;

void main() {
    clip_point();
    if (!covered()) discard;
    frag_depth = v_depth;
}
