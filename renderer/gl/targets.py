"""Offscreen render targets: a (multisampled) colour + depth framebuffer, its
single-sampled resolve target, a float target for exact eye-space depth, and the
shadow-map atlas (a depth texture sampled with comparison)."""

from __future__ import annotations

import moderngl
import numpy as np


class ColorTarget:
    """Where a frame is drawn: RGBA8 colour and a depth buffer, multisampled when
    ``samples > 1`` and then resolved into a single-sampled copy for readback."""

    def __init__(self, ctx: moderngl.Context, width: int, height: int, samples: int):
        self.ctx = ctx
        self.size = (width, height)
        self.samples = samples
        ms = samples if samples > 1 else 0
        self._objects = []
        color = ctx.renderbuffer(self.size, components=4, samples=ms)
        depth = ctx.depth_renderbuffer(self.size, samples=ms)
        self.draw_fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        self._objects += [self.draw_fbo, color, depth]
        if ms:
            resolve = ctx.renderbuffer(self.size, components=4)
            self.read_fbo = ctx.framebuffer(color_attachments=[resolve])
            self._objects += [self.read_fbo, resolve]
        else:
            self.read_fbo = self.draw_fbo

    def use(self) -> None:
        self.draw_fbo.use()
        self.ctx.viewport = (0, 0, *self.size)

    def clear(self, rgb) -> None:
        """Clear colour (opaque ``rgb``) and depth."""
        r, g, b = rgb
        self.draw_fbo.clear(r, g, b, 1.0, depth=1.0)

    def read(self) -> np.ndarray:
        """The frame as (H, W, 4) uint8, top row first."""
        if self.read_fbo is not self.draw_fbo:
            self.ctx.copy_framebuffer(self.read_fbo, self.draw_fbo)
        w, h = self.size
        data = self.read_fbo.read(components=4, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 4)[::-1].copy()

    def release(self) -> None:
        for obj in self._objects:
            obj.release()
        self._objects = []


class DepthTarget:
    """A single-sampled float32 colour target that receives eye-space depth."""

    BACKGROUND = -1.0

    def __init__(self, ctx: moderngl.Context, width: int, height: int):
        self.ctx = ctx
        self.size = (width, height)
        self._color = ctx.renderbuffer(self.size, components=1, dtype="f4")
        self._depth = ctx.depth_renderbuffer(self.size)
        self.fbo = ctx.framebuffer(color_attachments=[self._color], depth_attachment=self._depth)

    def use(self) -> None:
        self.fbo.use()
        self.ctx.viewport = (0, 0, *self.size)
        self.fbo.clear(self.BACKGROUND, self.BACKGROUND, self.BACKGROUND, self.BACKGROUND, depth=1.0)

    def read(self) -> np.ndarray:
        w, h = self.size
        data = self.fbo.read(components=1, dtype="f4", alignment=1)
        depth = np.frombuffer(data, dtype=np.float32).reshape(h, w)[::-1].copy()
        depth[depth < 0] = np.inf
        return depth

    def release(self) -> None:
        for obj in (self.fbo, self._color, self._depth):
            obj.release()


class ShadowAtlas:
    """One depth texture holding every shadow map of a frame as square tiles,
    sampled as a ``sampler2DShadow`` (depth comparison, bilinear: each lookup is a
    2x2 percentage-closer filter). The atlas is remade when its size changes."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.ctx = ctx
        self.size = tuple(size)
        self.texture = ctx.depth_texture(self.size)
        self.texture.compare_func = "<="
        self.texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.texture.repeat_x = self.texture.repeat_y = False
        self.fbo = ctx.framebuffer(depth_attachment=self.texture)

    def use_tile(self, viewport: tuple[int, int, int, int]) -> None:
        """Draw into one tile: bind, set the viewport and clear its depth."""
        self.fbo.use()
        self.ctx.viewport = viewport
        self.fbo.clear(depth=1.0, viewport=viewport)

    def release(self) -> None:
        self.fbo.release()
        self.texture.release()
