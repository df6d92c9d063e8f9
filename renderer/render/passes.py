"""Render passes as objects: what one drawing of a frame needs and which program
variant draws each object. The GL layer's :class:`~renderer.gl.draw.SceneDrawer`
executes a pass; a new pass (shadow, id, post) is a new class here with its own
variant key (:mod:`renderer.render.variants`) and, where it needs one, its own
target (:mod:`renderer.gl.targets`).

A pass says:

* ``uses_lights``: the lights' uniform block is written and bound;
* ``uses_normals``: normal matrices are computed and set;
* ``uses_materials``: material uniforms and textures are set per object;
* ``wireframe``: polygons are drawn as lines;
* :meth:`variant` ``(material, mesh, any_spot)``: the key of the program that
  draws one object (``mesh`` tells ``has_texcoords``, ``has_colors``,
  ``has_triangles`` and ``patches``), or ``None`` to leave the object out;
* ``uniforms`` (optional): values set once per program and frame;
* ``edge_color`` (optional): the edges' colour of materials that give none.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .options import RenderOptions
from ..errors import ArgumentError
from ..math.checks import choice, number
from .variants import DepthVariant, MeshVariant, NormalsVariant, SurfaceDataVariant

_DEPTH = DepthVariant()
_DEPTH_PATCHES = DepthVariant(patches=True)
NORMAL_LINES = ("vertex", "face")


@dataclass(frozen=True)
class ColorPass:
    """The lit colour image, with the options of the frame (shading and
    illumination overrides, sRGB output, wireframe)."""

    options: RenderOptions = field(default_factory=RenderOptions)

    uses_lights = True
    uses_normals = True
    uses_materials = True
    edge_color = (0.0, 0.0, 0.0)  # of the edges the edges option draws on materials without their own

    @property
    def wireframe(self) -> bool:
        return self.options.wireframe

    def variant(self, material, mesh, any_spot: bool) -> MeshVariant:
        texture = "none"
        if material.texture is not None and mesh.has_texcoords:
            texture = "mirrored" if material.texture.wrap == "mirrored-repeat" else "sampled"
        o = self.options
        surface = getattr(mesh, "has_triangles", True) or getattr(mesh, "patches", False)
        edges = surface and (getattr(material, "edges", None) is not None or o.edges)
        face_normals = surface and getattr(material, "face_normals", False)
        program = getattr(material, "shader", None)
        shading = o.shading or material.shading
        if program is not None or face_normals:
            shading = "phong"  # a user's program, and face normals, get the Phong interface
        user, user_defines = program.key() if program is not None else ((), ())
        return MeshVariant(shading, o.illumination or material.illumination, texture,
                           mesh.has_colors, any_spot, o.srgb, getattr(mesh, "patches", False), edges, face_normals,
                           user, user_defines, program is not None and mesh.has_texcoords, o.hdr)


@dataclass(frozen=True)
class DepthPass:
    """Exact eye-space depth (``-z_eye``) into a float target."""

    uses_lights = False
    uses_normals = False
    uses_materials = False
    wireframe = False

    def variant(self, material, mesh, any_spot: bool) -> DepthVariant:
        return _DEPTH_PATCHES if _patches(mesh) else _DEPTH


def normal_length_for(scene) -> float:
    """The default length of normal lines: a 20th of the scene's bounding-box
    diagonal (1 for a scene without geometry)."""
    bounds = scene.bounds() if hasattr(scene, "bounds") else None
    if bounds is None:
        return 1.0
    return float(((bounds[1] - bounds[0]) ** 2).sum() ** 0.5) / 20.0 or 1.0


def _patches(mesh) -> bool:
    return getattr(mesh, "patches", False)


@dataclass(frozen=True)
class NormalsPass:
    """Normals as short lines over what the colour pass drew (depth tested): one
    per vertex (``per="vertex"``) or one per face from its centroid (``"face"``),
    ``length`` long in eye-space units, in ``color``. Objects without triangles are
    left out."""

    per: str = "vertex"
    length: float = 0.1
    color: tuple = (1.0, 1.0, 0.0)

    uses_lights = False
    uses_normals = True
    uses_materials = False
    wireframe = False

    def __post_init__(self):
        choice(self.per, "normals", NORMAL_LINES)
        length = number(self.length, "normal_length", "a positive number")
        if length <= 0:
            raise ArgumentError(f"normal_length must be a positive number, got {length}")
        object.__setattr__(self, "length", length)

    @property
    def uniforms(self) -> dict:
        return {"normal_length": self.length, "normal_color": tuple(self.color)}

    def variant(self, material, mesh, any_spot: bool):
        if not (getattr(mesh, "has_triangles", True) or _patches(mesh)):
            return None
        return NormalsVariant(self.per == "face", _patches(mesh))


@dataclass(frozen=True)
class SurfaceDataPass:
    """Eye-space unit normals (RGB) and depth ``-z_eye`` (A) into a float target,
    for the passes over the image that look at the surfaces (outlines)."""

    uses_lights = False
    uses_normals = True
    uses_materials = False
    wireframe = False

    def variant(self, material, mesh, any_spot: bool) -> SurfaceDataVariant:
        return SurfaceDataVariant(_patches(mesh))
