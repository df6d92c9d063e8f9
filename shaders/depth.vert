#version 330 core
// Eye-space depth for render_depth: only the position matters.
#define COVERAGE_VERTEX_STAGE
#include "coverage.glsl"

layout(location = 0) in vec3 in_position;

uniform mat4 projection;
#if INSTANCED
layout(location = 4) in mat4 instance_model_view;
#define model_view instance_model_view
#else
uniform mat4 model_view;
#endif

out float v_depth;

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_depth = -eye.z / eye.w;
    pass_coverage();
    gl_Position = projection * eye;
}
