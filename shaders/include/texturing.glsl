#ifndef TEXTURING_GLSL
#define TEXTURING_GLSL
// Sampling the material's texture at interpolated texture coordinates.
// HAS_TEXTURE TEXTURE_SAMPLED: the sampler's own wrap mode (repeat or clamp to edge);
// HAS_TEXTURE TEXTURE_MIRRORED: mirrored repeat, folded here on a clamp-to-edge texture, with the
// level of detail taken from the derivatives of the unfolded coordinates so that
// mipmap selection is undisturbed at the folds.
#if HAS_TEXTURE
vec3 material_texel(vec2 texcoord) {
    vec2 st = texcoord * uv_scale;
#if HAS_TEXTURE == TEXTURE_MIRRORED
    vec2 coord = vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0));
    return textureGrad(material_texture, coord, dFdx(st), dFdy(st)).rgb;
#else
    return texture(material_texture, st).rgb;
#endif
}
#endif
#endif  // TEXTURING_GLSL
