"""Textures in GPU memory: uploaded once per context (through a
:class:`~renderer.gl.resource_cache.ResourceCache`), shared by every material that uses
them, released when the Texture is garbage collected or the context closes."""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import SizeError
from ..scene.texture import Texture

# The GL minification and magnification filters of each Texture filter.
GL_FILTERS = {
    "nearest": (moderngl.NEAREST, moderngl.NEAREST),
    "linear": (moderngl.LINEAR, moderngl.LINEAR),
    "nearest-mipmap": (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST),
    "trilinear": (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR),
    "anisotropic": (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR),
}
GL_SRGB8 = 0x8C41
GL_SRGB8_ALPHA8 = 0x8C43


def _upload_array(image: np.ndarray, srgb: bool) -> tuple[np.ndarray, int]:
    """Rows bottom first (texture coordinate v = 0 is the image's bottom row);
    greyscale becomes RGB for sRGB formats, which have no one-channel variant."""
    data = image[::-1]
    if srgb and data.shape[2] == 1:
        data = np.repeat(data, 3, axis=2)
    return np.ascontiguousarray(data), data.shape[2]


class GpuTexture:
    def __init__(self, ctx: moderngl.Context, texture: Texture, limits: dict):
        image = texture.image
        levels = texture.levels
        max_size = limits["max_texture_size"]
        if max(image.shape[:2]) > max_size:
            if not texture.downscale:
                where = f"{texture.origin}: " if getattr(texture, "origin", None) else ""
                raise SizeError(
                    f"{where}texture {texture.name or ''} is {image.shape[1]}x{image.shape[0]}, larger than this OpenGL's "
                    f"GL_MAX_TEXTURE_SIZE of {max_size}; shrink the image or pass downscale=True"
                )
            image = _downscale(image, max_size)
            levels = None
        data, components = _upload_array(image, texture.srgb)
        dtype = "f4" if data.dtype == np.float32 else "f1"
        internal = (GL_SRGB8_ALPHA8 if components == 4 else GL_SRGB8) if texture.srgb else None
        self.texture = ctx.texture((data.shape[1], data.shape[0]), components, data.tobytes(), alignment=1,
                                   dtype=dtype, internal_format=internal)
        if components == 1:
            self.texture.swizzle = "RRR1"
        if texture.uses_mipmaps:
            if levels:
                self.texture.build_mipmaps(0, len(levels))  # allocate the chain, then overwrite it
                for i, level in enumerate(levels, start=1):
                    ldata, _ = _upload_array(level, texture.srgb)
                    self.texture.write(ldata.tobytes(), level=i, alignment=1)
            else:
                self.texture.build_mipmaps()
        self.texture.filter = GL_FILTERS[texture.filter]
        if texture.filter == "anisotropic":
            wanted = texture.anisotropy or ctx.max_anisotropy
            self.texture.anisotropy = float(min(wanted, ctx.max_anisotropy))
        # Mirrored repeat is done in the shader on top of clamp-to-edge (moderngl has no
        # GL_MIRRORED_REPEAT); bilinear filtering at the mirror seam then sees the
        # edge texel twice, exactly as GL_MIRRORED_REPEAT does.
        self.texture.repeat_x = texture.wrap_s == "repeat"
        self.texture.repeat_y = texture.wrap_t == "repeat"
        self.mirrored = texture.wrap == "mirrored-repeat"

    def use(self, location: int = 0) -> None:
        self.texture.use(location)

    def release(self) -> None:
        self.texture.release()


def _downscale(image: np.ndarray, max_size: int) -> np.ndarray:
    from PIL import Image

    h, w = image.shape[:2]
    k = max_size / max(h, w)
    size = (max(1, int(w * k)), max(1, int(h * k)))
    if image.dtype == np.uint8:
        squeeze = image.shape[2] == 1
        img = Image.fromarray(image[:, :, 0] if squeeze else image)
        out = np.asarray(img.resize(size, Image.LANCZOS))
        return out[:, :, None] if squeeze else out
    channels = [np.asarray(Image.fromarray(image[:, :, c]).resize(size, Image.LANCZOS)) for c in range(image.shape[2])]
    return np.stack(channels, axis=2).astype(np.float32)


class GpuRenderTexture:
    """The GL side of a :class:`~renderer.scene.render_texture.RenderTexture`: an
    RGBA8 texture with a depth buffer, as a framebuffer to draw its image into."""

    def __init__(self, ctx: moderngl.Context, texture, limits: dict):
        w, h = texture.size
        if max(w, h) > limits["max_texture_size"]:
            raise SizeError(f"render texture {texture.name or ''} is {w}x{h}, larger than this OpenGL's "
                            f"GL_MAX_TEXTURE_SIZE of {limits['max_texture_size']}")
        self.ctx = ctx
        self.size = (w, h)
        self.mipmaps = texture.uses_mipmaps
        self.texture = ctx.texture((w, h), 4)
        self.filter = GL_FILTERS[texture.filter]
        if self.mipmaps:
            self.texture.build_mipmaps()
        self.texture.filter = self.filter
        if texture.filter == "anisotropic":
            self.texture.anisotropy = float(ctx.max_anisotropy)
        self.texture.repeat_x = self.texture.repeat_y = texture.wrap == "repeat"
        self.mirrored = texture.wrap == "mirrored-repeat"
        self._depth = ctx.depth_renderbuffer((w, h))
        self.fbo = ctx.framebuffer(color_attachments=[self.texture], depth_attachment=self._depth)

    def use_target(self, background) -> None:
        """Bind the framebuffer, cleared to ``background`` (and depth 1)."""
        self.fbo.use()
        self.ctx.viewport = (0, 0, *self.size)
        self.fbo.clear(*background, 1.0, depth=1.0)

    def finish(self) -> None:
        """After drawing: regenerate the mipmaps, where the filter uses them, and
        set the filter again (moderngl's ``build_mipmaps`` sets it to trilinear)."""
        if self.mipmaps:
            self.texture.build_mipmaps()
            self.texture.filter = self.filter

    def use(self, location: int = 0) -> None:
        self.texture.use(location)

    def release(self) -> None:
        for obj in (self.fbo, self._depth, self.texture):
            obj.release()


def gpu_texture(ctx: moderngl.Context, texture: Texture, limits: dict):
    """The GPU copy of a texture: uploaded (a Texture) or drawn into (a RenderTexture)."""
    from ..scene.render_texture import RenderTexture

    if isinstance(texture, RenderTexture):
        return GpuRenderTexture(ctx, texture, limits)
    return GpuTexture(ctx, texture, limits)
