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
* ``instancing``: objects that share a mesh and a program may be drawn in one
  instanced call (their variant's ``instancing()``), with matrices, and materials
  where ``uses_materials``, per instance;
* :meth:`variant` ``(material, mesh, any_spot, light_count)``: the key of the
  program that draws one object (``mesh`` tells ``has_texcoords`` and
  ``has_colors``);

and, where it needs them:

* ``depth_bias``: (factor, units) of a slope-scaled depth offset (glPolygonOffset);
* ``shadows``: the frame's shadow maps (an object with ``block``, the Shadows
  uniform block's bytes, and ``texture``, the atlas), bound for every program.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .options import RenderOptions
from .variants import DepthVariant, MeshVariant, ShadowVariant, light_bucket

_DEPTH = DepthVariant()
_SHADOW = ShadowVariant()


@dataclass(frozen=True)
class ColorPass:
    """The lit colour image, with the options of the frame (shading and
    illumination overrides, sRGB output, wireframe)."""

    options: RenderOptions = field(default_factory=RenderOptions)
    shadows: object = field(default=None, compare=False)  # FrameShadows of the frame, or None

    uses_lights = True
    uses_normals = True
    uses_materials = True
    instancing = True

    @property
    def wireframe(self) -> bool:
        return self.options.wireframe

    def variant(self, material, mesh, any_spot: bool, light_count: int) -> MeshVariant:
        texture = "none"
        if material.texture is not None and mesh.has_texcoords:
            texture = "mirrored" if material.texture.wrap == "mirrored-repeat" else "sampled"
        o = self.options
        return MeshVariant(o.shading or material.shading, o.illumination or material.illumination, texture,
                           mesh.has_colors, any_spot, o.srgb, lights=light_bucket(light_count),
                           shadows=self.shadows is not None)


@dataclass(frozen=True)
class DepthPass:
    """Exact eye-space depth (``-z_eye``) into a float target."""

    uses_lights = False
    uses_normals = False
    uses_materials = False
    wireframe = False
    instancing = True

    def variant(self, material, mesh, any_spot: bool, light_count: int) -> DepthVariant:
        return _DEPTH


@dataclass(frozen=True)
class ShadowPass:
    """A light's shadow map: depth seen from the light (the frame's view and
    projection are the light's), drawn with a slope-scaled depth offset so that a
    lit surface is not found behind itself."""

    uses_lights = False
    uses_normals = False
    uses_materials = False
    wireframe = False
    instancing = True
    depth_bias = (2.0, 4.0)

    def variant(self, material, mesh, any_spot: bool, light_count: int) -> ShadowVariant:
        return _SHADOW
