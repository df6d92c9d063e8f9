"""``renderer serve``: the viewer in a browser, rendered on the server.

:class:`ViewServer` is an aiohttp application: ``GET /`` is the page (``static/``:
one canvas and a small script), ``GET /viewer.js`` its script, ``GET /ws`` the
WebSocket of one tab. Every request must carry the server's token (``?token=``,
made at random when the server starts and printed in its URL, as Jupyter does);
any other is refused with 403. The server serves the one scene it was given, and
nothing from the disk but its own page.

Each tab gets a :class:`~renderer.web.view.RemoteView` of its own (its camera, its
view state, its renderer: a GL context), released when the tab goes. The tab's
events are applied as they arrive; its frames are made by one task per tab that
renders the view as it is when the last frame is done, so input arriving faster
than frames coalesces and no queue builds up behind a slow renderer, and a frame is
made only when something changed. Frames are JPEG while the view moves and PNG
once it has been still for ``still_after`` seconds (the last frame again,
losslessly, or, with ``method`` ``raytrace``/``auto``, the view drawn again by that
method). With ``pathtrace`` the still view is path-traced in passes of 1, 4, 16 ...
samples per pixel up to ``spp``, each adding to the last's samples
(:meth:`OffscreenRenderer.accumulate`, so the last pass has the bytes of
``render(method="pathtrace", spp=spp, seed=seed)``), each sent as it completes
(JPEG, ``spp`` in its header; the last PNG, ``still``); input that changes the
view stops it at once (within one sample per pixel) and the next frame is
rasterized. At most ``MAX_IN_FLIGHT`` frames are sent ahead of the page's
acknowledgements (a pass the page is too far behind for is not sent; its samples
are kept). All GL work runs in one thread, one render at a time: the
renderer (a GPU, or llvmpipe's threads) is one resource, which parallel contexts
would only share.

A message is a JSON object of at most ``MAX_EVENT_BYTES`` (:func:`check_event`);
anything else is dropped with a log line (logger ``renderer.web``), and a message
over ``MAX_MESSAGE_BYTES`` closes its tab's connection. The frames go to the page
as binary messages: a 4-byte big-endian length, a JSON header (``frame``, ``seq``:
the last event it includes, ``format``, ``still``, ``method``, ``render_ms``,
``status``; ``spp`` for a path-traced pass) and the image.
"""

from __future__ import annotations

import asyncio
import functools
import hmac
import ipaddress
import json
import logging
import secrets
import signal
import struct
import time
from concurrent.futures import ThreadPoolExecutor
from importlib import resources
from pathlib import Path

from ..errors import EventError, RendererError
from ..render.pathtrace.options import DEFAULT_MAX_BOUNCES
from ..viewer.keys import keys_help
from . import require
from .view import DEFAULT_SPP, STILL_AFTER, RemoteView, check_event, check_method, encode

log = logging.getLogger("renderer.web")

MAX_EVENT_BYTES = 4096  # a larger message is dropped
MAX_MESSAGE_BYTES = 1 << 20  # a larger one closes the connection (aiohttp reads no further)
MAX_IN_FLIGHT = 2  # frames sent and not yet acknowledged by the page
ACK_TIMEOUT = 5.0  # seconds to wait for an acknowledgement before sending anyway
DEFAULT_MAX_VIEWS = 8


def _static(name: str) -> str:
    return resources.files("renderer.web").joinpath("static", name).read_text(encoding="utf-8")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class ServerError(RendererError):
    """The server cannot start (the port is taken, the address is not this machine's)."""


class _Tab:
    """One WebSocket connection and its view."""

    def __init__(self, number: int, ws, view: RemoteView):
        self.number = number
        self.ws = ws
        self.view = view
        self.wake = asyncio.Event()  # set by every event and acknowledgement
        self.last_input = float("-inf")
        self.unanswered = False  # events arrived since the last still frame
        self.frames = 0  # frames sent
        self.drawn = 0  # frames drawn (a still frame sent again is not drawn again)
        self.screenshots = 0
        self.acked = 0  # the last frame the page acknowledged
        self.task: asyncio.Task | None = None
        self.closing = False
        self.refining = False  # path-tracing the still view
        self.cancelled = 0  # path-traced refinements stopped by input
        self.skipped = 0  # path-traced passes not sent because the page was behind
        self.stopped_at = None  # the samples per pixel the last stopped refinement had taken


class ViewServer:
    """Serves ``scene`` to browsers. ``size``, ``controls``, ``method``, ``samples``,
    ``srgb``, ``budgets``, ``shadow_resolution``, ``backend``, ``spp``,
    ``max_bounces`` and ``seed`` (the path tracer's) are each tab's
    :class:`~renderer.web.view.RemoteView`'s; ``host`` and ``port`` (0: any free
    one) where it listens; ``token`` (default: a random one) what every request
    must carry; ``quality`` the JPEG quality of moving frames; ``max_views`` how
    many tabs may be open at once.

    ``await start()`` listens and returns the URL (with the token); ``await
    stop()`` closes every tab and the listener; :meth:`run` does both around a wait
    for SIGINT or SIGTERM.
    """

    def __init__(self, scene, size=None, *, controls: str = "orbit", method: str = "raster", samples: int = 1,
                 srgb: bool = False, budgets=None, shadow_resolution: int = 1024, backend: str | None = None,
                 host: str = "127.0.0.1", port: int = 8000, token: str | None = None, quality: int = 80,
                 max_views: int = DEFAULT_MAX_VIEWS, still_after: float = STILL_AFTER, name: str | None = None,
                 spp: int = DEFAULT_SPP, max_bounces: int = DEFAULT_MAX_BOUNCES, seed: int = 0):
        require("aiohttp", "web", "renderer serve")
        from aiohttp import web

        self._aiohttp = web
        self.scene = scene
        self.view_args = dict(controls=controls, method=check_method(method), samples=samples, srgb=srgb,
                              budgets=budgets, shadow_resolution=shadow_resolution, backend=backend,
                              spp=spp, max_bounces=max_bounces, seed=seed)
        self.size = size
        self.host, self.port = host, int(port)
        self.token = token or secrets.token_urlsafe(24)
        self.quality = int(quality)
        self.max_views = int(max_views)
        self.still_after = float(still_after)
        self.name = name or getattr(scene, "name", None) or "scene"
        self.tabs: dict[int, _Tab] = {}
        self.opened = 0  # tabs opened so far
        self._gl_thread = ThreadPoolExecutor(1, thread_name_prefix="renderer-gl")
        self._runner = None
        self.url: str | None = None
        self._page = _static("index.html")
        self._script = _static("viewer.js")

    # GL work, in the one thread ----------------------------------------------------
    async def _gl(self, fn, *args, **kwargs):
        return await asyncio.get_running_loop().run_in_executor(self._gl_thread, functools.partial(fn, *args, **kwargs))

    def check(self) -> None:
        """Make one view and draw one frame (still, with the method): a size the
        budget refuses, no OpenGL, or a method that cannot draw the scene fails here,
        before the server listens, not in the first tab."""
        with RemoteView(self.scene, *(self.size or (None, None)), **self.view_args) as view:
            refinement = view.refine(view.request())  # pathtrace: one sample, not all of --spp
            if refinement is not None:
                refinement.step()
            else:
                view.draw(view.request(), still=True)

    # HTTP ---------------------------------------------------------------------------
    def _app(self):
        web = self._aiohttp

        @web.middleware
        async def token_required(request, handler):
            given = request.query.get("token", "")
            if not hmac.compare_digest(given.encode("utf-8", "replace"), self.token.encode()):
                log.info("refused %s %s from %s: no valid token", request.method, request.path, request.remote)
                return web.Response(status=403, text="403: Forbidden (this URL needs the token that "
                                                     "`renderer serve` printed)\n")
            response = await handler(request)
            response.headers["Cache-Control"] = "no-store"
            response.headers["Referrer-Policy"] = "no-referrer"
            response.headers["X-Content-Type-Options"] = "nosniff"
            return response

        app = web.Application(middlewares=[token_required], client_max_size=MAX_EVENT_BYTES)
        app.router.add_get("/", self._index)
        app.router.add_get("/viewer.js", self._viewer_js)
        app.router.add_get("/ws", self._websocket)
        return app

    async def _index(self, request):
        width, height = self._frame_size()
        page = (self._page.replace("__TOKEN__", self.token).replace("__WIDTH__", str(width))
                .replace("__HEIGHT__", str(height)).replace("__TITLE__", _html(self.name)))
        response = self._aiohttp.Response(text=page, content_type="text/html")
        response.headers["Content-Security-Policy"] = (
            f"default-src 'none'; script-src 'self'; connect-src 'self' ws://{request.host} wss://{request.host}; "
            "img-src 'self' blob: data:; "
            "style-src 'unsafe-inline'; frame-ancestors 'none'")
        return response

    async def _viewer_js(self, request):
        return self._aiohttp.Response(text=self._script, content_type="text/javascript")

    def _frame_size(self) -> tuple[int, int]:
        from ..render.options import DEFAULT_SIZE

        w, h = self.size or self.scene.size or DEFAULT_SIZE
        return int(w), int(h)

    # one tab ------------------------------------------------------------------------
    async def _websocket(self, request):
        web = self._aiohttp
        if len(self.tabs) >= self.max_views:
            log.warning("refused a view from %s: %d views are open (--max-views)", request.remote, len(self.tabs))
            return web.Response(status=503, text=f"503: {len(self.tabs)} views are open, the most this server "
                                                 "allows (--max-views)\n")
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES, heartbeat=30.0)
        await ws.prepare(request)
        self.opened += 1
        number = self.opened
        try:
            view = await self._gl(RemoteView, self.scene, *(self.size or (None, None)), **self.view_args)
        except RendererError as exc:
            log.error("view %d: %s", number, exc)
            await ws.send_str(json.dumps({"error": str(exc)}))
            await ws.close()
            return ws
        tab = self.tabs[number] = _Tab(number, ws, view)
        log.info("view %d opened (%s), %d open", number, request.remote, len(self.tabs))
        tab.task = asyncio.create_task(self._frames(tab))
        try:
            async for message in ws:
                if message.type == web.WSMsgType.TEXT:
                    self._receive(tab, message.data)
                elif message.type == web.WSMsgType.BINARY:
                    log.warning("view %d: dropped a binary message of %d bytes", number, len(message.data))
                elif message.type == web.WSMsgType.ERROR:
                    log.warning("view %d: connection closed: %s", number, ws.exception())
        finally:
            await self._close_tab(tab)
        return ws

    def _receive(self, tab: _Tab, text: str) -> None:
        """Apply one message from the page, or drop it with a log line."""
        if len(text) > MAX_EVENT_BYTES:
            log.warning("view %d: dropped a message of %d characters (at most %d)", tab.number, len(text),
                        MAX_EVENT_BYTES)
            return
        try:
            event = check_event(json.loads(text))
        except (ValueError, RecursionError, EventError) as exc:  # json's errors are ValueErrors
            log.warning("view %d: dropped a malformed message: %s", tab.number, str(exc)[:200])
            return
        if event["type"] == "ack":
            tab.acked = max(tab.acked, min(event["frame"], tab.frames))
        else:
            tab.last_input = time.monotonic()
            tab.unanswered = True
            tab.view.handle(event)
        tab.wake.set()

    async def _close_tab(self, tab: _Tab) -> None:
        """Stop the tab's frames, release its view, and forget it (once)."""
        if tab.closing:
            return
        tab.closing = True
        if tab.task is not None:
            tab.task.cancel()
            await asyncio.gather(tab.task, return_exceptions=True)
        try:
            await self._gl(tab.view.close)  # after any render of it still running in the GL thread
            if not tab.ws.closed:
                await tab.ws.close()
        finally:
            self.tabs.pop(tab.number, None)
        log.info("view %d closed, %d open", tab.number, len(self.tabs))

    async def _wait(self, tab: _Tab, timeout: float | None) -> None:
        tab.wake.clear()
        try:
            await asyncio.wait_for(tab.wake.wait(), timeout)
        except asyncio.TimeoutError:
            pass

    async def _frames(self, tab: _Tab) -> None:
        """Make the tab's frames: one when the view changed, JPEG while it moves;
        when it has been still for ``still_after`` seconds, a PNG of it (drawn again
        by the view's method unless that is raster)."""
        view = tab.view
        shown = None  # the Drawn last sent
        still_sent = False
        try:
            while True:
                for action in view.requests:
                    await self._front_end(tab, action)
                view.requests.clear()
                if shown is not None and view.changes == shown.request.changes:
                    if still_sent and not tab.unanswered:
                        await self._wait(tab, None)
                        continue
                    idle = time.monotonic() - tab.last_input
                    if idle < self.still_after or view.dragging:
                        await self._wait(tab, max(self.still_after - idle, 0.01))
                        continue
                    if not still_sent and view.method == "pathtrace":  # passes of growing spp, then the PNG
                        refined = await self._refine(tab, shown.request)
                        if refined is None:
                            continue  # input came: the next frame is rasterized
                        shown = refined
                    elif not still_sent and view.method != "raster":  # refine: the still view drawn by its method
                        refined = await self._gl(view.draw, shown.request, still=True)
                        tab.drawn += 1
                        if view.changes != shown.request.changes:
                            continue  # moved meanwhile: that picture is out of date
                        shown = refined
                    shown.request.seq = view.seq  # what came since changed nothing: this frame answers it
                    await self._send(tab, shown, "png", still=True)
                    still_sent = True
                    continue
                while tab.frames - tab.acked >= MAX_IN_FLIGHT:  # the page is behind: draw nothing yet
                    before = tab.acked
                    await self._wait(tab, ACK_TIMEOUT)
                    if tab.acked == before and tab.frames - tab.acked >= MAX_IN_FLIGHT:
                        tab.acked = tab.frames - MAX_IN_FLIGHT + 1  # no acknowledgement: go on
                shown = await self._gl(view.draw, view.request())
                tab.drawn += 1
                still_sent = False
                if time.monotonic() - tab.last_input >= self.still_after and not view.dragging \
                        and view.changes == shown.request.changes and view.method == "raster":
                    await self._send(tab, shown, "png", still=True)  # no input lately: the still picture at once
                    still_sent = True
                else:
                    await self._send(tab, shown, "jpeg", still=False)
        except asyncio.CancelledError:
            raise
        except (ConnectionError, RuntimeError) as exc:  # the tab went while a frame was on its way
            log.info("view %d: %s", tab.number, exc)
        except Exception:
            log.exception("view %d: its frames stopped", tab.number)
            await tab.ws.close()

    async def _refine(self, tab: _Tab, request):
        """Path-trace the still view of ``request`` in passes of 1, 4, 16 ... samples
        per pixel up to the view's ``spp``, each adding to the last's samples, one
        sample per pixel per job of the GL thread (other tabs' frames come between);
        each pass but the last is sent as it completes (JPEG; skipped, its samples
        kept, while ``MAX_IN_FLIGHT`` frames are unacknowledged). Returns the last
        pass (the caller sends it as the PNG), or None as soon as input changed the
        view, started a drag or asked for a front-end action: what is left is not
        traced. Where the path tracer cannot draw the view, the view's rasterized
        still frame."""
        view = tab.view
        refinement = await self._gl(view.refine, request)
        if refinement is None:
            tab.drawn += 1
            return await self._gl(view.draw, request, still=True)

        def interrupted() -> bool:
            return view.changes != request.changes or view.dragging or bool(view.requests)

        tab.refining = True
        try:
            while not interrupted():
                if not refinement.due:
                    await self._gl(refinement.step)
                    continue
                if refinement.final:
                    drawn = await self._gl(refinement.drawn)
                    tab.drawn += 1
                    while tab.frames - tab.acked >= MAX_IN_FLIGHT and not interrupted():
                        before = tab.acked
                        await self._wait(tab, ACK_TIMEOUT)
                        if tab.acked == before and tab.frames - tab.acked >= MAX_IN_FLIGHT and not interrupted():
                            tab.acked = tab.frames - MAX_IN_FLIGHT + 1  # no acknowledgement: go on
                    return None if interrupted() else drawn
                if tab.frames - tab.acked >= MAX_IN_FLIGHT:
                    refinement.shown += 1  # the page is behind: not this pass (its samples stay)
                    tab.skipped += 1
                    continue
                drawn = await self._gl(refinement.drawn)
                tab.drawn += 1
                if interrupted():
                    break
                drawn.request.seq = view.seq  # what came since changed nothing
                await self._send(tab, drawn, "jpeg", still=False)
            tab.cancelled += 1
            tab.stopped_at = refinement.done
            log.debug("view %d: path tracing stopped at %d spp by input", tab.number, refinement.done)
            return None
        finally:
            tab.refining = False

    async def _send(self, tab: _Tab, drawn, fmt: str, still: bool, save: str | None = None) -> None:
        data = await self._gl(encode, drawn.image, fmt, self.quality)
        if still and drawn.request.seq == tab.view.seq:
            tab.unanswered = False
        tab.frames += 1
        header = {"frame": tab.frames, "drawn": tab.drawn, "seq": drawn.request.seq, "format": fmt, "still": still,
                  "method": drawn.method, "render_ms": round(drawn.ms, 2), "width": drawn.image.shape[1],
                  "height": drawn.image.shape[0], "status": tab.view.session.status()}
        if drawn.spp is not None:
            header["spp"] = drawn.spp
        if save:
            header["save"] = save
        head = json.dumps(header).encode()
        await tab.ws.send_bytes(struct.pack(">I", len(head)) + head + data)

    async def _front_end(self, tab: _Tab, action: str) -> None:
        """The key table's actions that are the page's: help (the key list),
        screenshot (the still picture, downloaded by the page); quit closes
        nothing: the server goes on for the other tabs."""
        if action == "help":
            await tab.ws.send_str(json.dumps({"help": keys_help(tab.view.session.controls)}))
        elif action == "screenshot":
            drawn = await self._gl(tab.view.draw, tab.view.request(), still=True)
            tab.screenshots += 1
            stem = Path(self.name).stem or "screenshot"
            await self._send(tab, drawn, "png", still=True, save=f"{stem}-{tab.screenshots:03d}.png")

    # the server ---------------------------------------------------------------------
    async def start(self) -> str:
        """Listen on ``host``:``port``; returns the URL with the token."""
        web = self._aiohttp
        self._runner = web.AppRunner(self._app(), handle_signals=False, access_log=None,
                                     shutdown_timeout=2.0)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        try:
            await site.start()
        except OSError as exc:
            await self._runner.cleanup()
            raise ServerError(f"cannot listen on {self.host}:{self.port}: {exc.strerror or exc}"
                              + ("; choose another with --port" if self.port else "")) from None
        sockets = self._runner.addresses
        port = sockets[0][1] if sockets else self.port
        self.port = port
        host = f"[{self.host}]" if ":" in self.host else self.host
        self.url = f"http://{host}:{port}/?token={self.token}"
        return self.url

    async def stop(self) -> None:
        """Close every tab (their renderers too) and stop listening."""
        for tab in list(self.tabs.values()):
            await tab.ws.close(code=1001, message=b"server stopped")
            await self._close_tab(tab)
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None
        self._gl_thread.shutdown(wait=True)

    def run(self, on_start=None) -> str:
        """Serve until SIGINT (Ctrl-C) or SIGTERM, then stop cleanly; ``on_start(url)``
        is called once the server listens. Returns the name of the signal."""

        async def main():
            loop = asyncio.get_running_loop()
            stopped = asyncio.Event()
            caught = []

            def stop(sig):
                caught.append(signal.Signals(sig).name)
                stopped.set()

            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.add_signal_handler(sig, stop, sig)
            try:
                url = await self.start()
                if on_start is not None:
                    on_start(url)
                await stopped.wait()
            finally:
                await self.stop()
            return caught[0]

        return asyncio.run(main())


def _html(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
