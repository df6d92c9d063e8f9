"""Shader variant keys: which program draws an object, as typed, frozen data.

A variant key names its program's stages (shader files) and turns its fields into
the ``#define`` block the shaders are compiled with (:meth:`defines`); the GL layer's
program library caches one program per key. Features are compiled in rather than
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
from ..scene.pbr_material import ALPHA_MODES, PbrMaterial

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

    stages: ClassVar[dict] = {"vertex": "mesh.vert", "fragment": "mesh.frag"}

    def __post_init__(self):
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        choice(self.texture, "texture", TEXTURE_MODES)

    def defines(self) -> dict:
        return {
            "MAX_LIGHTS": MAX_LIGHTS,
            "SHADING": _symbol("SHADING", self.shading),
            "ILLUMINATION": _symbol("ILLUMINATION", self.illumination),
            "HAS_TEXTURE": _symbol("TEXTURE", self.texture),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
        }

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (a spot light added or removed) never has to compile a program."""
        return (replace(self, spot=not self.spot),)


@dataclass(frozen=True)
class PbrVariant:
    """The glTF metallic-roughness program of ``shaders/pbr.{vert,frag}``: which
    maps, vertex data and alpha mode it compiles in (always per-fragment)."""

    maps: frozenset = frozenset()  # slots of PbrMaterial.TEXTURES that are sampled
    tangents: bool = False  # the mesh's tangents; else a frame from screen derivatives
    texcoords1: bool = False
    vertex_colors: bool = False
    alpha_mode: str = "opaque"
    spot: bool = False
    srgb: bool = False
    environment: bool = False  # image-based ambient light

    stages: ClassVar[dict] = {"vertex": "pbr.vert", "fragment": "pbr.frag"}

    def __post_init__(self):
        for slot in self.maps:
            choice(slot, "maps", PbrMaterial.TEXTURES)
        choice(self.alpha_mode, "alpha_mode", ALPHA_MODES)

    @classmethod
    def of(cls, material, mesh, any_spot: bool, srgb: bool, environment: bool = False) -> "PbrVariant":
        """The variant that draws ``material`` on ``mesh`` (which tells
        ``has_texcoords``, ``has_texcoords1``, ``has_tangents``, ``has_colors``):
        a map whose texture-coordinate set the mesh lacks is left out."""
        sets = (mesh.has_texcoords, getattr(mesh, "has_texcoords1", False))
        maps = frozenset(slot for slot, t in material.textures() if sets[t.texcoord])
        return cls(maps, "normal_texture" in maps and getattr(mesh, "has_tangents", False),
                   any(getattr(material, s).texcoord == 1 for s in maps), mesh.has_colors,
                   material.alpha_mode, any_spot, srgb, environment)

    def defines(self) -> dict:
        flags = {f"HAS_{slot.upper().replace('_TEXTURE', '_MAP')}": int(slot in self.maps)
                 for slot in PbrMaterial.TEXTURES}
        return {
            "MAX_LIGHTS": MAX_LIGHTS,
            **flags,
            "HAS_TANGENTS": int(self.tangents),
            "HAS_TEXCOORD1": int(self.texcoords1),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "ALPHA_MODE": _symbol("ALPHA", self.alpha_mode),
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
            "HAS_ENVIRONMENT": int(self.environment),
        }

    def companions(self) -> tuple["PbrVariant", ...]:
        return (replace(self, spot=not self.spot),)


@dataclass(frozen=True)
class BackgroundVariant:
    """The environment drawn behind the scene (``shaders/background.{vert,frag}``)."""

    srgb: bool = False

    stages: ClassVar[dict] = {"vertex": "background.vert", "fragment": "background.frag"}

    def defines(self) -> dict:
        return {"OUTPUT_SRGB": int(self.srgb)}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class DepthVariant:
    """Exact eye-space depth (``shaders/depth.{vert,frag}``): position only."""

    stages: ClassVar[dict] = {"vertex": "depth.vert", "fragment": "depth.frag"}

    def defines(self) -> dict:
        return {}

    def companions(self) -> tuple:
        return ()
