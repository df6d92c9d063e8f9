"""Shader variant keys: which program draws an object, as typed, frozen data.

A variant key names its program's stages (shader files) and turns its fields into
the ``#define`` block the shaders are compiled with (:meth:`defines`); the GL layer's
program library caches one program per key. ``companions()`` are compiled with it;
``instancing()`` is the key of the same program drawing many objects that share a
mesh in one instanced call (matrices and material per instance). Features are compiled in rather than
branched on at run time, so a program does only the work its materials need.
Symbolic values (``SHADING_PHONG``) are the names the shaders define
(``shaders/include/material.glsl``), so no Python ordering has to match them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from ..math.checks import choice
from ..scene.light import MAX_LIGHTS
from ..scene.material import ILLUMINATIONS, SHADINGS

TEXTURE_MODES = ("none", "sampled", "mirrored")  # mirrored: mirrored repeat, folded in the shader
# Light capacities a program is compiled for: a loop over an array the size of the
# scene's lights costs llvmpipe less than one over MAX_LIGHTS (about 10 % of a frame
# with 2 lights), and all of them are compiled together.
LIGHT_BUCKETS = (2, 8, MAX_LIGHTS)


def light_bucket(count: int) -> int:
    """The smallest light capacity that holds ``count`` lights."""
    return next(b for b in LIGHT_BUCKETS if b >= count)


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
    instanced: bool = False  # matrices and material per instance (one call for many objects)
    lights: int = MAX_LIGHTS  # the capacity of the light array (one of LIGHT_BUCKETS)
    shadows: bool = False  # shadow maps (shaders/include/shadows.glsl)

    stages: ClassVar[dict] = {"vertex": "mesh.vert", "fragment": "mesh.frag"}

    def __post_init__(self):
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        choice(self.texture, "texture", TEXTURE_MODES)
        choice(self.lights, "lights", LIGHT_BUCKETS)

    def defines(self) -> dict:
        return {
            "MAX_LIGHTS": self.lights,
            "SHADING": _symbol("SHADING", self.shading),
            "ILLUMINATION": _symbol("ILLUMINATION", self.illumination),
            "HAS_TEXTURE": _symbol("TEXTURE", self.texture),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
            "INSTANCED": int(self.instanced),
            "HAS_SHADOWS": int(self.shadows),
        }

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (more or fewer, a spot light added or removed) never has to compile a
        program: every light capacity, with and without spot-light code."""
        return tuple(replace(self, lights=b, spot=spot) for b in LIGHT_BUCKETS for spot in (False, True)
                     if (b, spot) != (self.lights, self.spot))

    def instancing(self) -> "MeshVariant":
        """The same program drawing many objects in one instanced call."""
        return replace(self, instanced=True)


@dataclass(frozen=True)
class DepthVariant:
    """Exact eye-space depth (``shaders/depth.{vert,frag}``): position only."""

    instanced: bool = False

    stages: ClassVar[dict] = {"vertex": "depth.vert", "fragment": "depth.frag"}

    def defines(self) -> dict:
        return {"INSTANCED": int(self.instanced)}

    def companions(self) -> tuple:
        return ()

    def instancing(self) -> "DepthVariant":
        return replace(self, instanced=True)


@dataclass(frozen=True)
class ShadowVariant:
    """A shadow map's depth (``shaders/shadow.{vert,frag}``): position only."""

    instanced: bool = False

    stages: ClassVar[dict] = {"vertex": "shadow.vert", "fragment": "shadow.frag"}

    def defines(self) -> dict:
        return {"INSTANCED": int(self.instanced)}

    def companions(self) -> tuple:
        return ()

    def instancing(self) -> "ShadowVariant":
        return replace(self, instanced=True)
