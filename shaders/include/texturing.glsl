// Sampling the material's texture at interpolated texture coordinates. The level of
// detail comes from the derivatives of the unwrapped coordinates, so mirroring
// (which folds them) does not disturb mipmap selection at the folds.
#if HAS_TEXTURE
vec3 material_texel(vec2 texcoord) {
    vec2 st = texcoord * uv_scale;
    vec2 dx = dFdx(st);
    vec2 dy = dFdy(st);
    vec2 coord = texture_mirrored ? vec2(1.0) - abs(mod(st, vec2(2.0)) - vec2(1.0)) : st;
    return textureGrad(material_texture, coord, dx, dy).rgb;
}
#endif
