"""Ray-tracing a frame: which method a render uses, the scene buffers (built once
per scene state and cached), and the tile-by-tile run of the GL layer's compute
program (:class:`renderer.gl.compute.ComputeRayTracer`)."""

from __future__ import annotations

import numpy as np

from ...errors import ArgumentError
from ...gl.compute import REQUIRED_GL, ComputeRayTracer
from ...scene.graph import Drawable
from ...scene.pbr_material import PbrMaterial
from .buffers import DEFAULT_MAXDEPTH, RAY_OFFSET, RayTraceBuffers, ray_camera, scene_buffers

METHODS = ("raster", "raytrace", "auto")
#: Pixels per side of a tile: the unit of progress and of interruption.
TILE = 64


def resolve_method(method: str, scene, gl_version: int | None = None, drawables: list | None = None) -> str:
    """``raster`` or ``raytrace``: ``auto`` ray-traces HW3-dialect scenes (the
    course's ray-tracer files) and rasterizes everything else; it rasterizes
    (with shadow maps) where the GL (``gl_version``, moderngl's code: 430 = 4.3)
    has no compute shaders, and HW3 scenes that use what only the rasterizer draws
    (:func:`rasterizer_only`; ``drawables``: the scene's, where a frame has them
    already)."""
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "auto":
        compute = gl_version is None or gl_version >= REQUIRED_GL
        hw3 = getattr(scene, "dialect", None) == "hw3"
        return "raytrace" if hw3 and compute and not rasterizer_only(scene, drawables) else "raster"
    return method


def rasterizer_only(scene, drawables: list | None = None) -> bool:
    """Whether a scene (its ``drawables``, where at hand) has materials that only
    the rasterizer draws as they say: a texture (the ray tracer uses a material's
    own colours), a glTF material's maps, or a user's shader program."""
    if drawables is None:
        collect = getattr(scene, "collect", None)
        drawables = collect()[0] if collect is not None else []
    for d in drawables:
        m = d.material
        if getattr(m, "texture", None) is not None or getattr(m, "shader", None) is not None:
            return True
        if isinstance(m, PbrMaterial) and m.textures():
            return True
    return False


class RayTracer:
    """Ray-traces frames in one context (call with it current). The buffers of the
    last scene state are kept: tracing the same scene again (same meshes,
    materials and matrices) uploads nothing."""

    def __init__(self, ctx, programs):
        self.gpu = ComputeRayTracer(ctx, programs)
        self._key = None
        self._buffers: RayTraceBuffers | None = None

    def buffers(self, drawables, illumination: str | None = None) -> RayTraceBuffers:
        key = (illumination, tuple((id(d.mesh), id(d.material), d.material.key(), d.world.tobytes())
                                   for d in drawables))
        if key != self._key or self._buffers is None:
            self._buffers = None
            self._buffers = scene_buffers(drawables, illumination=illumination)
            self._key = key
        return self._buffers

    def render(self, frame, scene, width: int, height: int, *, object_transform=None, illumination=None,
               srgb: bool = False, progress=None) -> np.ndarray:
        """The frame ray-traced, (H, W, 4) uint8, top row first. The scene's
        ``maxdepth`` (else HW3's 5) bounds the reflections."""
        # every object, not only those in the camera's frustum: the others are seen in
        # mirrors and cast shadows
        drawables = frame.scene_drawables if frame.scene_drawables is not None else frame.drawables
        if object_transform is not None:
            drawables = [Drawable(d.node, d.mesh, d.material, np.asarray(object_transform) @ d.world)
                         for d in drawables]
        buffers = self.buffers(drawables, illumination)
        depth = scene.maxdepth if getattr(scene, "maxdepth", None) is not None else DEFAULT_MAXDEPTH
        return self.gpu.trace(buffers, ray_camera(frame.view, frame.projection), frame.lights, width, height,
                              max_depth=depth, ray_offset=RAY_OFFSET, background=frame.background,
                              background_alpha=getattr(frame, "background_alpha", 1.0), srgb=srgb,
                              tile=TILE, progress=progress)

    def release(self) -> None:
        self.gpu.release()
        self._buffers = None
        self._key = None
