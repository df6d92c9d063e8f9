"""What the path tracer cannot draw of a frame (its capability list, as
:mod:`renderer.render.raytrace.capabilities` has the ray tracer's): the path tracer
traces the ray tracer's scene buffers, so the per-node list is the same (the
material kinds' ``untraced``, point and line meshes, too many textures); of the
render options, it draws every per-pixel output (the geometry outputs through the
rasterizer's geometry pass, at pixel centres) and refuses the rasterizer's others."""

from __future__ import annotations

from ..methods import Unsupported
from ..raytrace.capabilities import unsupported as traced_unsupported

#: Render options only the rasterizer draws, with what each is called in messages.
RASTER_OPTIONS = {
    "post": "post (passes over the image)",
    "edges": "edges",
    "normal_lines": "normal_lines",
    "wireframe": "wireframe",
    "shading": "shading override (the path tracer shades per sample)",
    "shadows_off": "shadows=False (the path tracer always traces shadows)",
}


def unsupported(drawables, scene=None, options=()) -> list[Unsupported]:
    """The path tracer's list for a frame (``options``: names of the render options
    asked for; ``outputs`` is drawn and so not in the list)."""
    out = [Unsupported(RASTER_OPTIONS[name], "render option") for name in options if name in RASTER_OPTIONS]
    return out + traced_unsupported(drawables, scene, ())
