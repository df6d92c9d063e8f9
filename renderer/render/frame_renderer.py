"""Drawing frames of scenes in one OpenGL context, into whatever target is bound:
the piece the offscreen renderer and the viewer's window share."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..gl.context import GLContext, gl_info
from ..gl.draw import SceneDrawer
from ..gl.targets import ShadowAtlas
from .frame import Frame, light_frame, setup_frame
from .passes import ColorPass, ShadowPass
from .shadows import ShadowLayout, layout_shadows, shadow_block

_SHADOW_PASS = ShadowPass()


@dataclass(frozen=True)
class FrameShadows:
    """What a colour pass needs of the shadow maps (:attr:`ColorPass.shadows`): the
    Shadows uniform block for its view, and the atlas texture."""

    block: bytes
    texture: object


@dataclass
class ShadowMaps:
    """The shadow maps of a frame's lights, drawn into the atlas; ``drawn`` is how
    many tiles had to be drawn (0 when every light's maps were still valid)."""

    layout: ShadowLayout
    texture: object
    drawn: int

    def seen_from(self, view: np.ndarray) -> FrameShadows:
        return FrameShadows(shadow_block(self.layout, view), self.texture)


class FrameRenderer:
    """Owns the GL caches of one context (programs, mesh buffers, textures, the
    shadow atlas) and executes passes (:mod:`renderer.render.passes`) on frames.
    Call its methods with the context current (``with gl.ctx:``)."""

    def __init__(self, gl: GLContext, limits: dict | None = None):
        self.gl = gl
        self.limits = limits if limits is not None else gl_info(gl.ctx)
        self.drawer = SceneDrawer(gl.ctx, self.limits)
        self._atlas: ShadowAtlas | None = None
        self._shadow_keys: dict[int, tuple] = {}  # first tile -> what its light's maps were drawn from

    @staticmethod
    def frame(scene, camera, aspect: float, object_transform=None) -> Frame:
        return setup_frame(scene, camera, aspect, object_transform)

    def draw(self, frame: Frame, render_pass) -> None:
        """Draw ``frame`` with ``render_pass``; a colour pass of a frame with an
        Environment first draws it as the background (if it says so) and lights
        PbrMaterial surfaces with it."""
        environment = getattr(frame, "environment", None)
        if isinstance(render_pass, ColorPass) and environment is not None:
            if not render_pass.environment:
                render_pass = replace(render_pass, environment=True)
            if environment.background:
                self.drawer.draw_background(frame, render_pass.background_variant())
        self.drawer.draw(frame, render_pass)

    def draw_colour(self, scene, frame: Frame, options, bind, *, shadow_resolution: int | None = None,
                    normal_pass=None) -> None:
        """The colour passes of one frame, in the one order every caller uses (the
        offscreen renderer, the viewer, and through them jobs): the render textures
        the frame shows, the shadow maps (with ``shadow_resolution``; None: no
        shadows), then ``bind()`` (the caller binds and clears its own target), the
        environment behind and the :class:`ColorPass` with the frame's ``options``,
        and ``normal_pass`` (normal lines) over it."""
        self.update_render_textures(scene, frame, options)
        shadows = None
        if shadow_resolution is not None:  # drawn again only where a light or the geometry moved
            maps = self.shadow_maps(frame, shadow_resolution)
            shadows = maps.seen_from(frame.view) if maps is not None else None
        bind()
        self.draw(frame, ColorPass(options, shadows=shadows))
        if normal_pass is not None:
            self.draw(frame, normal_pass)

    def update_render_textures(self, scene, frame: Frame, options) -> None:
        """Draw the image of every render texture the frame's materials use (each
        from its own camera, of its own scene or this one) into its texture, before
        the frame that shows it (see :mod:`renderer.render.render_texture`)."""
        from .render_texture import update_render_textures

        update_render_textures(self, scene, frame, options)

    def shadow_maps(self, frame: Frame, resolution: int) -> ShadowMaps | None:
        """Draw the shadow maps of ``frame``'s lights that changed (light,
        geometry or resolution) since they were drawn, one ShadowPass per map; None
        when no light casts a shadow. Leaves the atlas bound: bind the target to
        draw into afterwards."""
        geometry = np.eye(4) if frame.object_transform is None else frame.object_transform
        drawables = frame.scene_drawables if frame.scene_drawables is not None else frame.drawables  # in view or not
        limit = int(self.limits["max_texture_size"])
        while True:
            layout = layout_shadows(frame.lights, drawables, geometry, resolution)
            if max(layout.atlas_size) <= limit or resolution <= 16:
                break
            resolution //= 2
        if not layout.tiles:
            return None
        if self._atlas is None or self._atlas.size != layout.atlas_size:
            if self._atlas is not None:
                self._atlas.release()
            self._atlas = ShadowAtlas(self.gl.ctx, layout.atlas_size)
            self._shadow_keys = {}
        drawn = 0
        for first, count, key in zip(layout.first_tile, layout.tile_count, layout.keys):
            if first < 0 or self._shadow_keys.get(first) == (key, count):
                continue
            for k in range(first, first + count):
                tile = layout.tiles[k]
                self._atlas.use_tile(layout.tile_viewport(k))
                self.drawer.draw(light_frame(frame, tile.view, tile.projection), _SHADOW_PASS)
                drawn += 1
            self._shadow_keys[first] = (key, count)
        return ShadowMaps(layout, self._atlas.texture, drawn)

    @property
    def failed(self) -> bool:
        """Whether a program failed to compile in this context (moderngl then
        leaves a stray object behind, so the context must not be pooled)."""
        return self.drawer.programs.failed

    def release(self) -> None:
        self.drawer.release()
        if self._atlas is not None:
            self._atlas.release()
            self._atlas = None
        self._shadow_keys = {}
