#version 330 core
// The exact outputs of one fragment, into three targets at once (never blended,
// never multisampled):
//   0  RGBA32F  unit eye-space normal (OpenGL axes), w = 1 where something was drawn
//   1  RG32F    eye-space depth (-z_eye) and distance along the ray from the eye
//   2  R32I     the object's instance id
// An orthographic camera's rays are parallel and start on the plane z = 0, so there
// the distance along the ray is the depth.
#include "points.glsl"
#include "coverage.glsl"

in vec3 v_position;
in vec3 v_normal;
#ifndef SURFACE_INPUT
#define SURFACE_INPUT 0
#endif
#if SURFACE_INPUT  // after a user's vertex stages (surface_out.glsl's outputs): the id is the object's
uniform int object_id;
#define v_object_id object_id
#else
flat in int v_object_id;
#endif

uniform mat4 projection;

layout(location = 0) out vec4 g_normal;
layout(location = 1) out vec2 g_depth;
layout(location = 2) out int g_id;

void main() {
    clip_point();
    if (!covered()) discard;
    float n = length(v_normal);
    g_normal = vec4(n > 0.0 ? v_normal / n : vec3(0.0), 1.0);
    bool orthographic = projection[2][3] == 0.0;
    g_depth = vec2(-v_position.z, orthographic ? -v_position.z : length(v_position));
    g_id = v_object_id;
}
