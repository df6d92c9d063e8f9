"""Render passes as objects: what one drawing of a frame needs and which program
variant draws each object. The GL layer's :class:`~renderer.gl.draw.SceneDrawer`
executes a pass; a new pass (shadow, id, post) is a new class here with its own
variant key (:mod:`renderer.render.variants`) and, where it needs one, its own
target (:mod:`renderer.gl.targets`).

A pass says:

* ``uses_lights``: the lights' uniform block is written and bound;
* ``uses_normals``: normal matrices are computed and set;
* ``uses_materials``: material uniforms and textures are set per object;
* ``wireframe``: polygons are drawn as lines (for every object; a material's own
  ``wireframe`` adds to it);
* ``ids``: ``None``, or one integer per drawable of the frame, the ``object_id``
  uniform of each (per instance, in instanced calls);
* ``instancing``: objects that share a mesh and a program may be drawn in one
  instanced call (their variant's ``instancing()``), with matrices, and materials
  where ``uses_materials``, per instance;
* :meth:`variant` ``(material, mesh, any_spot, light_count)``: the key of the
  program that draws one object (``mesh`` tells ``has_texcoords``,
  ``has_colors``, ``is_points``, ``has_triangles`` and ``patches``), or ``None``
  to leave the object out; a variant whose ``instanceable`` is False draws one
  object a call;
* ``uniforms`` (optional): values set once per program and frame;
* ``edge_color`` (optional): the edges' colour of materials that give none;
* ``depth_bias`` (optional): (factor, units) of a slope-scaled depth offset
  (glPolygonOffset), as the shadow pass draws;
* ``shadows`` (optional): the frame's shadow maps (an object with ``block``, the
  Shadows uniform block's bytes, and ``texture``, the atlas), bound for every program.

Every pass draws points with their material's size and shape and lines with its
width (the drawer sets the sizes; the variant compiles the shape in), so that all
the outputs of one frame cover the same pixels.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from ..errors import ArgumentError
from ..math.checks import choice, number
from .options import RenderOptions
from .material_kinds import PackedMaterial, kind_of, round_points
from .variants import (BackgroundVariant, DepthVariant, GeometryVariant, MeshVariant, NormalsVariant, OutputFeatures,
                       PbrVariant, SurfaceDataVariant, light_bucket)

NORMAL_LINES = ("vertex", "face")

_DEPTH = {False: DepthVariant(), True: DepthVariant(round_points=True)}
_GEOMETRY = {False: GeometryVariant(), True: GeometryVariant(round_points=True)}
_DEPTH_PATCHES = DepthVariant(patches=True)
_GEOMETRY_PATCHES = GeometryVariant(patches=True)


@dataclass(frozen=True)
class ColorPass:
    """The lit colour image, with the options of the frame (shading and
    illumination overrides, sRGB output, wireframe)."""

    options: RenderOptions = field(default_factory=RenderOptions)
    environment: bool = False  # the frame has an Environment: PbrMaterial surfaces are lit by it
    shadows: object = field(default=None, compare=False)  # the frame's FrameShadows, or None

    uses_lights = True
    uses_normals = True
    uses_materials = True
    ids = None
    instancing = True
    edge_color = (0.0, 0.0, 0.0)  # of the edges the edges option draws on materials without their own

    @property
    def wireframe(self) -> bool:
        return self.options.wireframe

    def variant(self, material, mesh, any_spot: bool, light_count: int) -> MeshVariant | PbrVariant:
        o = self.options
        output = OutputFeatures(srgb=o.srgb, hdr=o.hdr, shadows=self.shadows is not None,
                                lights=light_bucket(light_count), spot=any_spot, edges=o.edges)
        return kind_of(material).color_variant(material, mesh, output, o, self.environment)

    @staticmethod
    def packed(material, variant, mesh) -> PackedMaterial:
        """The material's uniform data and texture slots for its variant."""
        return kind_of(material).packed(material, variant)

    def background_variant(self) -> BackgroundVariant:
        """The program that draws the frame's environment behind the scene."""
        return BackgroundVariant(self.options.srgb)


class _UnlitPass:
    """A pass that draws no lights and no materials, only geometry, with the
    program of the object's point shape (``_VARIANTS``); a material whose kind
    alpha-tests or blends (:meth:`MaterialKind.coverage`) is drawn by a variant
    that keeps the fragments the colour pass shows, so every output covers the same
    pixels."""

    uses_lights = False
    uses_materials = False
    instancing = True
    _VARIANTS: ClassVar[dict]
    #: None: a blended surface covers wherever it shows; a number: where its alpha
    #: reaches it (shadow maps hold no partial shadows)
    BLEND_CUTOFF: ClassVar[float | None] = None

    def variant(self, material, mesh, any_spot: bool, light_count: int):
        if _patches(mesh):
            plain = _DEPTH_PATCHES if self._VARIANTS is _DEPTH else _GEOMETRY_PATCHES
        else:
            plain = self._VARIANTS[round_points(material, mesh)]
        program = getattr(material, "shader", None)
        moving = tuple((stage, path) for stage, path in program.key()[0] if stage != "fragment") if program else ()
        if moving:  # a user's vertex stages place the surface: they do so in every output
            plain = replace(plain, user=moving, user_defines=program.key()[1])
        coverage = self._coverage(material, mesh)
        if not coverage.tested:
            return plain
        return replace(plain, coverage=coverage.mode, coverage_map=coverage.texture is not None,
                       coverage_texcoord1=coverage.texture is not None and coverage.texture.texcoord == 1,
                       vertex_alpha=coverage.vertex_alpha)

    def _coverage(self, material, mesh):
        """The kind's coverage of ``material`` on ``mesh``, a blended one taken as a
        mask at BLEND_CUTOFF where this pass has one."""
        c = kind_of(material).coverage(material, mesh)
        if c.mode == "blend" and self.BLEND_CUTOFF is not None:
            c = replace(c, mode="mask", cutoff=self.BLEND_CUTOFF)
        return c

    def packed(self, material, variant, mesh) -> PackedMaterial | None:
        """The coverage uniforms of an alpha-tested variant, the material of a user's
        vertex stages (which may read it); None for the others."""
        if getattr(variant, "user", ()):
            return kind_of(material).packed(material, None)
        if getattr(variant, "coverage", "opaque") == "opaque":
            return None
        c = self._coverage(material, mesh)
        mirrored = (0.0, 0.0)
        samplers = ()
        if c.texture is not None:
            t = c.texture.texture
            mirrored = (float(t.wrap_s == "mirrored-repeat"), float(t.wrap_t == "mirrored-repeat"))
            samplers = (("coverage_map", t),)
        data = np.array([c.factor, c.cutoff, *mirrored], np.float32).tobytes()
        return PackedMaterial("coverage_data", data, None, samplers)


@dataclass(frozen=True)
class DepthPass(_UnlitPass):
    """Exact eye-space depth (``-z_eye``) into a float target (normal matrices only
    for the variants that need them: a user's vertex stage, which may move vertices
    along normals)."""

    wireframe: bool = False

    uses_normals = False
    ids = None
    _VARIANTS = _DEPTH


@dataclass(frozen=True)
class ShadowPass(DepthPass):
    """A light's shadow map: the depth buffer seen from the light (the frame's
    view and projection are the light's; the depth program's colour output has no
    target), drawn with a slope-scaled depth offset so that a lit surface is not
    found behind itself. A blended surface casts a shadow where its alpha is at
    least a half (a map holds no partial shadow; the ray tracer attenuates its
    shadow rays by the coverage instead)."""

    depth_bias = (2.0, 4.0)
    BLEND_CUTOFF = 0.5


@dataclass(frozen=True)
class GeometryPass(_UnlitPass):
    """The exact per-pixel outputs of a frame in one drawing, single-sampled into
    the targets of :class:`~renderer.gl.targets.GeometryTarget`: unit eye-space
    normals, eye-space depth, distance along the ray and, from ``ids`` (one per
    drawable), instance ids."""

    ids: tuple = ()
    wireframe: bool = False

    uses_normals = True
    _VARIANTS = _GEOMETRY


def normal_length_for(scene) -> float:
    """The default length of normal lines: a 20th of the scene's bounding-box
    diagonal (1 for a scene without geometry)."""
    bounds = scene.bounds() if hasattr(scene, "bounds") else None
    if bounds is None:
        return 1.0
    return float(((bounds[1] - bounds[0]) ** 2).sum() ** 0.5) / 20.0 or 1.0


def _patches(mesh) -> bool:
    return getattr(mesh, "patches", False)


class _SurfacePass:
    """A pass after our vertex (or tessellation) stages with Phong shading's
    outputs: normals, no lights, no materials, one object a call."""

    uses_lights = False
    uses_normals = True
    uses_materials = False
    wireframe = False
    ids = None
    instancing = False


@dataclass(frozen=True)
class NormalsPass(_SurfacePass):
    """Normals as short lines over what the colour pass drew (depth tested): one
    per vertex (``per="vertex"``) or one per face from its centroid (``"face"``),
    ``length`` long in eye-space units, in ``color``. Objects without triangles are
    left out."""

    per: str = "vertex"
    length: float = 0.1
    color: tuple = (1.0, 1.0, 0.0)

    def __post_init__(self):
        choice(self.per, "normal_lines", NORMAL_LINES)
        length = number(self.length, "normal_length", "a positive number")
        if length <= 0:
            raise ArgumentError(f"normal_length must be a positive number, got {length}")
        object.__setattr__(self, "length", length)

    @property
    def uniforms(self) -> dict:
        return {"normal_length": self.length, "normal_color": tuple(self.color)}

    def variant(self, material, mesh, any_spot: bool, light_count: int):
        if not (getattr(mesh, "has_triangles", True) or _patches(mesh)):
            return None
        return NormalsVariant(_patches(mesh), self.per == "face")


@dataclass(frozen=True)
class SurfaceDataPass(_SurfacePass):
    """Eye-space unit normals (RGB) and depth ``-z_eye`` (A) into a float target,
    for the passes over the image that look at the surfaces (outlines)."""

    def variant(self, material, mesh, any_spot: bool, light_count: int) -> SurfaceDataVariant:
        return SurfaceDataVariant(_patches(mesh))
