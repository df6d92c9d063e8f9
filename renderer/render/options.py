"""Options of one frame, as plain data: what a caller (the command line, the viewer,
a script) may change about how a scene is drawn without changing the scene."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ArgumentError
from ..scene.material import ILLUMINATIONS, SHADINGS

DEFAULT_SIZE = (640, 480)  # the image size when neither the caller nor the scene gives one


@dataclass(frozen=True)
class RenderOptions:
    """``shading`` and ``illumination`` replace every material's (``None``: each
    material's own); ``srgb`` encodes the output with the sRGB transfer function;
    ``wireframe`` draws polygons as their outlines; ``edges`` draws every
    triangle's edges over the shaded surface (one pass, a geometry shader)."""

    shading: str | None = None
    illumination: str | None = None
    srgb: bool = False
    wireframe: bool = False
    edges: bool = False
    hdr: bool = False  # colours neither clamped nor encoded: passes over the image follow

    def __post_init__(self):
        if self.shading is not None and self.shading not in SHADINGS:
            raise ArgumentError(f"shading must be one of {', '.join(SHADINGS)}, got {self.shading!r}")
        if self.illumination is not None and self.illumination not in ILLUMINATIONS:
            raise ArgumentError(f"illumination must be one of {', '.join(ILLUMINATIONS)}, got {self.illumination!r}")
        object.__setattr__(self, "srgb", bool(self.srgb))
        object.__setattr__(self, "wireframe", bool(self.wireframe))
        object.__setattr__(self, "edges", bool(self.edges))
        object.__setattr__(self, "hdr", bool(self.hdr))
