#version 410 core
// Normals as short lines, for looking at a mesh's normals: from each vertex along its
// normal, or (NORMALS_PER_FACE) from each triangle's centroid along its geometric
// normal (turned to the side of the vertex normals), normal_length long in eye space.
layout(triangles) in;
layout(line_strip, max_vertices = 6) out;

#ifndef NORMALS_PER_FACE
#define NORMALS_PER_FACE 0
#endif

in vec3 v_position[];  // eye space (mesh.vert or bezier.tese with Phong shading's outputs)
in vec3 v_normal[];

uniform mat4 projection;
uniform float normal_length;

void line(vec3 from, vec3 normal) {
    float n = length(normal);
    if (n == 0.0) return;
    gl_Position = projection * vec4(from, 1.0);
    EmitVertex();
    gl_Position = projection * vec4(from + normal_length / n * normal, 1.0);
    EmitVertex();
    EndPrimitive();
}

void main() {
#if NORMALS_PER_FACE
    vec3 face = cross(v_position[1] - v_position[0], v_position[2] - v_position[0]);
    if (dot(face, v_normal[0] + v_normal[1] + v_normal[2]) < 0.0) face = -face;
    line((v_position[0] + v_position[1] + v_position[2]) / 3.0, face);
#else
    for (int i = 0; i < 3; ++i) {
        line(v_position[i], v_normal[i]);
    }
#endif
}
