#version 410 core
// A control point of a bicubic Bezier patch, handed to the tessellation stages as
// it is (object space): bezier.tesc chooses the levels, bezier.tese evaluates.
layout(location = 0) in vec3 in_position;

out vec3 vs_position;

void main() {
    vs_position = in_position;
}
