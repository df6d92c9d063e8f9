#version 330 core
// Outlines where the surfaces are discontinuous: a pixel is on an outline when one
// of its four neighbours `width` pixels away has a depth that differs by more than
// depth_threshold times the nearer of the two (a relative jump; the background is
// 1e30 away), or a normal more than the angle whose cosine is normal_cosine away.
// Such pixels take outline_color.
#include "post.glsl"
uniform float depth_threshold;
uniform float normal_cosine;
uniform vec3 outline_color;
uniform int width;

bool differs(vec4 a, vec4 b) {
    if (abs(a.w - b.w) > depth_threshold * min(a.w, b.w)) return true;
    return a.w < 1e29 && b.w < 1e29 && dot(a.xyz, b.xyz) < normal_cosine;
}

void main() {
    vec4 here = surface_at(ivec2(0));
    bool edge = differs(here, surface_at(ivec2(width, 0))) || differs(here, surface_at(ivec2(-width, 0)))
             || differs(here, surface_at(ivec2(0, width))) || differs(here, surface_at(ivec2(0, -width)));
    vec4 c = image_at(ivec2(0));
    frag_color = edge ? vec4(outline_color, 1.0) : c;
}
