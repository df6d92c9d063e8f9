"""Ray-tracing a frame: which method a render uses, the scene buffers (built once
per scene state and cached), and the tile-by-tile run of the GL layer's compute
program (:class:`renderer.gl.compute.ComputeRayTracer`)."""

from __future__ import annotations

import numpy as np

from ...gl.compute import REQUIRED_GL, ComputeRayTracer
from ...scene.graph import Drawable
from ..material_kinds import kind_of
from ..methods import check_method, choose_method, raster_unsupported
from .capabilities import unsupported
from .buffers import DEFAULT_MAXDEPTH, RAY_OFFSET, RayTraceBuffers, ray_camera, scene_buffers

#: Pixels per side of a tile: the unit of progress and of interruption.
TILE = 64


def resolve_method(method: str, scene, gl_version: int | None = None, drawables: list | None = None,
                   options=()) -> str:
    """``raster``, ``raytrace`` or ``pathtrace`` (:func:`renderer.render.methods.choose_method`):
    ``auto`` ray-traces scene files that use an HW3-only command when the ray
    tracer can draw everything in them (its :func:`~.capabilities.unsupported`
    list for ``drawables``, the scene's where not given, and the render
    ``options`` asked for, is empty) and the GL (``gl_version``, moderngl's code:
    430 = 4.3) has compute shaders; ``raytrace`` on anything in that list is an
    ArgumentError naming each feature and node."""
    check_method(method)

    def every():
        nonlocal drawables
        if drawables is None:
            collect = getattr(scene, "collect", None)
            drawables = collect()[0] if collect is not None else []
        return drawables

    def missing():
        return unsupported(every(), scene, options)

    def path_missing():
        from ..pathtrace.capabilities import unsupported as path_unsupported

        return path_unsupported(every(), scene, options)

    return choose_method(method, scene, {"raster": lambda: raster_unsupported(options), "raytrace": missing,
                                         "pathtrace": path_missing}, gl_version is None or gl_version >= REQUIRED_GL)


class SceneBufferCache:
    """The scene buffers of the last scene state traced: tracing the same scene
    again (same meshes, materials and matrices) builds nothing.

    The scene state is keyed by the identities of its meshes, materials and their
    textures (and the materials' ``key()`` and the world matrices), and the cache
    holds those objects for as long as it keeps the key: an object it keyed cannot
    be freed, so its address cannot be taken by a new one that the key would
    mistake for it (a mesh replaced by another one made at the same address)."""

    def __init__(self):
        self._key = None
        self._held: tuple = ()  # what the key's ids name, kept alive while the key is
        self._buffers: RayTraceBuffers | None = None

    def buffers(self, drawables, illumination: str | None = None) -> RayTraceBuffers:
        held = tuple((d.mesh, d.material, tuple(kind_of(d.material).textures(d.material))) for d in drawables)
        key = (illumination, tuple((id(mesh), id(material), tuple(map(id, textures)), material.key(),
                                    d.world.tobytes()) for (mesh, material, textures), d in zip(held, drawables)))
        if key != self._key or self._buffers is None:
            self._buffers = self._key = None
            self._held = ()
            self._buffers = scene_buffers(drawables, illumination=illumination)
            self._key, self._held = key, held
        return self._buffers

    def clear(self) -> None:
        self._buffers = None
        self._key = None
        self._held = ()


def traced_drawables(frame, object_transform=None) -> list:
    """Every object of the frame's scene, not only those in the camera's frustum (the
    others are seen in mirrors, cast shadows and light the scene), placed by
    ``object_transform`` where given."""
    drawables = frame.scene_drawables if frame.scene_drawables is not None else frame.drawables
    if object_transform is not None:
        drawables = [Drawable(d.node, d.mesh, d.material, np.asarray(object_transform) @ d.world)
                     for d in drawables]
    return drawables


class RayTracer:
    """Ray-traces frames in one context (call with it current). The buffers of the
    last scene state are kept (:class:`SceneBufferCache`)."""

    def __init__(self, ctx, programs, textures=None):
        self.gpu = ComputeRayTracer(ctx, programs, textures)
        self.cache = SceneBufferCache()

    def buffers(self, drawables, illumination: str | None = None) -> RayTraceBuffers:
        return self.cache.buffers(drawables, illumination)

    def render(self, frame, scene, width: int, height: int, *, object_transform=None, illumination=None,
               srgb: bool = False, progress=None) -> np.ndarray:
        """The frame ray-traced, (H, W, 4) uint8, top row first. The scene's
        ``maxdepth`` (else HW3's 5) bounds the reflections."""
        buffers = self.buffers(traced_drawables(frame, object_transform), illumination)
        depth = scene.maxdepth if getattr(scene, "maxdepth", None) is not None else DEFAULT_MAXDEPTH
        return self.gpu.trace(buffers, ray_camera(frame.view, frame.projection), frame.lights, width, height,
                              max_depth=depth, ray_offset=RAY_OFFSET, background=frame.background,
                              background_alpha=getattr(frame, "background_alpha", 1.0), srgb=srgb,
                              tile=TILE, environment=getattr(frame, "environment", None), progress=progress)

    def release(self) -> None:
        self.gpu.release()
        self.cache.clear()
