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
from ..scene.pbr_material import ALPHA_MODES, PbrMaterial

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
    unlit: bool = False  # no lighting: vertex or diffuse colour (compiled with flat or Gouraud shading)
    round_points: bool = False  # points are discs (shaders/include/points.glsl)

    stages: ClassVar[dict] = {"vertex": "mesh.vert", "fragment": "mesh.frag"}

    def __post_init__(self):
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        choice(self.texture, "texture", TEXTURE_MODES)
        choice(self.lights, "lights", LIGHT_BUCKETS)
        assert not (self.unlit and self.shading == "phong")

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
            "UNLIT": int(self.unlit),
            "ROUND_POINTS": int(self.round_points),
        }

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (more or fewer, a spot light added or removed) never has to compile a
        program: every light capacity, with and without spot-light code (none for
        an unlit one, which no light changes)."""
        if self.unlit:
            return ()
        return tuple(replace(self, lights=b, spot=spot) for b in LIGHT_BUCKETS for spot in (False, True)
                     if (b, spot) != (self.lights, self.spot))

    def instancing(self) -> "MeshVariant":
        """The same program drawing many objects in one instanced call."""
        return replace(self, instanced=True)


@dataclass(frozen=True)
class PbrVariant:
    """The glTF metallic-roughness program of ``shaders/pbr.{vert,frag}``: which
    maps, vertex data and alpha mode it compiles in (always per-fragment). Never
    instanced (``instanceable``): each object sets its own material uniforms."""

    maps: frozenset = frozenset()  # slots of PbrMaterial.TEXTURES that are sampled
    tangents: bool = False  # the mesh's tangents; else a frame from screen derivatives
    texcoords1: bool = False
    vertex_colors: bool = False
    alpha_mode: str = "opaque"
    spot: bool = False
    srgb: bool = False
    environment: bool = False  # image-based ambient light
    lights: int = MAX_LIGHTS  # the capacity of the light array (one of LIGHT_BUCKETS)

    stages: ClassVar[dict] = {"vertex": "pbr.vert", "fragment": "pbr.frag"}
    instanceable: ClassVar[bool] = False

    def __post_init__(self):
        for slot in self.maps:
            choice(slot, "maps", PbrMaterial.TEXTURES)
        choice(self.alpha_mode, "alpha_mode", ALPHA_MODES)
        choice(self.lights, "lights", LIGHT_BUCKETS)

    @classmethod
    def of(cls, material, mesh, any_spot: bool, srgb: bool, environment: bool = False,
           light_count: int = MAX_LIGHTS) -> "PbrVariant":
        """The variant that draws ``material`` on ``mesh`` (which tells
        ``has_texcoords``, ``has_texcoords1``, ``has_tangents``, ``has_colors``):
        a map whose texture-coordinate set the mesh lacks is left out."""
        sets = (mesh.has_texcoords, getattr(mesh, "has_texcoords1", False))
        maps = frozenset(slot for slot, t in material.textures() if sets[t.texcoord])
        return cls(maps, "normal_texture" in maps and getattr(mesh, "has_tangents", False),
                   any(getattr(material, s).texcoord == 1 for s in maps), mesh.has_colors,
                   material.alpha_mode, any_spot, srgb, environment, light_bucket(light_count))

    def defines(self) -> dict:
        flags = {f"HAS_{slot.upper().replace('_TEXTURE', '_MAP')}": int(slot in self.maps)
                 for slot in PbrMaterial.TEXTURES}
        return {
            "MAX_LIGHTS": self.lights,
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
        """Every light capacity, with and without spot-light code (as MeshVariant's)."""
        return tuple(replace(self, lights=b, spot=spot) for b in LIGHT_BUCKETS for spot in (False, True)
                     if (b, spot) != (self.lights, self.spot))

    def instancing(self) -> "PbrVariant":
        return self  # never batched: see instanceable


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
class _ShapeOnlyVariant:
    """A program whose only features are the point shape and instancing
    (position-only passes)."""

    round_points: bool = False
    instanced: bool = False

    def defines(self) -> dict:
        return {"ROUND_POINTS": int(self.round_points), "INSTANCED": int(self.instanced)}

    def companions(self) -> tuple:
        return ()

    def instancing(self):
        return replace(self, instanced=True)


@dataclass(frozen=True)
class DepthVariant(_ShapeOnlyVariant):
    """Exact eye-space depth (``shaders/depth.{vert,frag}``): position only."""

    stages: ClassVar[dict] = {"vertex": "depth.vert", "fragment": "depth.frag"}


@dataclass(frozen=True)
class GeometryVariant(_ShapeOnlyVariant):
    """The exact per-pixel outputs (``shaders/gbuffer.{vert,frag}``): unit normal,
    depth, distance along the ray and instance id, into three targets at once;
    instanced, the id comes per instance with the matrices."""

    stages: ClassVar[dict] = {"vertex": "gbuffer.vert", "fragment": "gbuffer.frag"}
