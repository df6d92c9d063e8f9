"""What the viewer's keys change besides the camera, as plain data."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..render.options import RenderOptions


@dataclass
class ViewState:
    """What the keys change besides the camera. ``shading`` and ``illumination``
    (``None``: each material's own), ``srgb`` and ``wireframe`` are the
    :class:`~renderer.render.options.RenderOptions` of each frame (:meth:`options`);
    ``shadows`` turns the shadow maps on."""

    shading: str | None = None
    illumination: str | None = None
    srgb: bool = False
    wireframe: bool = False
    edges: bool = False
    normal_lines: str | None = None  # "vertex", "face" or None
    lights_on: bool = True
    lights_off: set = field(default_factory=set)  # indices of lights switched off
    shadows: bool = False  # shadow maps (the scene's `shadows` to start)

    def options(self) -> RenderOptions:
        return RenderOptions(self.shading, self.illumination, self.srgb, self.wireframe, edges=self.edges)

    def light_enabled(self, index: int) -> bool:
        return self.lights_on and index not in self.lights_off

    def summary(self) -> str:
        parts = [f"shading {self.shading or 'own'}", f"illumination {self.illumination or 'own'}"]
        if self.wireframe:
            parts.append("wireframe")
        if self.shadows:
            parts.append("shadows")
        if self.edges:
            parts.append("edges")
        if self.normal_lines:
            parts.append(f"{self.normal_lines} normal lines")
        if not self.lights_on:
            parts.append("lights off")
        elif self.lights_off:
            parts.append("lights off: " + ",".join(str(i + 1) for i in sorted(self.lights_off)))
        return ", ".join(parts)
