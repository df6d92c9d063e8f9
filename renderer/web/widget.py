""":class:`Widget`: the viewer in a Jupyter notebook, on jupyter_rfb's remote frame
buffer (the kernel renders, the notebook shows JPEG frames while the view moves
and a PNG once it is still, and sends the mouse, wheel and keys back).

It is a :class:`~renderer.web.view.RemoteView` behind jupyter_rfb's
``handle_event`` and ``get_frame``: the controls and the renderer of
``renderer serve``, and of ``renderer view``'s key table.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import EventError
from ..render.pathtrace.options import DEFAULT_MAX_BOUNCES
from ..render.shadows import DEFAULT_RESOLUTION as DEFAULT_SHADOW_RESOLUTION
from . import require
from .view import DEFAULT_SPP, STILL_AFTER, RemoteView, check_event

require("jupyter_rfb", "notebook", "renderer.Widget")
from jupyter_rfb import RemoteFrameBuffer  # noqa: E402

log = logging.getLogger("renderer.web")


class Widget(RemoteFrameBuffer):
    """A notebook widget showing ``scene`` from ``camera`` (default: the scene's
    own), ``size`` = (width, height) pixels (default: the scene's ``size``, else
    640x480), with the orbit controls (mouse) or ``controls="course"`` (the HW2
    keys) and the keys of ``renderer view``. ``method``, ``samples``, ``srgb``,
    ``budgets``, ``shadow_resolution``, ``backend``, ``spp`` and ``max_bounces`` are those of
    :class:`~renderer.web.view.RemoteView` (``method="pathtrace"``: the still view
    is path-traced in one pass of ``spp`` samples, not progressively as ``renderer
    serve`` does); other keyword arguments go to
    jupyter_rfb (``quality``, ``max_buffered_frames`` ...).

    :meth:`handle_event` takes jupyter_rfb's events (the notebook sends them; a
    script may too), :meth:`get_frame` renders the view, :meth:`snapshot` returns
    the current frame as an (H, W, 3) uint8 array. :meth:`close` releases the
    renderer.
    """

    def __init__(self, scene, camera=None, size=None, *, controls: str = "orbit", method: str = "raster",
                 samples: int = 1, srgb: bool = False, budgets=None,
                 shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION, backend: str | None = None,
                 spp: int = DEFAULT_SPP, max_bounces: int = DEFAULT_MAX_BOUNCES, **kwargs):
        width, height = size if size is not None else (None, None)
        view = RemoteView(scene, width, height, camera=camera, controls=controls, method=method, samples=samples,
                          srgb=srgb, budgets=budgets, shadow_resolution=shadow_resolution, backend=backend,
                          spp=spp, max_bounces=max_bounces)
        kwargs.setdefault("css_width", f"{view.width}px")
        kwargs.setdefault("css_height", f"{view.height}px")
        kwargs.setdefault("resizable", False)
        super().__init__(**kwargs)
        self.view = view
        self._element = (float(view.width), float(view.height))  # the size the notebook shows it at
        self._drawn = None  # the last Drawn, and whether it was drawn still
        self._still_pending = None  # the timer that draws the still view with the method
        self._still = True
        self._snapshot_display = False

    # events in ----------------------------------------------------------------------
    def handle_event(self, event) -> None:
        """One jupyter_rfb event (a dict): pointer, wheel and key events move the
        view; ``resize`` says the size it is shown at; ``close`` releases it."""
        try:
            event = check_event(event)
        except EventError as exc:
            log.warning("Widget: dropped an event: %s", exc)
            return
        kind = event["type"]
        if kind == "resize":
            if event["width"] > 0 and event["height"] > 0:
                self._element = (event["width"], event["height"])
            return
        if kind == "close":
            self.view.close()
            return
        if self.view.handle(event, *self._element):
            self.request_draw()
            self._schedule_still()

    def _schedule_still(self) -> None:
        """With a method other than raster, draw the view with it once it has been
        still for a quarter of a second (jupyter_rfb then sends that frame)."""
        self._still = False
        if self.view.method == "raster":
            return
        import asyncio

        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # no event loop (a script): snapshot() draws it still
            return
        if self._still_pending is not None:
            self._still_pending.cancel()
        self._still_pending = loop.call_later(STILL_AFTER, self._become_still)

    def _become_still(self) -> None:
        self._still_pending = None
        self._still = True
        self.request_draw()

    # frames out ---------------------------------------------------------------------
    def _frame(self, still: bool) -> np.ndarray:
        still = still and self.view.method != "raster"
        drawn = self._drawn
        if drawn is None or drawn[0].request.changes != self.view.changes or (still and not drawn[1]):
            drawn = self._drawn = (self.view.draw(self.view.request(), still=still), still)
        return drawn[0].image

    def get_frame(self) -> np.ndarray:
        """The view as it is now (jupyter_rfb calls this to draw): rasterized while
        it moves, with the method once it has been still."""
        return self._frame(self._still)

    def snapshot(self, pixel_ratio=None):
        """The current frame as an (H, W, 3) uint8 array (drawn now if the view
        changed since the last one)."""
        if self._snapshot_display:  # jupyter_rfb's own use: the picture of the cell's output
            return RemoteFrameBuffer.snapshot(self)
        return self._frame(still=True).copy()

    def _repr_mimebundle_(self, **kwargs):
        self._snapshot_display = True
        try:
            return super()._repr_mimebundle_(**kwargs)
        finally:
            self._snapshot_display = False

    def close(self, *args, **kwargs) -> None:
        """Close the widget's views and release its renderer."""
        super().close(*args, **kwargs)
        self.view.close()

