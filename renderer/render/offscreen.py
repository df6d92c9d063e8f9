"""Rendering to images without a window: :class:`OffscreenRenderer`."""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError, RendererError
from ..gl.context import GLContext, check_not_forked, create_context, forked, gl_info, keep_inherited
from ..gl.targets import ColorTarget, DepthTarget, GeometryTarget
from ..io.images import straight_alpha
from ..math.checks import choice
from ..scene.camera import Camera
from ..scene.budgets import DEFAULT_BUDGETS, Budgets
from ..scene.graph import Scene
from .frame_renderer import FrameRenderer
from .grid import tile
from .options import RenderOptions
from .outputs import (GEOMETRY_OUTPUTS, NORMAL_SPACES, PATH_OUTPUTS, RenderResult, check_outputs, drawable_classes,
                      instance_ids, normals_in, segmentation_image)
from .passes import DepthPass, GeometryPass, NormalsPass, SurfaceDataPass, normal_length_for
from .post import check_chain, encode
from .methods import check_method
from .pathtrace.options import DEFAULT_MAX_BOUNCES, PathOptions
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

    ``budgets`` (:class:`~renderer.scene.budgets.Budgets`): width x height x samples
    must be within ``max_pixel_samples`` (checked before any context is made). A
    renderer cannot be copied or pickled (it owns an OpenGL context), and cannot be
    used in a process forked after it was made (``ForkError``: use ``spawn``).
    ``shadow_resolution`` is the size in texels of each shadow map (a cube has six).
    """

    def __init__(self, width: int, height: int, samples: int = 4, backend: str | None = None, srgb: bool = False,
                 budgets: Budgets | None = None, shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION):
        if budgets is not None and not isinstance(budgets, Budgets):
            raise ArgumentTypeError(f"budgets must be a renderer.Budgets or None, got {type(budgets).__name__}")
        self.budgets = budgets or DEFAULT_BUDGETS
        self._gl = None
        # Check what can be checked without a context first: no context for a bad size.
        check_size(width, height, samples, None, self.budgets.max_pixel_samples)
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
                self._pathtracer = None  # render.pathtrace.tracer.PathTracer, made on first use
                self._geometry: GeometryTarget | None = None
                self._hdr: ColorTarget | None = None  # float colour, for passes over the image
                self._post = None  # gl.post.PostProcessor, made on first use
                self._frames = FrameRenderer(self._gl, self.limits)
                self.last_method: str | None = None  # the method the last render() used: raster or raytrace
                self._start_only = False  # accumulate(): render() begins the path-traced frame and returns it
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
        check_not_forked()
        return self._gl

    def __copy__(self):
        raise ArgumentTypeError("an OffscreenRenderer cannot be copied (it owns an OpenGL context); "
                                "make another OffscreenRenderer")

    def __deepcopy__(self, memo):
        self.__copy__()

    def __reduce__(self):
        raise ArgumentTypeError("an OffscreenRenderer cannot be pickled (it owns an OpenGL context); "
                                "make one in each process")

    # --------------------------------------------------------------------------------
    def render(self, scene: Scene, camera: Camera | None = None, object_transform=None, *,
               shading: str | None = None, illumination: str | None = None, wireframe: bool = False,
               outputs=None, normal_space: str = "camera", classes: dict | None = None, edges: bool = False,
               normal_lines: str | None = None, normal_length: float | None = None, post=None,
               method: str = "raster", progress=None, shadows: bool | None = None, channels: int = 4,
               lights=None, spp: int | None = None, seed: int = 0, max_bounces: int = DEFAULT_MAX_BOUNCES,
               time_limit: float | None = None, denoise: bool = False):
        """Draw ``scene`` as seen by ``camera`` (default: the scene's own camera) and
        return the frame as an (H, W, 4) uint8 array, top row first, after resolving
        multisampling. With a transparent background (``Scene(background=(r, g, b,
        a))``, a < 1) the alpha channel is coverage and the colours straight (not
        premultiplied) alpha; otherwise alpha is 255.

        ``object_transform`` (4x4) is applied to geometry between the view and the
        scene (model-view = view @ object_transform @ world) but not to lights, as the
        course's HW2 viewer applies its translate/scale controls. ``shading`` and
        ``illumination`` override every material's for this frame; ``wireframe``
        draws every polygon as its outline.

        With ``outputs`` (names from ``"color"``, ``"depth"``, ``"distance"``,
        ``"normals"``, ``"instance"``, ``"segmentation"``, or one comma-separated
        string) the result is a :class:`~renderer.render.outputs.RenderResult`
        holding each. Colour is drawn as above; all the others are drawn together in
        one single-sampled pass into float and integer targets, so ids and classes
        are exact integers at every pixel whatever ``samples`` is. ``normal_space``
        is ``"camera"`` (OpenGL eye axes), ``"opencv"`` (x right, y down, z
        forward) or ``"world"``. ``"segmentation"`` needs ``classes``, a dict of node
        (or node name) -> class number; a class given to a node applies to its
        subtree. Instance ids are :func:`~renderer.render.outputs.instance_ids`:
        ``Node(id=...)``, else traversal order; ``result.instances`` says which.

        ``edges=True`` draws every triangle's edges over the shaded surfaces (as a
        material's ``edges`` does for its own). ``normal_lines="vertex"`` or ``"face"``
        draws the normals as lines ``normal_length`` long (default: a 20th of the
        scene's size). ``post`` is a chain of passes over the image
        (:mod:`renderer.render.post`: ``ToneMap``, ``FXAA``, ``Outline``, ``Blur``,
        ``UserPass``), run on the colour in order after the scene is drawn.

        ``method`` is ``"raster"`` (OpenGL's pipeline), ``"raytrace"`` (the course's
        HW3 Whitted ray tracer, a compute shader: shadows, mirror reflections, one
        ray per pixel centre, colours truncated to 8 bits as the course's grader
        does) or ``"auto"``: ray-trace scene files that use an HW3-only command when
        the ray tracer can draw everything in the frame, rasterize the rest. What the
        ray tracer cannot draw (points, lines, glTF materials' maps, user shaders,
        render textures ... :mod:`renderer.render.raytrace.capabilities`)
        makes ``"raytrace"`` an ``ArgumentError`` naming each feature and node, before
        anything is drawn. ``last_method`` then says which method drew the frame
        (``RenderResult.method`` too). ``progress(done, total)`` is called after each
        tile of a ray trace.

        ``method="pathtrace"`` path-traces the frame (``shaders/pathtrace.comp``:
        physically based light transport, :mod:`renderer.render.pathtrace`; never
        chosen by ``auto``): ``spp`` samples per pixel (default 64), each through a
        random point of the pixel, with noise from ``seed`` (the same seed on the same
        machine gives the same bytes), paths of at most ``max_bounces`` scattering
        events (1: direct light only); ``time_limit`` (seconds) instead of, or as well
        as, ``spp`` stops at the last whole pass that fits; ``progress(done, total)``
        after every pass (``total`` None under a time limit alone); ``denoise=True``
        runs Intel Open Image Denoise (the ``denoise`` extra, ``pyoidn``), fed the
        albedo and normals. Its outputs: ``radiance`` and ``albedo`` (float32,
        linear) besides the rasterizer's, whose geometry outputs (depth, distance,
        normals, ids, classes) are the rasterizer's geometry pass at pixel centres;
        ``color`` is the 8-bit image made from ``radiance``. The result says ``spp``.

        ``shadows`` (rasterizing): shadow maps for every light (``None``: the
        scene's ``shadows``, on for HW3 files); a light's maps are drawn again only
        when it or the geometry moved. ``channels=3`` returns (H, W, 3) RGB
        (read back as such where nothing needs the alpha: a quarter less to read),
        the colour of a :class:`RenderResult` too. ``lights``: which of the
        scene's lights shine, as indices in the scene's order (the viewer's F1,
        F2 ...; None: all of them), for every method. ``outputs``, ``post``, ``edges``,
        ``normal_lines``, ``wireframe``, ``shading`` and ``shadows=False`` are the
        rasterizer's: with them ``"auto"`` rasterizes and ``"raytrace"`` is an error."""
        chain = check_chain(post)
        if isinstance(channels, bool) or channels not in (3, 4):
            raise ArgumentError(f"channels must be 3 (RGB) or 4 (RGBA), got {channels!r}")
        options = RenderOptions(shading=shading, illumination=illumination, srgb=self.srgb, wireframe=wireframe,
                                edges=edges, hdr=bool(chain))
        normal_pass = None
        if normal_lines is not None:
            normal_pass = NormalsPass(normal_lines, normal_length if normal_length is not None
                                      else normal_length_for(scene))
        names = None if outputs is None else check_outputs(outputs)
        if names is not None:
            choice(normal_space, "normal_space", NORMAL_SPACES)
            if "segmentation" in names and classes is None:
                raise ArgumentError("the segmentation output needs classes: a dict of node (or node name) -> class")
            if normal_pass is not None and any(n in GEOMETRY_OUTPUTS for n in names):
                raise ArgumentError("normal_lines are drawn over the colour only, so they would cover pixels that "
                                    f"{', '.join(n for n in names if n in GEOMETRY_OUTPUTS)} do not; render the "
                                    "normal lines in a call of their own")
        check_method(method)
        path = None
        if method == "pathtrace":
            path = PathOptions(spp, seed, max_bounces, time_limit, denoise)
        elif (spp, seed, max_bounces, time_limit, denoise) != (None, 0, DEFAULT_MAX_BOUNCES, None, False):
            raise ArgumentError("spp, seed, max_bounces, time_limit and denoise are the path tracer's; "
                                "render with method='pathtrace'")
        if names is not None and method != "pathtrace" and any(n in PATH_OUTPUTS for n in names):
            raise ArgumentError(f"the {', '.join(n for n in names if n in PATH_OUTPUTS)} output is the path "
                                "tracer's: render with method='pathtrace'")
        keep = None if lights is None else _light_indices(lights)
        raster_options = [name for name, given in (("outputs", names is not None), ("post", bool(chain)),
                                                    ("edges", edges), ("normal_lines", normal_pass is not None),
                                                    ("wireframe", wireframe), ("shading", shading is not None),
                                                    ("shadows_off", shadows is False)) if given]
        shadows = getattr(scene, "shadows", False) if shadows is None else bool(shadows)
        with self._lock:
            gl = self._context()
            with gl.ctx:
                frame = self._frames.frame(scene, camera, self.width / self.height, object_transform)
                if keep is not None:
                    frame.lights = [light for i, light in enumerate(frame.lights) if i in keep]
                if frame.camera is not None and getattr(frame.camera, "aperture", 0.0) > 0:
                    raster_options = raster_options + ["aperture"]  # a lens: the path tracer's alone
                # decided before any pixel is drawn: a method that cannot draw the frame is refused by name
                method = resolve_method(method, scene, gl.ctx.version_code, frame.scene_drawables, raster_options)
                self.last_method = method
                if method == "pathtrace":
                    return self._render_path(scene, frame, path, names, normal_space, classes, options, illumination,
                                             progress, channels)
                if method == "raytrace":
                    traced = self._tracer().render(frame, scene, self.width, self.height,
                                                   object_transform=frame.object_transform, illumination=illumination,
                                                   srgb=self.srgb, progress=progress)
                    return traced if channels == 4 else np.ascontiguousarray(traced[:, :, :3])
                color = None
                if names is None or "color" in names:
                    color = self._render_color(scene, frame, options, chain, normal_pass,
                                               self.shadow_resolution if shadows else None, channels)
                if names is None:
                    return color
                result = RenderResult(self.width, self.height, frame.camera, frame.near, frame.far, names,
                                      normal_space, color=color, method=method)
                if any(n in GEOMETRY_OUTPUTS for n in names):
                    self._render_geometry(frame, names, options, classes, result)
                return result

    def accumulate(self, scene: Scene, camera: Camera | None = None, object_transform=None, *, seed: int = 0,
                   max_bounces: int = DEFAULT_MAX_BOUNCES, channels: int = 4, **kwargs) -> "ProgressiveFrame":
        """A path-traced frame to refine step by step: a :class:`ProgressiveFrame`
        with no samples yet, whose :meth:`~ProgressiveFrame.advance` adds passes
        (one sample per pixel each) and :meth:`~ProgressiveFrame.color` gives the
        image so far. After N passes, in however many calls, its colour has the same
        bytes as ``render(scene, camera, object_transform, method="pathtrace",
        spp=N, seed=seed, max_bounces=max_bounces, channels=channels, **kwargs)``:
        the same samples, summed in the same order. Other frames may be rendered
        between its steps, except another path-traced one (a ``render`` with
        ``method="pathtrace"`` or another ``accumulate``), which takes the
        sums: the frame's ``valid`` is then False and ``advance`` raises
        ``RendererError``. ``kwargs`` are :meth:`render`'s (``lights``,
        ``illumination`` ...; what the path tracer cannot draw is refused by name, as
        there)."""
        for name in ("method", "spp", "time_limit", "outputs", "denoise", "progress"):
            if name in kwargs:
                raise ArgumentError(f"accumulate() takes no {name}: it path-traces, as many samples as advance() adds")
        with self._lock:
            self._start_only = True
            try:
                return self.render(scene, camera, object_transform, method="pathtrace", seed=seed,
                                   max_bounces=max_bounces, channels=channels, **kwargs)
            finally:
                self._start_only = False

    def _render_path(self, scene, frame, path: PathOptions, names, normal_space, classes, options, illumination,
                     progress, channels):
        """A path-traced frame (:meth:`render` with ``method="pathtrace"``): its
        colour, or the RenderResult of ``names`` (the geometry outputs drawn by the
        rasterizer's geometry pass)."""
        from .pathtrace.tracer import PathTracer, encode_color

        if self._pathtracer is None:
            self._pathtracer = PathTracer(self._context().ctx, self._frames.drawer.programs,
                                          self._frames.drawer.textures)
        if self._start_only:
            run = self._pathtracer.start(frame, self.width, self.height, path,
                                         object_transform=frame.object_transform, illumination=illumination)
            return ProgressiveFrame(self, run, frame.background, channels)
        traced = self._pathtracer.render(frame, self.width, self.height, path, object_transform=frame.object_transform,
                                         illumination=illumination, progress=progress)
        radiance = traced.radiance
        if path.denoise:
            from .pathtrace.denoise import denoise

            radiance = denoise(radiance, traced.albedo, traced.normals)
        color = None
        if names is None or "color" in names:
            color = encode_color(radiance, traced.alpha, frame.background, self.srgb)
            if channels == 3:
                color = np.ascontiguousarray(color[:, :, :3])
        if names is None:
            return color
        result = RenderResult(self.width, self.height, frame.camera, frame.near, frame.far, names, normal_space,
                              color=color, method="pathtrace", spp=traced.spp, seconds=traced.seconds)
        if "radiance" in names:
            result.radiance = radiance
        if "albedo" in names:
            result.albedo = traced.albedo
        if any(n in GEOMETRY_OUTPUTS for n in names):
            self._render_geometry(frame, names, options, classes, result)
        return result

    def _render_color(self, scene, frame, options, chain, normal_pass, shadow_resolution=None,
                      channels: int = 4) -> np.ndarray:
        """The colour of a frame (:meth:`FrameRenderer.draw_colour`: render textures,
        shadow maps where ``shadow_resolution``, the colour pass, normal lines), and
        the passes over the image of ``chain`` after it, as uint8 with ``channels``
        (3: RGB, 4: RGBA)."""
        target = self._color
        if chain:
            if self._hdr is None:
                self._hdr = ColorTarget(self._context().ctx, self.width, self.height, self.samples, dtype="f4")
            target = self._hdr

        # The background is a linear colour like every other: encoded where the output is
        # (by the shaders' encode_output for surfaces, here for the clear; a chain encodes
        # it with everything else at its end), as the ray tracer and the path tracer do.
        shown_background = _srgb_colour(frame.background) if self.srgb else tuple(frame.background)
        clear_with = frame.background if chain else shown_background

        def bind():
            target.use()
            target.clear(clear_with, frame.background_alpha)

        self._frames.draw_colour(scene, frame, options, bind, shadow_resolution=shadow_resolution,
                                 normal_pass=normal_pass)
        if chain:
            post = self._post_processor()
            post.resolve(target.draw_fbo)
            if any(effect.needs_surface for effect in chain):
                post.use_surface()
                self._frames.draw(frame, SurfaceDataPass())
            color = encode(post.read(post.run(_steps(chain))), self.srgb)
        else:  # RGB only where no alpha is needed to make it
            color = target.read(3 if channels == 3 and frame.background_alpha >= 1.0 else 4)
        if frame.background_alpha < 1.0:  # coverage in alpha, straight colours
            color = straight_alpha(color, shown_background)
        return color if color.shape[2] == channels else np.ascontiguousarray(color[:, :, :channels])

    def post_process(self, image: np.ndarray, post, surface: np.ndarray | None = None) -> np.ndarray:
        """Run a chain of passes over the image (:mod:`renderer.render.post`) on
        ``image``: (H, W, 3|4) float (linear) or uint8 (as 0..1) of this renderer's
        size, top row first; ``surface`` (H, W, 4) float: eye-space normals and
        depth, for passes that need them. Returns float32 (H, W, 4), unclamped."""
        chain = check_chain(post)
        image = _float_image(image, (self.height, self.width), "image")
        if surface is not None:
            surface = _float_image(surface, (self.height, self.width), "surface")
        with self._lock:
            gl = self._context()
            with gl.ctx:
                post_gl = self._post_processor()
                post_gl.upload(image, surface)
                return post_gl.read(post_gl.run(_steps(chain)))

    def _post_processor(self):
        if self._post is None:
            from ..gl.post import PostProcessor

            self._post = PostProcessor(self._context().ctx, self._frames.drawer.programs, self.width, self.height)
        return self._post

    def _render_geometry(self, frame, names, options, classes, result: RenderResult) -> None:
        # Ids and classes are those of the whole scene (so an object keeps its id when
        # others leave the view), taken for the drawables the frame draws.
        every = frame.scene_drawables if frame.scene_drawables is not None else frame.drawables
        seen = frame.visible if frame.visible is not None else range(len(every))
        all_ids, result.instances = instance_ids(every)
        ids = tuple(all_ids[i] for i in seen)
        labels = None
        if "segmentation" in names:
            all_labels = drawable_classes(every, classes)
            labels = tuple(all_labels[i] for i in seen)
        if self._geometry is None:
            self._geometry = GeometryTarget(self._context().ctx, self.width, self.height)
        self._geometry.use()
        self._frames.draw(frame, GeometryPass(ids, options.wireframe))
        data = self._geometry.read(normals="normals" in names, depths="depth" in names or "distance" in names,
                                   ids="instance" in names or "segmentation" in names)
        if "depth" in names:
            result.depth = data["depth"]
        if "distance" in names:
            result.distance = data["distance"]
        if "normals" in names:
            result.normals = normals_in(data["normals"], data["covered"], result.normal_space, frame.object_view)
        if "instance" in names:
            result.instance = data["ids"]
        if labels is not None:
            result.segmentation = segmentation_image(data["ids"], ids, labels)

    def render_grid(self, scene: Scene, cameras, columns: int | None = None, **kwargs) -> np.ndarray:
        """Render ``scene`` through each of ``cameras`` and return one image of them
        as a grid (row-major from the top left, each cell the renderer's size;
        ``columns`` default: as square as possible), (rows H, columns W, 4) uint8.
        Keyword arguments go to :meth:`render` (``shading``, ``wireframe``, ...)."""
        try:
            cameras = list(cameras)
        except TypeError:
            raise ArgumentTypeError(f"cameras must be a sequence of Cameras, got {type(cameras).__name__}") from None
        if not cameras:
            raise ArgumentError("render_grid needs at least one camera")
        if kwargs.get("outputs") is not None:
            raise ArgumentError("render_grid renders colour only; call render(..., outputs=...) per camera")
        from .grid import grid_shape

        grid_shape(len(cameras), columns)  # a bad column count fails before rendering
        return tile([self.render(scene, c, **kwargs) for c in cameras], columns)

    def _tracer(self) -> RayTracer:
        if self._raytracer is None:
            self._raytracer = RayTracer(self._context().ctx, self._frames.drawer.programs, self._frames.drawer.textures)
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
        lock = getattr(self, "_lock", None)
        if lock is None:  # __init__ failed before the lock
            return
        with lock:
            self._close()

    def _close(self) -> None:
        if getattr(self, "_gl", None) is None:
            return
        gl, self._gl = self._gl, None
        if forked():  # inherited through fork: touching it would block forever
            keep_inherited(gl, self._frames, self._color, self._depth, self._geometry)
            gl.ctx = None
            return
        if self._frames.failed:
            gl.poolable = False
        try:
            with gl.ctx:
                self._frames.release()
                self._color.release()
                for extra in (self._depth, self._geometry, self._hdr, self._post, self._raytracer, self._pathtracer):
                    if extra is not None:
                        extra.release()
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
        state = "closed" if getattr(self, "_gl", None) is None else self._gl.backend
        return f"<OffscreenRenderer {self.width}x{self.height} samples={self.samples} {state}>"


def _light_indices(lights) -> frozenset:
    try:
        keep = frozenset(lights)
    except TypeError:
        raise ArgumentTypeError(f"lights must be a collection of light indices or None, got {lights!r}") from None
    if not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool) for i in keep):
        raise ArgumentTypeError(f"lights must be whole numbers (indices of the scene's lights), got {sorted(keep, key=str)}")
    return keep


def _srgb_colour(rgb) -> tuple:
    """A linear colour sRGB-encoded (IEC 61966-2-1), as ``include/output.glsl`` encodes."""
    c = np.clip(np.asarray(rgb, np.float64)[:3], 0.0, 1.0)
    return tuple(float(v) for v in np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055))


def _steps(chain) -> list:
    return [step for effect in chain for step in effect.steps()]


def _float_image(image, shape: tuple, name: str) -> np.ndarray:
    """An (H, W, 3|4) image as float32 RGBA (uint8 scaled to 0..1; alpha 1 added)."""
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[:2] != shape or a.shape[2] not in (3, 4):
        raise ArgumentError(f"{name} must be ({shape[0]}, {shape[1]}, 3 or 4), the renderer's size, got {a.shape}")
    a = a.astype(np.float32) / 255.0 if a.dtype == np.uint8 else a.astype(np.float32)
    if a.shape[2] == 3:
        a = np.concatenate([a, np.ones(shape + (1,), np.float32)], axis=2)
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{name} must be finite")
    return a


class ProgressiveFrame:
    """A path-traced frame accumulated in steps (:meth:`OffscreenRenderer.accumulate`):
    ``done`` samples per pixel so far. Each call takes the renderer's lock and
    context, so steps may be run from any one thread at a time."""

    def __init__(self, renderer: OffscreenRenderer, run, background, channels: int):
        self._renderer = renderer
        self._run = run
        self._background = background
        self._channels = channels

    @property
    def done(self) -> int:
        return self._run.done

    @property
    def seconds(self) -> float:
        """GPU time of the passes so far."""
        return self._run.seconds

    @property
    def valid(self) -> bool:
        """Whether the renderer still holds this frame's sums (no other path-traced
        frame was begun on it since, and it is open)."""
        return self._renderer._gl is not None and self._run.valid

    @contextmanager
    def _current(self):
        """The renderer's lock and context, held while this frame's sums are still its."""
        r = self._renderer
        with r._lock:
            gl = r._context()
            with gl.ctx:
                if not self._run.valid:
                    raise RendererError("this progressive frame's sums are gone: another path-traced frame was "
                                        "begun on its renderer since")
                yield

    def advance(self, passes: int = 1) -> int:
        """Add ``passes`` samples per pixel; returns ``done``."""
        with self._current():
            return self._run.advance(passes)

    def color(self) -> np.ndarray:
        """The image of the samples so far, (H, W, channels) uint8, as ``render``
        with ``spp=done`` returns it."""
        from .pathtrace.tracer import encode_color

        with self._current():
            traced = self._run.image()
        color = encode_color(traced.radiance, traced.alpha, self._background, self._renderer.srgb)
        return np.ascontiguousarray(color[:, :, :3]) if self._channels == 3 else color
