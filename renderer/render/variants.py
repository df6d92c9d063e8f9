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

from ..math.checks import choice
from ..scene.light import MAX_LIGHTS
from ..scene.material import ILLUMINATIONS, SHADINGS

TEXTURE_MODES = ("none", "sampled", "mirrored")  # mirrored: mirrored repeat, folded in the shader


def _symbol(prefix: str, word: str) -> str:
    return f"{prefix}_{word.upper().replace('-', '_')}"


#: The stages that draw a patch mesh (bicubic Bezier patches tessellated on the GPU).
PATCH_STAGES = {"vertex": "bezier.vert", "tess_control": "bezier.tesc", "tess_evaluation": "bezier.tese"}
#: Our geometry stage between the vertex (or tessellation) stages and mesh.frag:
#: edges drawn over the surface, and face normals.
SURFACE_GEOMETRY = "surface.geom"


def _vertex_stages(patches: bool) -> dict:
    return dict(PATCH_STAGES) if patches else {"vertex": "mesh.vert"}


@dataclass(frozen=True)
class MeshVariant:
    """The lit colour program of ``shaders/mesh.{vert,frag}``; for patch meshes
    (``patches``) the vertex stage is ``bezier.{vert,tesc,tese}``; with ``edges`` or
    ``face_normals`` our geometry stage ``surface.geom`` sits before the fragment
    stage; ``user`` gives (stage, file) pairs of a user's own program that replace
    ours, compiled with ``user_defines`` on top and, where ``texcoords``, the
    mesh's texture coordinates handed on (``HAS_TEXCOORDS``)."""

    shading: str = "phong"
    illumination: str = "blinn-phong"
    texture: str = "none"
    vertex_colors: bool = False
    spot: bool = False
    srgb: bool = False
    patches: bool = False
    edges: bool = False
    face_normals: bool = False
    user: tuple = ()
    user_defines: tuple = ()
    texcoords: bool = False
    hdr: bool = False

    def __post_init__(self):
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        choice(self.texture, "texture", TEXTURE_MODES)

    @property
    def our_geometry(self) -> bool:
        """Whether our geometry stage runs (a user's geometry shader replaces it)."""
        return (self.edges or self.face_normals) and "geometry" not in dict(self.user)

    @property
    def stages(self) -> dict:
        stages = _vertex_stages(self.patches)
        if self.edges or self.face_normals:
            stages["geometry"] = SURFACE_GEOMETRY
        stages["fragment"] = "mesh.frag"
        stages.update(dict(self.user))
        return stages

    def defines(self) -> dict:
        return {
            "MAX_LIGHTS": MAX_LIGHTS,
            "SHADING": _symbol("SHADING", self.shading),
            "ILLUMINATION": _symbol("ILLUMINATION", self.illumination),
            "HAS_TEXTURE": _symbol("TEXTURE", self.texture),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
            **self._feature_defines(),
        }

    def _feature_defines(self) -> dict:
        defines = {}
        if self.our_geometry:
            defines.update(HAS_GEOMETRY=1, HAS_EDGES=int(self.edges), FACE_NORMALS=int(self.face_normals))
        if self.texcoords:
            defines["HAS_TEXCOORDS"] = 1
        if self.hdr:
            defines["OUTPUT_HDR"] = 1
        if self.user:
            defines["USER_PROGRAM"] = 1
            defines.update(dict(self.user_defines))
        return defines

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (a spot light added or removed) never has to compile a program."""
        return (replace(self, spot=not self.spot),)


@dataclass(frozen=True)
class DepthVariant:
    """Exact eye-space depth (``shaders/depth.{vert,frag}``): position only; patch
    meshes are tessellated by ``bezier.{vert,tesc,tese}`` first."""

    patches: bool = False

    @property
    def stages(self) -> dict:
        if self.patches:
            return {**PATCH_STAGES, "fragment": "depth.frag"}
        return {"vertex": "depth.vert", "fragment": "depth.frag"}

    def defines(self) -> dict:
        return {"DEPTH_ONLY": 1} if self.patches else {}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class NormalsVariant:
    """Normals drawn as short lines (``shaders/normals.{geom,frag}`` after our
    vertex or tessellation stages with Phong shading's outputs): one per vertex,
    or one per face from its centroid (``per_face``)."""

    per_face: bool = False
    patches: bool = False

    @property
    def stages(self) -> dict:
        return {**_vertex_stages(self.patches), "geometry": "normals.geom", "fragment": "normals.frag"}

    def defines(self) -> dict:
        return {"MAX_LIGHTS": MAX_LIGHTS, "SHADING": "SHADING_PHONG", "NORMALS_PER_FACE": int(self.per_face)}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class SurfaceDataVariant:
    """Eye-space unit normal and depth per pixel, for passes over the image
    (``shaders/post_surface.frag``: RGB the normal, A the depth ``-z_eye``)."""

    patches: bool = False

    @property
    def stages(self) -> dict:
        return {**_vertex_stages(self.patches), "fragment": "post_surface.frag"}

    def defines(self) -> dict:
        return {"MAX_LIGHTS": MAX_LIGHTS, "SHADING": "SHADING_PHONG"}

    def companions(self) -> tuple:
        return ()
