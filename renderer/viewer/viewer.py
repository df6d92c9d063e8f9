"""The interactive viewer: a GLFW window as one more target of the renderer.

The window's back buffer is drawn by the same passes as the offscreen images (the
viewer only clears it, sets the viewport and chooses the camera), so a screenshot is
exactly the image ``renderer render`` gives for the same view. The window reports
its events (:class:`~renderer.gl.window.WindowEvents`) to the viewer's ``on_*``
methods, which hand them to its :class:`~renderer.viewer.session.ViewSession` (the
orbit camera or the course's keys, and the view state: what the browser's views hold
too), so a test (or a script) can drive the viewer without a person at the keyboard.
What each key does is the table in :mod:`renderer.viewer.keys`.

Two sets of controls: ``"orbit"`` (a trackball about the scene's centre, pan, zoom)
and ``"course"`` (the key bindings of the course's HW2 viewer, through
:class:`renderer.controls.course.CourseControls`). See :func:`keys_help`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, RendererError
from ..gl.window import Window, WindowEvents
from ..render.frame_renderer import FrameRenderer
from ..render.options import DEFAULT_SIZE
from ..render.grid import grid_shape, grid_viewports

from ..render.passes import NormalsPass, normal_length_for
from ..render.shadows import DEFAULT_RESOLUTION as DEFAULT_SHADOW_RESOLUTION, check_resolution
from ..render.stereo import MODES as STEREO_MODES
from ..scene.camera import Camera
from ..scene.graph import Scene
from .keys import keys_help
from .session import CONTROLS, FRONT_END_ACTIONS, ViewSession


class Viewer(WindowEvents):
    """A window showing ``scene``; :meth:`run` is the event loop.

    ``width`` x ``height`` is the size of the image (default: the scene's ``size``,
    else 640x480); a side-by-side stereo window is twice as wide, each eye at the
    full size. ``controls`` is ``"orbit"`` or ``"course"``. ``stereo`` is ``None``,
    ``"side-by-side"`` or ``"anaglyph"``; with ``quad_buffer=True`` a stereo viewer
    asks for a quad-buffered window and, where GLFW and the driver give one, draws
    each eye into its own back buffer instead.

    :meth:`render_frame` draws into the back buffer, :meth:`read_back_buffer` reads
    it, :meth:`present` swaps; :meth:`screenshot` saves what is shown.
    """

    def __init__(self, scene: Scene, width: int | None = None, height: int | None = None, *,
                 controls: str = "orbit", samples: int = 1, stereo: str | None = None,
                 interocular: float | None = None, convergence: float | None = None,
                 quad_buffer: bool = True, srgb: bool = False, title: str | None = None,
                 visible: bool = True, vsync: bool = True, screenshot_dir=".", name: str | None = None,
                 grid_cameras=None, shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION):
        if stereo is not None and stereo not in STEREO_MODES:
            raise ArgumentError(f"stereo must be one of {', '.join(STEREO_MODES)}, got {stereo!r}")
        size = (width, height) if width and height else (scene.size or DEFAULT_SIZE)
        self.image_size = (int(size[0]), int(size[1]))
        self.scene = scene
        self.name = name or scene.name or "scene"
        self.stereo = stereo
        self.interocular = interocular
        self.convergence = convergence
        self.shadow_resolution = check_resolution(shadow_resolution)
        # What input does (the key table, the orbit camera or the course's keys, the
        # view state, multi-view): the session the browser's views hold too.
        self.session = ViewSession(scene, controls, srgb=srgb, grid_cameras=grid_cameras,
                                   grid_allowed=stereo is None)
        self.screenshot_dir = Path(screenshot_dir)

        w, h = self.image_size
        if stereo == "side-by-side":
            w *= 2
        self._title = title or f"renderer view - {self.name}"
        self.window = Window(w, h, self._title, samples=samples, stereo=bool(stereo) and quad_buffer,
                             visible=visible, vsync=vsync)
        self.quad_buffered = bool(stereo) and self.window.stereo
        self.session.cursor = self.window.cursor_pos()
        self._dirty = True
        self.frames = 0
        self.frame_ms = 0.0
        self._title_time = 0.0
        self.viewport = (0, 0, *self.window.framebuffer_size())
        self.last_screenshot: Path | None = None
        try:
            with self.window.ctx:
                self.renderer = FrameRenderer(self.window.gl)
        except BaseException:
            self.window.destroy()
            raise
        self.window.set_events(self)

    # what the session holds ----------------------------------------------------------
    controls = property(lambda self: self.session.controls)
    state = property(lambda self: self.session.state)
    orbit = property(lambda self: self.session.orbit)
    course = property(lambda self: self.session.course)
    grid_cameras = property(lambda self: self.session.grid_cameras)

    @property
    def grid(self) -> bool:
        return self.session.grid

    @grid.setter
    def grid(self, on: bool) -> None:
        self.session.grid = bool(on) and self.session.grid_allowed

    # window events ------------------------------------------------------------------
    def on_key(self, name: str) -> None:
        self.press(name)

    def on_char(self, char: str) -> None:
        self.press(char)

    def on_mouse_button(self, button: str, pressed: bool, shift: bool) -> None:
        self.session.button(button, pressed, shift)

    def on_cursor_pos(self, x: float, y: float) -> None:
        ww, wh = self.window.window_size()
        if self.session.move(x, y, ww, wh):
            self._dirty = True

    def on_scroll(self, dx: float, dy: float) -> None:
        if self.session.scroll(dy):
            self._dirty = True

    def on_framebuffer_size(self, width: int, height: int) -> None:
        self._dirty = True

    def on_refresh(self) -> None:
        self._dirty = True

    # keys: renderer.viewer.keys says which action each key runs -------------------
    def press(self, key: str) -> bool:
        """Apply one key by name (``"left"``, ``"escape"``, ``"f1"``, ...) or
        character; True if it did something."""
        binding = self.session.press(key)
        if binding is None:
            return False
        if binding.action in FRONT_END_ACTIONS:
            getattr(self, "_do_" + binding.action)(binding.argument)
        self._dirty = True
        return True

    def _do_quit(self, _) -> None:
        self.window.request_close()

    def _do_screenshot(self, _) -> None:
        print(f"wrote {self.screenshot()}")

    def _do_help(self, _) -> None:
        print(keys_help(self.controls))

    # what is drawn ------------------------------------------------------------------
    def camera(self) -> Camera:
        """The camera of the current view (the cyclopean eye, in stereo)."""
        return self.session.camera()

    def cameras(self) -> list[Camera]:
        """The cameras of the multi-view layout (key m), one per cell, row-major from
        the top left: the interactive one, then ``grid_cameras`` (default: front,
        top and side orthographic views of the whole scene)."""
        w, h = self.window.framebuffer_size()
        rows, cols = grid_shape(4)
        return self.session.cameras((w / cols) / max(h / rows, 1))

    def object_transform(self):
        return self.session.object_transform()

    def stereo_camera(self):
        """The :class:`~renderer.render.stereo.StereoCamera` of the current view; the
        convergence defaults to the depth of the pivot (orbit) or of the look-at
        point (course), the interocular distance to a 30th of it."""
        from ..render.stereo import DEFAULT_IOD_RATIO, StereoCamera

        camera = self.camera()
        convergence = self.convergence
        if convergence is None:
            if self.course is not None:
                centre = np.append(self.course.center, 1.0)
                convergence = max(-float((camera.view @ centre)[2]), 1e-6)
            else:
                convergence = self.orbit.distance
        interocular = self.interocular if self.interocular is not None else convergence / DEFAULT_IOD_RATIO
        return StereoCamera(camera, interocular, convergence)

    def _draw(self, camera: Camera, viewport: tuple[int, int, int, int]) -> None:
        frame = self.renderer.frame(self.scene, camera, viewport[2] / viewport[3], self.object_transform())
        frame.lights = [light for i, light in enumerate(frame.lights) if self.state.light_enabled(i)]
        normals = None
        if self.state.normal_lines is not None:
            normals = NormalsPass(self.state.normal_lines, normal_length_for(self.scene))
        self.renderer.draw_colour(self.scene, frame, self.state.options(), lambda: self.window.screen.use(viewport),
                                  shadow_resolution=self.shadow_resolution if self.state.shadows else None,
                                  normal_pass=normals)

    def render_frame(self) -> tuple[int, int, int, int]:
        """Draw the current view into the back buffer (not shown until
        :meth:`present`); returns the viewport, the whole framebuffer."""
        start = time.perf_counter()
        screen = self.window.screen
        with self.window.ctx:
            fw, fh = self.window.framebuffer_size()
            self.viewport = (0, 0, fw, fh)
            if fw <= 0 or fh <= 0:  # minimized
                return self.viewport
            screen.use(self.viewport)
            try:
                if self.stereo is None:
                    screen.clear(self.scene.background)
                    if self.grid:
                        cameras = self.cameras()
                        for camera, cell in zip(cameras, grid_viewports(len(cameras), fw, fh)):
                            self._draw(camera, cell)
                    else:
                        self._draw(self.camera(), self.viewport)
                else:
                    self._render_stereo(screen, fw, fh)
            finally:
                screen.finish()
        self.frame_ms = (time.perf_counter() - start) * 1000.0
        self.frames += 1
        self._dirty = False
        return self.viewport

    def _render_stereo(self, screen, fw, fh) -> None:
        background = self.scene.background
        left, right = self.stereo_camera().eyes
        if self.quad_buffered:
            for eye, buffer in ((left, "left"), (right, "right")):
                screen.select(buffer)
                screen.clear(background)
                self._draw(eye, (0, 0, fw, fh))
            screen.select("left")
        elif self.stereo == "side-by-side":
            screen.clear(background)
            half = fw // 2
            self._draw(left, (0, 0, half, fh))
            self._draw(right, (half, 0, fw - half, fh))
        else:  # anaglyph: red from the left eye, green and blue from the right
            screen.clear(background)
            screen.color_mask(True, False, False, False)
            self._draw(left, (0, 0, fw, fh))
            screen.color_mask(False, False, False, False)
            screen.clear_depth()  # depth only: every colour is masked
            screen.color_mask(False, True, True, False)
            self._draw(right, (0, 0, fw, fh))

    def read_back_buffer(self, buffer: str = "left") -> np.ndarray:
        """The back buffer as (H, W, 4) uint8, top row first: what :meth:`present`
        will show. Call after :meth:`render_frame` (a swap leaves the back buffer
        undefined). ``buffer="right"`` reads the right back buffer of a
        quad-buffered window."""
        if buffer == "right" and not self.quad_buffered:
            raise RendererError("this window has no right back buffer (not quad-buffered stereo)")
        with self.window.ctx:
            return self.window.screen.read(buffer)

    def shown_image(self) -> np.ndarray:
        """Render the current view and return what the window shows: the back
        buffer, or for a quad-buffered window both eyes composed as requested."""
        self.render_frame()
        if not self.quad_buffered:
            return self.read_back_buffer()
        from ..render.stereo import compose

        return compose(self.read_back_buffer("left"), self.read_back_buffer("right"), self.stereo)

    def screenshot(self, path=None) -> Path:
        """Save exactly what is shown (the view re-rendered into the back buffer and
        read back) as a PNG; the default name is ``SCENE-NNN.png`` in
        ``screenshot_dir``, never overwriting a file. Returns the path."""
        from ..io.images import save_png

        image = self.shown_image()
        if path is None:
            stem = Path(self.name).stem or "screenshot"
            n = 1
            while (self.screenshot_dir / f"{stem}-{n:03d}.png").exists():
                n += 1
            path = self.screenshot_dir / f"{stem}-{n:03d}.png"
        path = save_png(path, image[:, :, :3])
        self.last_screenshot = Path(path)
        return self.last_screenshot

    # the loop -----------------------------------------------------------------------
    def present(self) -> None:
        """Swap the back buffer to the front (waits for vertical sync if on)."""
        self.window.swap()

    def title(self) -> str:
        parts = [self._title, f"{self.frame_ms:.1f} ms/frame"]
        if self.stereo:
            parts.append(f"stereo {'quad-buffered' if self.quad_buffered else self.stereo}")
        if self.grid:
            parts.append("multi-view")
        parts.append(self.course.status() if self.course is not None else self.state.summary())
        if self.course is not None:
            parts.append(self.state.summary())
        return " | ".join(parts)

    def step(self, wait: float = 0.0) -> bool:
        """One turn of the loop: handle events (waiting up to ``wait`` seconds for
        one when nothing needs drawing), redraw and swap if anything changed.
        Returns False once the window should close."""
        if not self._dirty and wait > 0:
            self.window.wait(wait)
        else:
            self.window.poll()
        if self.window.should_close():
            return False
        if self._dirty:
            self.render_frame()
            self.present()
            now = time.perf_counter()
            if now - self._title_time > 0.25:
                self.window.set_title(self.title())
                self._title_time = now
        return not self.window.should_close()

    def run(self, max_frames: int | None = None) -> None:
        """The event loop, until Escape, ``q`` or the window's close button. A frame
        is drawn when something changed; with ``max_frames``, every turn draws one
        and the loop ends after that many."""
        self._dirty = True
        start = self.frames
        while self.step(wait=0.5):
            if max_frames is not None:
                if self.frames - start >= max_frames:
                    break
                self._dirty = True

    def close(self) -> None:
        """Release the GL objects and close the window. Safe to call twice."""
        window = getattr(self, "window", None)
        if window is None:
            return
        self.window = None
        try:
            if window.gl is not None:
                from ..gl.context import collect_garbage

                with window.ctx:
                    self.renderer.release()
                    collect_garbage(window.ctx)
        finally:
            window.destroy()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Viewer {self.name} {self.controls} stereo={self.stereo}>"
