#version 330 core
// The glTF metallic-roughness material's vertex stage: eye-space position, normal
// and tangent, both texture-coordinate sets and the vertex colour, handed to the
// fragment stage, which evaluates the BRDF per fragment (Phong shading).
// Attribute locations are those of mesh.vert, plus the tangent and the second set.
#include "pbr.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_texcoord;
layout(location = 3) in vec4 in_color;
layout(location = 4) in vec4 in_tangent;
layout(location = 5) in vec2 in_texcoord1;

uniform mat4 model_view;
uniform mat4 projection;
uniform mat3 normal_matrix;   // inverse transpose of model_view's upper 3x3

out vec3 v_position;   // eye space
out vec3 v_normal;     // eye space, not normalized
out vec2 v_texcoord;
#if HAS_TEXCOORD1
out vec2 v_texcoord1;
#endif
#if HAS_VERTEX_COLOR
out vec4 v_color;
#endif
#if HAS_NORMAL_MAP && HAS_TANGENTS
out vec4 v_tangent;    // eye space; w: handedness, turned over by a mirroring model-view
#endif

void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
    v_texcoord = in_texcoord;
#if HAS_TEXCOORD1
    v_texcoord1 = in_texcoord1;
#endif
#if HAS_VERTEX_COLOR
    v_color = in_color;
#endif
#if HAS_NORMAL_MAP && HAS_TANGENTS
    mat3 upper = mat3(model_view);
    v_tangent = vec4(upper * in_tangent.xyz, in_tangent.w * (determinant(upper) < 0.0 ? -1.0 : 1.0));
#endif
    gl_Position = projection * eye;
}
