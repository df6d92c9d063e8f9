"""Shader variant keys: which program draws an object, as typed, frozen data.

A variant key names its program's stages (shader files) and turns its fields into
the ``#define`` block the shaders are compiled with (:meth:`defines`); the GL layer's
program library caches one program per key. Features are compiled in rather than
branched on at run time, so a program does only the work its materials need.
Symbolic values (``SHADING_PHONG``) are the names the shaders define
(``shaders/include/material.glsl``), so no Python ordering has to match them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..scene.light import MAX_LIGHTS
from ..scene.material import ILLUMINATIONS, SHADINGS

TEXTURE_MODES = ("none", "sampled", "mirrored")  # mirrored: mirrored repeat, folded in the shader


def _symbol(prefix: str, word: str) -> str:
    return f"{prefix}_{word.upper().replace('-', '_')}"


@dataclass(frozen=True)
class MeshVariant:
    """The lit colour program of ``shaders/mesh.{vert,frag}``."""

    shading: str = "phong"
    illumination: str = "blinn-phong"
    texture: str = "none"
    vertex_colors: bool = False
    spot: bool = False
    srgb: bool = False
    shadows: bool = False

    stages: ClassVar[dict] = {"vertex": "mesh.vert", "fragment": "mesh.frag"}

    def __post_init__(self):
        assert self.shading in SHADINGS and self.illumination in ILLUMINATIONS and self.texture in TEXTURE_MODES

    def defines(self) -> dict:
        return {
            "MAX_LIGHTS": MAX_LIGHTS,
            "SHADING": _symbol("SHADING", self.shading),
            "ILLUMINATION": _symbol("ILLUMINATION", self.illumination),
            "HAS_TEXTURE": _symbol("TEXTURE", self.texture),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
            "HAS_SHADOWS": int(self.shadows),
        }

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (a spot light added or removed) never has to compile a program."""
        from dataclasses import replace

        return (replace(self, spot=not self.spot),)


@dataclass(frozen=True)
class DepthVariant:
    """Exact eye-space depth (``shaders/depth.{vert,frag}``): position only."""

    stages: ClassVar[dict] = {"vertex": "depth.vert", "fragment": "depth.frag"}

    def defines(self) -> dict:
        return {}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class ShadowVariant:
    """A shadow map's depth (``shaders/shadow.{vert,frag}``): position only."""

    stages: ClassVar[dict] = {"vertex": "shadow.vert", "fragment": "shadow.frag"}

    def defines(self) -> dict:
        return {}

    def companions(self) -> tuple:
        return ()
