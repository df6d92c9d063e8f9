#version 330 core
// The environment image seen in the direction of each pixel (renderer/scene/environment.py).
#include "environment.glsl"
#include "output.glsl"

in vec2 v_ndc;
uniform mat4 clip_to_direction;  // inverse of projection x the view's rotation: clip space to world directions
uniform sampler2D background_map;

out vec4 frag_color;

void main() {
    vec4 far = clip_to_direction * vec4(v_ndc, 1.0, 1.0);
    vec4 near = clip_to_direction * vec4(v_ndc, -1.0, 1.0);
    vec3 d = normalize(far.xyz / far.w - near.xyz / near.w);
    vec2 uv = equirectangular(d);
    // the level of detail of the unwrapped coordinates, without the seam's jump in u
    vec2 dx = dFdx(uv), dy = dFdy(uv);
    dx.x -= round(dx.x);
    dy.x -= round(dy.x);
    frag_color = vec4(encode_output(environment_intensity * textureGrad(background_map, uv, dx, dy).rgb), 1.0);
}
