"""Rendering to images without a window: :class:`OffscreenRenderer`."""

from __future__ import annotations

import threading

import numpy as np

from ..errors import RendererError
from ..gl.context import GLContext, create_context, gl_info
from ..gl.targets import ColorTarget, DepthTarget
from ..scene.camera import Camera
from ..scene.graph import Scene
from .frame_renderer import FrameRenderer
from .options import RenderOptions
from .passes import ColorPass, DepthPass
from .raytrace.tracer import RayTracer, resolve_method
from .shadows import DEFAULT_RESOLUTION as DEFAULT_SHADOW_RESOLUTION, check_resolution
from .sizes import check_size

_DEPTH_PASS = DepthPass()


class OffscreenRenderer:
    """Renders scenes into numpy arrays through a headless OpenGL context.

    >>> with OffscreenRenderer(640, 480) as r:
    ...     image = r.render(scene, camera)   # (480, 640, 4) uint8, top row first

    ``samples`` is the multisample count (1 turns multisampling off and gives exactly
    what a single-sampled OpenGL framebuffer holds). ``backend`` is ``"egl"``,
    ``"osmesa"`` or ``None`` (``RENDERER_GL``, else EGL with OSMesa as fallback).
    GL objects (programs, mesh buffers, framebuffers) are created once and reused
    for every frame; :meth:`close` (or leaving the ``with`` block) releases them all.

    Output is linear, as OpenGL and the course produce it; ``srgb=True`` encodes
    each frame's colours with the exact sRGB transfer function instead.
    ``shadow_resolution`` is the size in texels of each shadow map (a cube has six).
    """

    def __init__(self, width: int, height: int, samples: int = 4, backend: str | None = None, srgb: bool = False,
                 shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION):
        # Check what can be checked without a context first: no context for a bad size.
        check_size(width, height, samples, None)
        self.srgb = bool(srgb)
        self.shadow_resolution = check_resolution(shadow_resolution)
        # One thread at a time: each call makes the context current in the calling
        # thread and releases it after, so a renderer may move between threads.
        self._lock = threading.RLock()
        self._gl: GLContext | None = create_context(backend)
        try:
            with self._gl.ctx:
                self.limits = gl_info(self._gl.ctx)
                self.width, self.height, self.samples = check_size(width, height, samples, self.limits)
                self._color = ColorTarget(self._gl.ctx, self.width, self.height, self.samples)
                self._depth: DepthTarget | None = None
                self._raytracer: RayTracer | None = None
                self._frames = FrameRenderer(self._gl, self.limits)
        except BaseException:
            self._gl.release()
            self._gl = None
            raise

    # --------------------------------------------------------------------------------
    @property
    def backend(self) -> str:
        return self._context().backend

    @property
    def ctx(self):
        """The moderngl context (for advanced use; enter it with ``with`` first)."""
        return self._context().ctx

    @property
    def info(self) -> dict:
        return {"backend": self.backend, **self.limits}

    @property
    def size(self) -> tuple[int, int]:
        return (self.width, self.height)

    def _context(self) -> GLContext:
        if self._gl is None:
            raise RendererError("this OffscreenRenderer is closed")
        return self._gl

    # --------------------------------------------------------------------------------
    def render(self, scene: Scene, camera: Camera | None = None, object_transform=None, *,
               shading: str | None = None, illumination: str | None = None, method: str = "raster",
               progress=None, shadows: bool | None = None) -> np.ndarray:
        """Draw ``scene`` as seen by ``camera`` (default: the scene's own camera) and
        return the frame as an (H, W, 4) uint8 array, top row first, after resolving
        multisampling.

        ``object_transform`` (4x4) is applied to geometry between the view and the
        scene (model-view = view @ object_transform @ world) but not to lights, as the
        course's HW2 viewer applies its translate/scale controls. ``shading`` and
        ``illumination`` override every material's for this frame.

        ``method`` is ``"raster"`` (OpenGL's pipeline), ``"raytrace"`` (the course's
        HW3 Whitted ray tracer, a compute shader: shadows, mirror reflections, one
        ray per pixel centre, colours truncated to 8 bits as the course's grader
        does) or ``"auto"`` (ray-trace HW3 files, rasterize the rest).
        ``progress(done, total)`` is called after each tile of a ray trace.

        ``shadows`` (rasterizing): shadow maps for every light (``None``: the
        scene's ``shadows``, on for HW3 files); a light's maps are drawn again only
        when it or the geometry moved."""
        options = RenderOptions(shading=shading, illumination=illumination, srgb=self.srgb)
        shadows = getattr(scene, "shadows", False) if shadows is None else bool(shadows)
        with self._lock:
            gl = self._context()
            method = resolve_method(method, scene, gl.ctx.version_code)
            with gl.ctx:
                frame = self._frames.frame(scene, camera, self.width / self.height, object_transform)
                if method == "raytrace":
                    return self._tracer().render(frame, scene, self.width, self.height,
                                                 object_transform=object_transform, illumination=illumination,
                                                 srgb=self.srgb, progress=progress)
                maps = self._frames.shadow_maps(frame, self.shadow_resolution) if shadows else None
                self._color.use()
                self._color.clear(frame.background)
                self._frames.draw(frame, ColorPass(options, maps.seen_from(frame.view) if maps else None))
                return self._color.read()

    def _tracer(self) -> RayTracer:
        if self._raytracer is None:
            self._raytracer = RayTracer(self._context().ctx, self._frames.drawer.programs)
        return self._raytracer

    def render_depth(self, scene: Scene, camera: Camera | None = None, object_transform=None) -> np.ndarray:
        """Eye-space depth (distance along the viewing direction, ``-z_eye``) per
        pixel as float32 (H, W), top row first; ``inf`` where nothing was drawn.
        Rendered single-sampled, so each value is that of the nearest surface at the
        pixel centre."""
        with self._lock:
            gl = self._context()
            with gl.ctx:
                if self._depth is None:
                    self._depth = DepthTarget(gl.ctx, self.width, self.height)
                frame = self._frames.frame(scene, camera, self.width / self.height, object_transform)
                self._depth.use()
                self._frames.draw(frame, _DEPTH_PASS)
                return self._depth.read()

    def close(self) -> None:
        """Release every GL object and the context. Safe to call twice."""
        with self._lock:
            self._close()

    def _close(self) -> None:
        if self._gl is None:
            return
        gl, self._gl = self._gl, None
        if self._frames.failed:
            gl.poolable = False
        try:
            with gl.ctx:
                self._frames.release()
                self._color.release()
                if self._depth is not None:
                    self._depth.release()
                if self._raytracer is not None:
                    self._raytracer.release()
        finally:
            gl.release()  # collects what is left, then pools or destroys the context

    def __enter__(self) -> "OffscreenRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self) -> str:
        state = "closed" if self._gl is None else self._gl.backend
        return f"<OffscreenRenderer {self.width}x{self.height} samples={self.samples} {state}>"


