#ifndef POST_GLSL
#define POST_GLSL
// What a pass over the image (a post-processing fragment shader, ours or a user's)
// gets: the image so far (linear, not clamped: values above 1 survive until tone
// mapping), the surfaces' eye-space unit normal (rgb) and depth -z_eye (a; 1e30
// where nothing was drawn) when the chain has a pass that needs them, the image's
// size in pixels, and uv, the pixel's centre in [0, 1]^2 (0, 0 at the bottom left).
// Write frag_color.
uniform sampler2D image;
uniform sampler2D surface;
uniform vec2 resolution;

in vec2 uv;
out vec4 frag_color;

// The image at a pixel offset from this one (clamped at the borders).
vec4 image_at(ivec2 offset) {
    ivec2 size = textureSize(image, 0);
    return texelFetch(image, clamp(ivec2(gl_FragCoord.xy) + offset, ivec2(0), size - 1), 0);
}

vec4 surface_at(ivec2 offset) {
    ivec2 size = textureSize(surface, 0);
    return texelFetch(surface, clamp(ivec2(gl_FragCoord.xy) + offset, ivec2(0), size - 1), 0);
}

float luma(vec3 c) {
    return dot(c, vec3(0.299, 0.587, 0.114));
}
#endif  // POST_GLSL
