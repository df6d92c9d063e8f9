"""Render to texture, as plain data: the image of a camera used as a texture.

A :class:`RenderTexture` is a :class:`~renderer.scene.texture.Texture` whose image is
drawn, before every frame that shows it, from its own camera: of its own scene, or
of the scene being rendered (a monitor showing a second camera's view; a mirror,
done by a camera reflected in the mirror's plane, with ``uv_scale=(-1, 1)`` on the
mirror's material to flip it). Objects textured with a render texture are left out
of that texture's own image (they would sample what is being drawn).
"""

from __future__ import annotations

import weakref

from ..errors import ArgumentTypeError, TextureError
from .camera import Camera
from .texture import Texture, check_sampling


class RenderTexture(Texture):
    """``RenderTexture(camera, width, height, scene=None, filter="linear",
    wrap="clamp-to-edge")``: a ``width`` x ``height`` image drawn from ``camera``
    (of ``scene``, or of the scene being rendered when ``None``), single-sampled,
    linear colour; mipmapped after each drawing where the filter uses mipmaps."""

    live: "weakref.WeakSet[RenderTexture]" = weakref.WeakSet()  # every one not yet collected

    def __init__(self, camera: Camera, width: int = 256, height: int = 256, scene=None, *,
                 filter: str = "linear", wrap: str = "clamp-to-edge", name: str | None = None):
        from .graph import Scene

        if not isinstance(camera, Camera):
            raise ArgumentTypeError(f"camera must be a renderer.Camera, got {type(camera).__name__}")
        if scene is not None and not isinstance(scene, Scene):
            raise ArgumentTypeError(f"scene must be a renderer.Scene or None, got {type(scene).__name__}")
        for label, value in (("width", width), ("height", height)):
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 16384:
                raise TextureError(f"{label} must be a whole number of pixels, 1 to 16384, got {value!r}")
        self.filter, (self.wrap_s, self.wrap_t) = check_sampling(filter, wrap)  # along u and along v
        self.wrap = self.wrap_s if self.wrap_s == self.wrap_t else (self.wrap_s, self.wrap_t)
        self.camera = camera
        self.scene = scene
        self.size = (width, height)
        RenderTexture.live.add(self)
        self.downscale = False
        self.anisotropy = None
        self.path = None
        self.name = name
        self.image = None  # drawn on the GPU, never on the CPU side
        self.srgb = False
        self.levels = None

    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    def __repr__(self) -> str:
        return f"<RenderTexture {self.name or ''} {self.width}x{self.height} {self.filter} {self.wrap}>"
