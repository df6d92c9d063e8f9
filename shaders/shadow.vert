#version 330 core
// A shadow map: the depth of the nearest surface seen from a light (the light's
// view and projection in model_view and projection). Only the position matters.
layout(location = 0) in vec3 in_position;

uniform mat4 projection;
#if INSTANCED
layout(location = 4) in mat4 instance_model_view;
#define model_view instance_model_view
#else
uniform mat4 model_view;
#endif

void main() {
    gl_Position = projection * (model_view * vec4(in_position, 1.0));
}
