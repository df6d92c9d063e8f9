"""What the ray tracer cannot draw of a frame: its capability list
(:class:`~renderer.render.methods.Unsupported` items, each with where it was met).

The list is made of the material kinds' own (:meth:`MaterialKind.untraced
<renderer.render.material_kinds.MaterialKind.untraced>`, per node, for every object
of the scene: those out of view are seen in mirrors and cast shadows), the scene's
fields (more distinct material textures than a trace binds) and the render options. Empty: the ray tracer draws the frame as the
rasterizer's reference says it should (up to what is the ray tracer's own: shadows,
mirror reflections)."""

from __future__ import annotations

from ...gl.compute import MAX_TRACED_TEXTURES
from ..material_kinds import kind_of
from ..methods import Unsupported, node_label
from .buffers import traced_textures

#: Render options (``render()`` keywords) that only the rasterizer draws, with what
#: each is called in messages.
RASTER_OPTIONS = {
    "outputs": "outputs (depth, normals, ids: the rasterizer's)",
    "post": "post (passes over the image)",
    "edges": "edges",
    "normal_lines": "normal_lines",
    "wireframe": "wireframe",
    "shading": "shading override (the ray tracer shades per pixel)",
    "shadows_off": "shadows=False (the ray tracer always traces shadows)",
    "aperture": "camera aperture (depth of field: the ray tracer traces one ray per pixel through a pinhole)",
}


def unsupported(drawables, scene=None, options=()) -> list[Unsupported]:
    """The ray tracer's list for a frame: ``drawables`` (every object of the scene),
    ``scene`` (its fields) and ``options`` (names of :data:`RASTER_OPTIONS` that the
    render asks for)."""
    out = [Unsupported(RASTER_OPTIONS[name], "render option") for name in options]
    textures = {id(t) for d in drawables for t in traced_textures(d.material)}
    if len(textures) > MAX_TRACED_TEXTURES:
        out.append(Unsupported(f"more than {MAX_TRACED_TEXTURES} material textures ({len(textures)})", "the scene"))
    for k, d in enumerate(drawables):
        for feature in kind_of(d.material).untraced(d.material, d.mesh):
            out.append(Unsupported(feature, node_label(d, k)))
    return out
