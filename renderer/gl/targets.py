"""Offscreen render targets: a (multisampled) colour + depth framebuffer, its
single-sampled resolve target, a float target for exact eye-space depth, and the
targets of the exact per-pixel outputs (normals, depth and distance, integer ids) and
the shadow-map atlas (a depth texture sampled with comparison)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import SizeError


def _unattachable(exc: Exception, width: int, height: int, samples: int) -> SizeError:
    """The driver's refusal of a framebuffer (a sample count it does not support, an
    incomplete attachment) as one clear error that says how to fit."""
    return SizeError(f"this OpenGL cannot make a {width}x{height} framebuffer with samples={samples} ({exc}); "
                     "use fewer samples (1, 2, 4 or 8 are the usual counts) or a smaller size")


class ColorTarget:
    """Where a frame is drawn: RGBA8 colour (or ``dtype="f4"``, float, for passes
    over the image) and a depth buffer, multisampled when ``samples > 1`` and then
    resolved into a single-sampled copy for readback."""

    def __init__(self, ctx: moderngl.Context, width: int, height: int, samples: int, dtype: str = "f1"):
        self.ctx = ctx
        self.size = (width, height)
        self.samples = samples
        ms = samples if samples > 1 else 0
        self._objects = []
        try:
            color = ctx.renderbuffer(self.size, components=4, samples=ms, dtype=dtype)
            self._objects.append(color)
            depth = ctx.depth_renderbuffer(self.size, samples=ms)
            self._objects.append(depth)
            self.draw_fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
            self._objects.append(self.draw_fbo)
            if ms:
                resolve = ctx.renderbuffer(self.size, components=4, dtype=dtype)
                self._objects.append(resolve)
                self.read_fbo = ctx.framebuffer(color_attachments=[resolve])
                self._objects.append(self.read_fbo)
            else:
                self.read_fbo = self.draw_fbo
        except moderngl.Error as exc:  # checked for completeness before anything is drawn
            self.release()
            raise _unattachable(exc, width, height, samples) from None

    def use(self) -> None:
        self.draw_fbo.use()
        self.ctx.viewport = (0, 0, *self.size)

    def clear(self, rgb, alpha: float = 1.0) -> None:
        """Clear colour (``rgb`` with ``alpha``, premultiplied, as blended
        materials draw) and depth."""
        r, g, b = rgb
        self.draw_fbo.clear(r * alpha, g * alpha, b * alpha, alpha, depth=1.0)

    def read(self, components: int = 4) -> np.ndarray:
        """The frame as (H, W, ``components``) uint8 (4: RGBA, 3: RGB, which reads
        a quarter less), top row first, after one resolve where multisampled."""
        if self.read_fbo is not self.draw_fbo:
            self.ctx.copy_framebuffer(self.read_fbo, self.draw_fbo)
        w, h = self.size
        data = self.read_fbo.read(components=components, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, components)[::-1].copy()

    def release(self) -> None:
        for obj in reversed(self._objects):
            obj.release()
        self._objects = []


class DepthTarget:
    """A single-sampled float32 colour target that receives eye-space depth."""

    BACKGROUND = -1.0

    def __init__(self, ctx: moderngl.Context, width: int, height: int):
        self.ctx = ctx
        self.size = (width, height)
        made = []
        try:
            self._color = ctx.renderbuffer(self.size, components=1, dtype="f4")
            made.append(self._color)
            self._depth = ctx.depth_renderbuffer(self.size)
            made.append(self._depth)
            self.fbo = ctx.framebuffer(color_attachments=[self._color], depth_attachment=self._depth)
        except moderngl.Error as exc:
            for obj in made:
                obj.release()
            raise _unattachable(exc, width, height, 1) from None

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


class GeometryTarget:
    """The exact per-pixel outputs, single-sampled (so never blended): an RGBA32F
    target of unit normals with w = 1 where something was drawn, an RG32F target of
    depth and distance along the ray, and an R32I target of instance ids
    (``shaders/gbuffer.frag`` writes all three at once).

    Only the float targets are cleared (a clear of an integer target is not defined
    in every GL); where nothing was drawn, told by the normals' w, the id is
    ``-1`` and depth and distance are ``inf``."""

    def __init__(self, ctx: moderngl.Context, width: int, height: int):
        self.ctx = ctx
        self.size = (width, height)
        self._normals = ctx.renderbuffer(self.size, components=4, dtype="f4")
        self._depths = ctx.renderbuffer(self.size, components=2, dtype="f4")
        self._ids = ctx.renderbuffer(self.size, components=1, dtype="i4")
        self._depth = ctx.depth_renderbuffer(self.size)
        self.fbo = ctx.framebuffer(color_attachments=[self._normals, self._depths, self._ids],
                                   depth_attachment=self._depth)

    def use(self) -> None:
        self.fbo.use()
        self.ctx.viewport = (0, 0, *self.size)
        self.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)

    def _read(self, attachment: int, components: int, dtype: str, numpy_dtype) -> np.ndarray:
        w, h = self.size
        data = self.fbo.read(components=components, attachment=attachment, dtype=dtype, alignment=1)
        return np.frombuffer(data, dtype=numpy_dtype).reshape(h, w, components)[::-1]

    def read(self, normals: bool = True, depths: bool = True, ids: bool = True) -> dict:
        """What was asked for, top row first: ``covered`` (H, W) bool always,
        ``normals`` (H, W, 3) float32, ``depth`` and ``distance`` (H, W) float32,
        ``ids`` (H, W) int32."""
        n = self._read(0, 4, "f4", np.float32)
        covered = n[:, :, 3] > 0.5
        out = {"covered": covered}
        if normals:
            out["normals"] = np.where(covered[:, :, None], n[:, :, :3], np.float32(0.0))
        if depths:
            d = self._read(1, 2, "f4", np.float32)
            out["depth"] = np.where(covered, d[:, :, 0], np.float32(np.inf))
            out["distance"] = np.where(covered, d[:, :, 1], np.float32(np.inf))
        if ids:
            out["ids"] = np.where(covered, self._read(2, 1, "i4", np.int32)[:, :, 0], np.int32(-1))
        return out

    def release(self) -> None:
        for obj in (self.fbo, self._normals, self._depths, self._ids, self._depth):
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
