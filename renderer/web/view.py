"""One view of a scene shown somewhere else (a browser tab, a notebook cell):
events in, frames out. :class:`RemoteView` is what the page of ``renderer serve``
and :class:`renderer.Widget` share, so both have the same controls and the same
renderer.

Events are dicts in jupyter_rfb's format, which the page sends too:
``{"type": "pointer_down", "x": 12.5, "y": 40, "button": 1, "modifiers": ["Shift"]}``
(``x``, ``y`` in the view's pixels from its top left; ``button`` 1 left, 2 right,
3 middle), ``pointer_move``, ``pointer_up``, ``wheel`` (``dy`` in pixels, 100 a
notch, positive away from the scene), ``key_down`` (``key`` as the browser names it:
``"ArrowLeft"``, ``"F1"``, ``"+"``) and optionally ``seq``, a number the sender
gives each event (each frame says the last one it includes). :func:`check_event`
checks one before it is used; other types (``key_up``, ``resize`` ...) change
nothing.

A frame is drawn in two steps: :meth:`RemoteView.request` takes what the view shows
now (camera, options: plain data, in the thread that applies the events) and
:meth:`RemoteView.draw` renders it (in the thread that owns the GL), so events may
keep arriving while a frame is drawn.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field

import numpy as np
from PIL import Image

from ..errors import ArgumentError, EventError
from ..render.grid import grid_shape, grid_viewports
from ..render.methods import METHODS
from ..render.offscreen import OffscreenRenderer
from ..render.options import DEFAULT_SIZE
from ..render.pathtrace.options import DEFAULT_MAX_BOUNCES, PathOptions
from ..render.shadows import DEFAULT_RESOLUTION as DEFAULT_SHADOW_RESOLUTION
from ..scene.camera import Camera
from ..viewer.keys import key_name
from ..viewer.session import FRONT_END_ACTIONS, ViewSession

#: What a remote view draws when it is still; while it moves it rasterizes.
VIEW_METHODS = ("raster", "raytrace", "auto", "pathtrace")
STILL_AFTER = 0.25  # seconds without input after which a view is still
DEFAULT_SPP = 256  # samples per pixel of a still view's last path-traced pass
WHEEL_STEP = 100.0  # pixels of wheel travel per zoom step (a mouse notch, in Chromium and Firefox)
BUTTONS = {1: "left", 2: "right", 3: "middle"}  # jupyter_rfb's numbers
EVENT_TYPES = ("pointer_down", "pointer_move", "pointer_up", "wheel", "key_down")
IGNORED_TYPES = ("key_up", "resize", "pointer_enter", "pointer_leave", "double_click", "show", "hide", "close",
                 "ack")
MAX_COORDINATE = 1e6
MAX_SEQ = 2 ** 53  # exact in a JavaScript number


def check_method(method: str) -> str:
    """A view's method: ``raster``, ``raytrace`` (the course's ray tracer, when the
    view is still), ``auto`` (``renderer render``'s choice, when still) or
    ``pathtrace`` (the path tracer, when still: in passes, :meth:`RemoteView.refine`)."""
    if method == "pathtrace" and "pathtrace" not in METHODS:
        raise ArgumentError("method pathtrace: this renderer has no path tracer yet; use raster, or raytrace "
                            "(the course's ray tracer draws the view once it is still)")
    if method not in VIEW_METHODS:
        raise ArgumentError(f"method must be one of {', '.join(VIEW_METHODS)}, got {method!r}")
    return method


def _number(event: dict, name: str, default=None, limit: float = MAX_COORDINATE) -> float:
    value = event.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or abs(value) > limit:
        raise EventError(f"{event.get('type')} event: {name} must be a finite number of at most {limit:g}, "
                         f"got {value!r:.40}")
    return float(value)


def check_event(event) -> dict:
    """The fields of ``event`` that a view uses, checked: a dict with a known
    ``type``; the coordinates finite numbers, a key a short string, ``seq`` a whole
    number. Raises :class:`~renderer.errors.EventError` saying what is wrong; other
    fields are ignored."""
    if not isinstance(event, dict):
        raise EventError(f"an event must be an object, got {type(event).__name__}")
    kind = event.get("type", event.get("event_type"))
    if kind in IGNORED_TYPES:
        checked = {"type": kind}
        if kind == "ack":
            checked["frame"] = int(_number(event, "frame", limit=MAX_SEQ))
        elif kind == "resize":
            checked["width"] = _number(event, "width", 0)
            checked["height"] = _number(event, "height", 0)
        return checked
    if kind not in EVENT_TYPES:
        raise EventError(f"unknown event type {kind!r:.40}")
    checked = {"type": kind}
    seq = event.get("seq")
    if seq is not None:
        if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq <= MAX_SEQ:
            raise EventError(f"seq must be a whole number from 0 to 2**53, got {seq!r:.40}")
        checked["seq"] = seq
    modifiers = event.get("modifiers", ())
    if not isinstance(modifiers, (list, tuple)) or len(modifiers) > 8 or \
            not all(isinstance(m, str) and len(m) <= 16 for m in modifiers):
        raise EventError("modifiers must be a list of at most 8 short names")
    checked["modifiers"] = tuple(modifiers)
    if kind.startswith("pointer"):
        checked["x"], checked["y"] = _number(event, "x"), _number(event, "y")
        if kind != "pointer_move":
            button = event.get("button", 0)
            if isinstance(button, bool) or not isinstance(button, int) or not 0 <= button <= 5:
                raise EventError(f"button must be 0 to 5, got {button!r:.40}")
            checked["button"] = button
    elif kind == "wheel":
        checked["dy"] = _number(event, "dy", 0.0)
    else:
        key = event.get("key")
        if not isinstance(key, str) or not 0 < len(key) <= 32:
            raise EventError(f"key must be a name of 1 to 32 characters, got {key!r:.40}")
        checked["key"] = key
    return checked


@dataclass
class FrameRequest:
    """What a view shows at one moment, as plain data to render elsewhere."""

    camera: Camera
    object_transform: object
    options: dict
    grid: list | None  # the multi-view cameras, or None
    changes: int  # the session's change count it was taken at
    seq: int  # the last event it includes


@dataclass
class Drawn:
    """A rendered frame: (H, W, 3) uint8 RGB, the method that drew it, and its time."""

    image: np.ndarray
    method: str
    ms: float
    request: FrameRequest = field(repr=False)
    spp: int | None = None  # path-traced: the samples per pixel in it


def _path_options(options: dict) -> dict:
    """The view's render options for the path tracer: the shadow key (o) switches
    the rasterizer's shadow maps, and the path tracer always traces shadows, so it
    is left out; the rest (wireframe, edges, normal lines, shading ...) are passed
    on, and refused by name where the path tracer cannot draw them."""
    return {k: v for k, v in options.items() if k != "shadows"}


def pass_counts(spp: int) -> list[int]:
    """The samples per pixel of a still view's path-traced passes: 1, 4, 16, 64 ...
    (each four times the last) below ``spp``, then ``spp``."""
    counts, n = [], 1
    while n < spp:
        counts.append(n)
        n *= 4
    return counts + [spp]


class Refinement:
    """A still view being path-traced in passes of growing sample counts
    (:meth:`RemoteView.refine`), each adding to the samples of the last
    (:meth:`OffscreenRenderer.accumulate`): :meth:`step` adds one sample per pixel,
    ``due`` says whether the next pass's count is reached, :meth:`drawn` is that pass.
    Each call is short (one sample of the frame), so whoever runs it can stop
    between any two."""

    def __init__(self, frame, request: FrameRequest, counts: list[int]):
        self.frame = frame
        self.request = request
        self.counts = counts
        self.shown = 0  # passes drawn

    @property
    def done(self) -> int:
        return self.frame.done

    @property
    def finished(self) -> bool:
        return self.shown >= len(self.counts)

    @property
    def due(self) -> bool:
        return not self.finished and self.frame.done >= self.counts[self.shown]

    @property
    def final(self) -> bool:
        """Whether the pass now due is the last."""
        return self.shown == len(self.counts) - 1

    def step(self) -> int:
        return self.frame.advance(1)

    def drawn(self) -> Drawn:
        """The pass now due (all its samples taken)."""
        import time

        start = time.perf_counter()
        image = self.frame.color()
        self.shown += 1
        return Drawn(image, "pathtrace", self.frame.seconds * 1000.0 + (time.perf_counter() - start) * 1000.0,
                     self.request, spp=self.frame.done)


class RemoteView:
    """A :class:`~renderer.viewer.session.ViewSession` and the renderer of its
    frames: one browser tab's view, or one widget's.

    ``width`` x ``height`` is the frame size (default: the scene's ``size``, else
    640x480); ``camera`` the starting view (default: the scene's). ``method`` is what
    a still view is drawn with (see :func:`check_method`); with ``pathtrace``, in
    passes of 1, 4, 16 ... up to ``spp`` samples per pixel (:meth:`refine`), paths
    of ``max_bounces``, noise from ``seed``; ``samples``, ``srgb``,
    ``budgets``, ``shadow_resolution`` and ``backend`` are the
    :class:`~renderer.render.offscreen.OffscreenRenderer`'s. Call :meth:`close` when
    the view goes (its renderer holds a GL context).
    """

    def __init__(self, scene, width: int | None = None, height: int | None = None, *, camera: Camera | None = None,
                 controls: str = "orbit", method: str = "raster", samples: int = 1, srgb: bool = False,
                 budgets=None, shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION, backend: str | None = None,
                 spp: int = DEFAULT_SPP, max_bounces: int = DEFAULT_MAX_BOUNCES, seed: int = 0):
        self.method = check_method(method)
        self.path = PathOptions(spp, seed, max_bounces)  # checked before a context is made
        size = (width, height) if width and height else (scene.size or DEFAULT_SIZE)
        self.session = ViewSession(scene, controls, srgb=srgb, camera=camera)
        self.scene = scene
        self._settings = dict(samples=samples, srgb=srgb, budgets=budgets, shadow_resolution=shadow_resolution,
                              backend=backend)
        self.renderer = OffscreenRenderer(int(size[0]), int(size[1]), **self._settings)
        self.width, self.height = self.renderer.size
        self.seq = 0
        self.requests: list[str] = []  # front-end actions asked for by keys (help, screenshot, quit)
        self._cells: dict[tuple[int, int], OffscreenRenderer] = {}  # multi-view cells' renderers, by size

    @property
    def changes(self) -> int:
        """How many times what the view shows has changed (see :class:`ViewSession`)."""
        return self.session.changes

    @property
    def dragging(self) -> bool:
        return self.session.drag is not None

    # events in ----------------------------------------------------------------------
    def handle(self, event: dict, width: float | None = None, height: float | None = None) -> bool:
        """Apply one checked event (:func:`check_event`) whose coordinates are in a
        ``width`` x ``height`` view (default: the frame's size); True if what the
        view shows changed."""
        before = self.session.changes
        kind = event["type"]
        if "seq" in event:
            self.seq = max(self.seq, event["seq"])
        width = width or self.width
        height = height or self.height
        session = self.session
        if kind == "pointer_down":
            session.cursor = (event["x"], event["y"])
            session.button(BUTTONS.get(event["button"], "left"), True, "Shift" in event["modifiers"])
        elif kind == "pointer_move":
            session.move(event["x"], event["y"], width, height)
        elif kind == "pointer_up":
            session.move(event["x"], event["y"], width, height)
            session.button(BUTTONS.get(event["button"], "left"), False)
        elif kind == "wheel":
            session.scroll(-event["dy"] / WHEEL_STEP)
        elif kind == "key_down" and not {"Control", "Alt", "Meta"} & set(event["modifiers"]):
            name = key_name(event["key"])
            binding = session.press(name) if name is not None else None
            if binding is not None and binding.action in FRONT_END_ACTIONS:
                self.requests.append(binding.action)
        return session.changes != before

    # frames out ---------------------------------------------------------------------
    def request(self) -> FrameRequest:
        """What the view shows now, to :meth:`draw` (possibly in another thread)."""
        s = self.session
        grid = None
        if s.grid:
            rows, cols = grid_shape(4)
            grid = s.cameras((self.width / cols) / max(self.height / rows, 1))
        return FrameRequest(s.camera(), s.object_transform(), s.render_options(), grid, s.changes, self.seq)

    def draw(self, request: FrameRequest, still: bool = False) -> Drawn:
        """Render ``request``: rasterized, or with the view's method when ``still``
        (where the method cannot draw what the view shows, the ray tracer's
        ``ArgumentError`` naming it, the frame is rasterized: ``Drawn.method`` says
        which drew it)."""
        import time

        start = time.perf_counter()
        method = self.method if still else "raster"
        if request.grid is not None:
            image, method = self._grid(request), "raster"
        else:
            render = self.renderer.render
            args = (self.scene, request.camera, request.object_transform)
            options = request.options
            if method == "pathtrace":
                options = dict(_path_options(options), spp=self.path.spp, seed=self.path.seed,
                               max_bounces=self.path.max_bounces)
            try:
                image = render(*args, method=method, channels=3, **options)
            except ArgumentError:
                if method == "raster":
                    raise
                image = render(*args, method="raster", channels=3, **request.options)
            method = self.renderer.last_method or "raster"
        return Drawn(image, method, (time.perf_counter() - start) * 1000.0, request)

    def refine(self, request: FrameRequest) -> Refinement | None:
        """With method ``pathtrace``, the still view of ``request`` to path-trace in
        passes (:class:`Refinement`); None where the path tracer cannot draw it (the
        multi-view layout, or what it refuses by name: :meth:`draw` then rasterizes)."""
        if self.method != "pathtrace" or request.grid is not None:
            return None
        try:
            frame = self.renderer.accumulate(self.scene, request.camera, request.object_transform,
                                             seed=self.path.seed, max_bounces=self.path.max_bounces, channels=3,
                                             **_path_options(request.options))
        except ArgumentError:
            return None
        return Refinement(frame, request, pass_counts(self.path.spp))

    def _grid(self, request: FrameRequest) -> np.ndarray:
        """The multi-view layout: each camera in its cell, as the window lays them out."""
        image = np.zeros((self.height, self.width, 3), np.uint8)
        for camera, (x, y, w, h) in zip(request.grid, grid_viewports(len(request.grid), self.width, self.height)):
            if w <= 0 or h <= 0:
                continue
            cell = self._cells.get((w, h))
            if cell is None:
                cell = self._cells[(w, h)] = OffscreenRenderer(w, h, **self._settings)
            top = self.height - (y + h)
            image[top:top + h, x:x + w] = cell.render(self.scene, camera, request.object_transform, channels=3,
                                                      **request.options)
        return image

    def close(self) -> None:
        """Release the renderers (their GL contexts go back to the pool). Safe to
        call twice."""
        for r in [self.renderer, *self._cells.values()]:
            r.close()
        self._cells = {}

    def __enter__(self) -> "RemoteView":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def encode(image: np.ndarray, fmt: str, quality: int = 80) -> bytes:
    """An (H, W, 3) uint8 frame as ``"png"`` (lossless: the still picture, exact)
    or ``"jpeg"`` (``quality`` 1-100: a moving one, about a fifth of the bytes)."""
    out = io.BytesIO()
    picture = Image.fromarray(np.ascontiguousarray(image))
    if fmt == "png":
        picture.save(out, "PNG", compress_level=1)  # 8 ms at 640x480, against 17 ms for level 6
    elif fmt == "jpeg":
        picture.save(out, "JPEG", quality=int(quality))
    else:
        raise ArgumentError(f"format must be png or jpeg, got {fmt!r}")
    return out.getvalue()
