#version 430 core
// One direction of a separable Gaussian blur (a compute shader: one invocation per
// pixel, 16 x 16 a work group): result(p) = sum_{k=-r..r} weights[|k|] image(p + k d),
// d = direction, with the image clamped at its borders. The weights are normalized
// by the caller (renderer/render/post.py, Blur).
layout(local_size_x = 16, local_size_y = 16) in;
#ifndef MAX_RADIUS
#define MAX_RADIUS 32
#endif
uniform sampler2D image;
layout(rgba32f, binding = 0) uniform writeonly image2D result;
uniform ivec2 direction;
uniform int radius;
uniform float weights[MAX_RADIUS + 1];

void main() {
    ivec2 size = textureSize(image, 0);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= size.x || p.y >= size.y) return;
    vec4 sum = weights[0] * texelFetch(image, p, 0);
    for (int k = 1; k <= radius; ++k) {
        sum += weights[k] * (texelFetch(image, clamp(p + k * direction, ivec2(0), size - 1), 0)
                             + texelFetch(image, clamp(p - k * direction, ivec2(0), size - 1), 0));
    }
    imageStore(result, p, sum);
}
