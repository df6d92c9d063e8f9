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
  draws one object (``mesh`` tells ``has_texcoords`` and ``has_colors``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .options import RenderOptions
from ..scene.pbr_material import PbrMaterial
from .variants import BackgroundVariant, DepthVariant, MeshVariant, PbrVariant

_DEPTH = DepthVariant()


@dataclass(frozen=True)
class ColorPass:
    """The lit colour image, with the options of the frame (shading and
    illumination overrides, sRGB output, wireframe)."""

    options: RenderOptions = field(default_factory=RenderOptions)
    environment: bool = False  # the frame has an Environment: PbrMaterial surfaces are lit by it

    uses_lights = True
    uses_normals = True
    uses_materials = True

    @property
    def wireframe(self) -> bool:
        return self.options.wireframe

    def variant(self, material, mesh, any_spot: bool) -> MeshVariant | PbrVariant:
        if isinstance(material, PbrMaterial):
            return PbrVariant.of(material, mesh, any_spot, self.options.srgb, self.environment)
        texture = "none"
        if material.texture is not None and mesh.has_texcoords:
            texture = "mirrored" if material.texture.wrap == "mirrored-repeat" else "sampled"
        o = self.options
        return MeshVariant(o.shading or material.shading, o.illumination or material.illumination, texture,
                           mesh.has_colors, any_spot, o.srgb)


    def background_variant(self) -> BackgroundVariant:
        """The program that draws the frame's environment behind the scene."""
        return BackgroundVariant(self.options.srgb)


@dataclass(frozen=True)
class DepthPass:
    """Exact eye-space depth (``-z_eye``) into a float target."""

    uses_lights = False
    uses_normals = False
    uses_materials = False
    wireframe = False

    def variant(self, material, mesh, any_spot: bool) -> DepthVariant:
        return _DEPTH
