"""The interactive viewer: a GLFW window as one more target of the renderer.

The window's default framebuffer is drawn by the same :class:`SceneDrawer` as the
offscreen images (the viewer only clears it, sets the viewport and chooses the
camera), so a screenshot is exactly the image ``renderer render`` gives for the same
view. Every GLFW callback calls a plain method (:meth:`Viewer.on_key`,
:meth:`Viewer.on_char`, :meth:`Viewer.on_mouse_button`, :meth:`Viewer.on_cursor_pos`,
:meth:`Viewer.on_scroll`, :meth:`Viewer.on_framebuffer_size`), and those call
:meth:`Viewer.press` and the :class:`OrbitCamera`, so a test (or a script) can drive
the viewer without a person at the keyboard.

Two sets of controls: ``"orbit"`` (a trackball about the scene's centre, pan, zoom)
and ``"course"`` (the key bindings of the course's HW2 viewer, through
:class:`renderer.course_controls.CourseControls`). See :func:`keys_help`.
"""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import transforms
from .camera import Camera
from .errors import RendererError
from .light import MAX_LIGHTS
from .material import ILLUMINATIONS, SHADINGS
from .scene import Scene


class _LazyGlfw:
    """``glfw``, imported on first use: ``renderer render`` and ``renderer view
    --help`` (which import this module for :func:`keys_help`) never load the GLFW
    library."""

    def __getattr__(self, name):
        import glfw as module

        return getattr(module, name)


glfw = _LazyGlfw()

CONTROLS = ("orbit", "course")
STEREO_MODES = ("side-by-side", "anaglyph")
ORBIT_KEY_DEGREES = 5.0  # an arrow key turns the orbit camera by this much
ZOOM_PER_STEP = 0.9  # one scroll step up brings the camera 10 % closer
DEFAULT_SIZE = (640, 480)

_COMMON_KEYS = [
    ("1 / 2 / 3", "flat / Gouraud / Phong shading for every object (0: each object's own)"),
    ("i", "next illumination model: phong, blinn-phong, torrance-sparrow, each object's own"),
    ("w", "wireframe on/off"),
    ("l", "all lights on/off"),
    ("F1 ... F12", "light 1 ... 12 on/off"),
    ("p", "save a screenshot (PNG of exactly what is shown)"),
    ("h", "print these keys"),
    ("Escape, q", "quit"),
]
_ORBIT_KEYS = [
    ("left drag", "orbit (trackball) about the scene's centre"),
    ("right / middle drag, shift + left drag", "pan"),
    ("scroll", "zoom"),
    ("arrows", f"orbit by {ORBIT_KEY_DEGREES:g} degrees"),
    ("+ / -", "zoom in / out"),
    ("r, Home", "reset the view"),
]
_COURSE_KEYS = [
    ("arrows", "view mode: rotate the eye about the origin by `amount` degrees; "
               "translate/scale mode: move/scale the scene by amount x 0.01"),
    ("+ / -", "amount + 1 / - 1 (starts at 5)"),
    ("v / t / s", "view / translate / scale mode"),
    ("r", "reset eye, up, amount, mode, translation and scale"),
]


def keys_help(controls: str | None = None) -> str:
    """The keys, as ``renderer view --help`` and the ``h`` key list them."""
    sections = []
    if controls in (None, "orbit"):
        sections.append(("orbit controls (default)", _ORBIT_KEYS))
    if controls in (None, "course"):
        sections.append(("course controls (--controls course, HW2's keys)", _COURSE_KEYS))
    sections.append(("both", _COMMON_KEYS))
    width = max(len(k) for _, keys in sections for k, _ in keys)
    lines = []
    for title, keys in sections:
        lines.append(f"{title}:")
        lines += [f"  {k.ljust(width)}  {v}" for k, v in keys]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------
def trackball_point(x: float, y: float, width: float, height: float) -> np.ndarray:
    """A window position (screen coordinates, y down) on the virtual trackball: a
    unit sphere filling the shorter side of the window, continued outside by
    Bell's hyperbolic sheet, in eye coordinates (x right, y up, z towards the
    viewer); returned as a unit vector."""
    r = min(width, height) / 2.0
    px = (x - width / 2.0) / r
    py = (height / 2.0 - y) / r
    d2 = px * px + py * py
    pz = math.sqrt(1.0 - d2) if d2 <= 0.5 else 0.5 / math.sqrt(d2)
    p = np.array([px, py, pz])
    return p / np.linalg.norm(p)


def trackball_rotation(x0, y0, x1, y1, width, height) -> np.ndarray:
    """The 3x3 eye-space rotation that turns the trackball point under (x0, y0)
    into the point under (x1, y1): the surface under the cursor follows it."""
    p0 = trackball_point(x0, y0, width, height)
    p1 = trackball_point(x1, y1, width, height)
    axis = np.cross(p0, p1)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return np.eye(3)
    angle = math.degrees(math.atan2(s, float(np.dot(p0, p1))))
    return transforms.rotate(axis, angle)[:3, :3]


class OrbitCamera:
    """A camera orbiting a pivot: view = translate(0, 0, -distance) @ rotation @
    translate(-pivot). Pure numpy.

    Started from the scene's own camera where it has one (the same view exactly,
    pivoting about the point of its line of sight at the depth of the scene's
    centre), else looking down -z at the centre of the scene's bounds from a
    distance at which the bounding sphere fills the height of the view."""

    def __init__(self, pivot, distance: float, rotation=None, fovy: float = 45.0, near: float | None = None,
                 far: float | None = None, aspect: float | None = None, radius: float = 1.0):
        self.fovy = float(fovy)
        self.near, self.far, self.aspect = near, far, aspect
        self.radius = float(radius)
        self._home = (np.array(pivot, dtype=np.float64).reshape(3), float(distance),
                      np.eye(3) if rotation is None else np.array(rotation, dtype=np.float64).reshape(3, 3))
        self.reset()

    @classmethod
    def from_scene(cls, scene: Scene) -> "OrbitCamera":
        bounds = scene.bounds()
        if bounds is None:
            centre, radius = np.zeros(3), 1.0
        else:
            centre = bounds.mean(axis=0)
            radius = max(float(np.linalg.norm(bounds[1] - bounds[0])) / 2.0, 1e-6)
        cam = scene.camera
        if cam is None:
            from .stereo import scene_camera

            try:
                cam = scene_camera(scene)
            except RendererError:
                cam = None
        if cam is not None:
            view = np.asarray(cam.view, dtype=np.float64)
            rot = view[:3, :3]
            eye = np.linalg.inv(view)[:3, 3]
            forward = -rot[2]
            depth = float(np.dot(centre - eye, forward))
            if depth <= radius * 1e-3:
                depth = float(np.linalg.norm(centre - eye)) or radius
            fovy = cam.fovy if cam.kind == "perspective" else 45.0
            return cls(eye + forward * depth, depth, rot, fovy, cam.near, cam.far, cam.aspect, radius)
        fovy = 45.0
        distance = radius / math.sin(math.radians(fovy) / 2.0)
        return cls(centre, distance, np.eye(3), fovy, None, None, None, radius)

    def reset(self) -> None:
        pivot, distance, rotation = self._home
        self.pivot = pivot.copy()
        self.distance = distance
        self.rotation = rotation.copy()

    def view_matrix(self) -> np.ndarray:
        r = np.eye(4)
        r[:3, :3] = self.rotation
        return transforms.translate(0.0, 0.0, -self.distance) @ r @ transforms.translate(*(-self.pivot))

    def camera(self) -> Camera:
        cam = Camera.perspective(self.fovy, aspect=self.aspect, near=self.near, far=self.far)
        return cam.set_view(self.view_matrix())

    def rotate(self, eye_rotation) -> None:
        """Turn the scene about the pivot by a 3x3 rotation given in eye space."""
        r = np.asarray(eye_rotation, dtype=np.float64)[:3, :3] @ self.rotation
        u, _, vt = np.linalg.svd(r)  # keep it a rotation however many drags follow
        self.rotation = u @ vt

    def drag(self, x0, y0, x1, y1, width, height) -> None:
        """A trackball drag in a window of ``width`` x ``height`` screen units."""
        self.rotate(trackball_rotation(x0, y0, x1, y1, width, height))

    def pan(self, dx: float, dy: float, height: float) -> None:
        """Move the view so that the pivot's plane follows a cursor moved by
        (dx, dy) screen units (y down) in a window ``height`` units tall."""
        per_unit = 2.0 * self.distance * math.tan(math.radians(self.fovy) / 2.0) / height
        right, up = self.rotation[0], self.rotation[1]
        self.pivot = self.pivot - dx * per_unit * right + dy * per_unit * up

    def zoom(self, steps: float) -> None:
        """Positive steps move closer (by ``ZOOM_PER_STEP`` each), negative away."""
        self.distance = max(self.distance * ZOOM_PER_STEP ** steps, self.radius * 1e-4)


# ------------------------------------------------------------------------------------
@dataclass
class ViewState:
    """What the keys change besides the camera. ``shading`` and ``illumination``
    (``None``: each material's own) and ``srgb`` are the overrides
    :meth:`SceneDrawer.draw` takes."""

    shading: str | None = None
    illumination: str | None = None
    srgb: bool = False
    wireframe: bool = False
    lights_on: bool = True
    lights_off: set = field(default_factory=set)  # indices of lights switched off

    def light_enabled(self, index: int) -> bool:
        return self.lights_on and index not in self.lights_off

    def summary(self) -> str:
        parts = [f"shading {self.shading or 'own'}", f"illumination {self.illumination or 'own'}"]
        if self.wireframe:
            parts.append("wireframe")
        if not self.lights_on:
            parts.append("lights off")
        elif self.lights_off:
            parts.append("lights off: " + ",".join(str(i + 1) for i in sorted(self.lights_off)))
        return ", ".join(parts)


class Viewer:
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
                 visible: bool = True, vsync: bool = True, screenshot_dir=".", name: str | None = None):
        from .gl.draw import SceneDrawer
        from .gl.window import Window

        if controls not in CONTROLS:
            raise ValueError(f"controls must be one of {', '.join(CONTROLS)}, got {controls!r}")
        if stereo is not None and stereo not in STEREO_MODES:
            raise ValueError(f"stereo must be one of {', '.join(STEREO_MODES)}, got {stereo!r}")
        size = (width, height) if width and height else (scene.size or DEFAULT_SIZE)
        self.image_size = (int(size[0]), int(size[1]))
        self.scene = scene
        self.name = name or scene.name or "scene"
        self.controls = controls
        self.stereo = stereo
        self.interocular = interocular
        self.convergence = convergence
        self.state = ViewState(srgb=srgb)
        self.screenshot_dir = Path(screenshot_dir)
        self.orbit = OrbitCamera.from_scene(scene)
        self.course = None
        if controls == "course":
            from .course_controls import CourseControls

            try:
                self.course = CourseControls.from_scene(scene)
            except ValueError as exc:
                raise RendererError(f"--controls course: {exc}") from None

        w, h = self.image_size
        if stereo == "side-by-side":
            w *= 2
        self._title = title or f"renderer view - {self.name}"
        self.window = Window(w, h, self._title, samples=samples, stereo=bool(stereo) and quad_buffer,
                             visible=visible, vsync=vsync)
        self.quad_buffered = bool(stereo) and self.window.stereo
        self._drag: str | None = None
        self._cursor = tuple(float(v) for v in glfw.get_cursor_pos(self.window.handle))
        self._dirty = True
        self.frames = 0
        self.frame_ms = 0.0
        self._title_time = 0.0
        self.viewport = (0, 0, *self.window.framebuffer_size())
        self.last_screenshot: Path | None = None
        try:
            with self.window.ctx:
                self.drawer = SceneDrawer(self.window.ctx)
        except BaseException:
            self.window.destroy()
            raise
        self._install_callbacks()

    # callbacks ----------------------------------------------------------------------
    def _install_callbacks(self) -> None:
        h = self.window.handle
        glfw.set_key_callback(h, self.on_key)
        glfw.set_char_callback(h, self.on_char)
        glfw.set_mouse_button_callback(h, self.on_mouse_button)
        glfw.set_cursor_pos_callback(h, self.on_cursor_pos)
        glfw.set_scroll_callback(h, self.on_scroll)
        glfw.set_framebuffer_size_callback(h, self.on_framebuffer_size)
        glfw.set_window_refresh_callback(h, self.on_refresh)

    def on_key(self, window, key, scancode, action, mods) -> None:
        """Keys without a character (Escape, arrows, Home, F-keys); the others
        arrive through :meth:`on_char`, whatever the keyboard layout."""
        if action in (glfw.PRESS, glfw.REPEAT):
            name = _special_keys().get(key)
            if name is not None:
                self.press(name)

    def on_char(self, window, codepoint) -> None:
        self.press(chr(codepoint))

    def on_mouse_button(self, window, button, action, mods) -> None:
        if self.course is not None:
            return  # the course's viewer has no mouse
        if action == glfw.PRESS:
            if button == glfw.MOUSE_BUTTON_LEFT and not mods & glfw.MOD_SHIFT:
                self._drag = "orbit"
            elif button in (glfw.MOUSE_BUTTON_LEFT, glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE):
                self._drag = "pan"
        elif action == glfw.RELEASE:
            self._drag = None

    def on_cursor_pos(self, window, x, y) -> None:
        x0, y0 = self._cursor
        self._cursor = (float(x), float(y))
        if self._drag is None or (x0, y0) == self._cursor:
            return
        ww, wh = self.window.window_size()
        if ww <= 0 or wh <= 0:
            return
        if self._drag == "orbit":
            self.orbit.drag(x0, y0, x, y, ww, wh)
        else:
            self.orbit.pan(x - x0, y - y0, wh)
        self._dirty = True

    def on_scroll(self, window, xoffset, yoffset) -> None:
        if self.course is None and yoffset:
            self.orbit.zoom(yoffset)
            self._dirty = True

    def on_framebuffer_size(self, window, width, height) -> None:
        self._dirty = True

    def on_refresh(self, window) -> None:
        self._dirty = True

    # keys ---------------------------------------------------------------------------
    def press(self, key: str) -> bool:
        """Apply one key by name (``"left"``, ``"escape"``, ``"f1"``, ...) or
        character; True if it did something."""
        handled = self._press(key)
        if handled:
            self._dirty = True
        return handled

    def _press(self, key: str) -> bool:
        s = self.state
        if key in ("escape", "q", "\x1b"):
            self.window.request_close()
            return True
        if self.course is not None and key in ("left", "right", "up", "down", "+", "-", "t", "s", "v", "r", "g"):
            self.course.press(key)
            return True
        if self.course is None:
            if key in ("left", "right", "up", "down"):
                axis = (0, 1, 0) if key in ("left", "right") else (1, 0, 0)
                sign = -1.0 if key in ("left", "up") else 1.0
                self.orbit.rotate(transforms.rotate(axis, sign * ORBIT_KEY_DEGREES))
                return True
            if key in ("+", "="):
                self.orbit.zoom(1)
                return True
            if key in ("-", "_"):
                self.orbit.zoom(-1)
                return True
            if key in ("r", "home"):
                self.orbit.reset()
                return True
        if key in ("1", "2", "3"):
            s.shading = SHADINGS[int(key) - 1]
            return True
        if key == "0":
            s.shading = None
            return True
        if key == "i":
            cycle = (*ILLUMINATIONS, None)
            s.illumination = cycle[(cycle.index(s.illumination) + 1) % len(cycle)]
            return True
        if key == "w":
            s.wireframe = not s.wireframe
            return True
        if key == "l":
            s.lights_on = not s.lights_on
            return True
        if len(key) >= 2 and key[0] == "f" and key[1:].isdigit():
            i = int(key[1:]) - 1
            if i < MAX_LIGHTS:
                s.lights_off ^= {i}
                return True
            return False
        if key == "p":
            path = self.screenshot()
            print(f"wrote {path}")
            return True
        if key == "h":
            print(keys_help(self.controls))
            return True
        return False

    # what is drawn ------------------------------------------------------------------
    def camera(self) -> Camera:
        """The camera of the current view (the cyclopean eye, in stereo)."""
        return self.course.camera() if self.course is not None else self.orbit.camera()

    def object_transform(self):
        return self.course.object_transform() if self.course is not None else None

    def stereo_camera(self):
        """The :class:`~renderer.stereo.StereoCamera` of the current view; the
        convergence defaults to the depth of the pivot (orbit) or of the look-at
        point (course), the interocular distance to a 30th of it."""
        from .stereo import DEFAULT_IOD_RATIO, StereoCamera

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

    def overrides(self) -> dict:
        s = self.state
        return {"shading": s.shading, "illumination": s.illumination, "srgb": s.srgb}

    def _frame(self, camera: Camera, aspect: float):
        frame = self.drawer.setup(self.scene, camera, aspect, self.object_transform())
        frame.lights = [light for i, light in enumerate(frame.lights) if self.state.light_enabled(i)]
        return frame

    def _draw(self, camera: Camera, viewport: tuple[int, int, int, int]) -> None:
        ctx = self.window.ctx
        ctx.viewport = viewport
        frame = self._frame(camera, viewport[2] / viewport[3])
        self.drawer.draw(frame, "color", self.overrides())

    def render_frame(self) -> tuple[int, int, int, int]:
        """Draw the current view into the back buffer (not shown until
        :meth:`present`); returns the viewport, the whole framebuffer."""
        start = time.perf_counter()
        ctx = self.window.ctx
        with ctx:
            fw, fh = self.window.framebuffer_size()
            self.viewport = (0, 0, fw, fh)
            if fw <= 0 or fh <= 0:  # minimized
                return self.viewport
            screen = ctx.screen
            screen.use()
            ctx.viewport = self.viewport
            ctx.wireframe = self.state.wireframe
            r, g, b = self.scene.background
            try:
                if self.stereo is None:
                    screen.clear(r, g, b, 1.0, depth=1.0)
                    self._draw(self.camera(), self.viewport)
                else:
                    self._render_stereo(screen, (r, g, b), fw, fh)
            finally:
                ctx.wireframe = False
                if screen.color_mask != (True, True, True, True):
                    self._masked(screen, (True, True, True, True))
            ctx.finish()
        self.frame_ms = (time.perf_counter() - start) * 1000.0
        self.frames += 1
        self._dirty = False
        return self.viewport

    def _render_stereo(self, screen, background, fw, fh) -> None:
        from .gl.window import GL_BACK_LEFT, GL_BACK_RIGHT

        r, g, b = background
        left, right = self.stereo_camera().eyes
        if self.quad_buffered:
            for eye, buffer in ((left, GL_BACK_LEFT), (right, GL_BACK_RIGHT)):
                self.window.draw_buffer(buffer)
                screen.clear(r, g, b, 1.0, depth=1.0)
                self._draw(eye, (0, 0, fw, fh))
            self.window.draw_buffer(GL_BACK_LEFT)
        elif self.stereo == "side-by-side":
            screen.clear(r, g, b, 1.0, depth=1.0)
            half = fw // 2
            self._draw(left, (0, 0, half, fh))
            self._draw(right, (half, 0, fw - half, fh))
        else:  # anaglyph: red from the left eye, green and blue from the right
            screen.clear(r, g, b, 1.0, depth=1.0)
            self._masked(screen, (True, False, False, False))
            self._draw(left, (0, 0, fw, fh))
            self._masked(screen, (False, False, False, False))
            screen.clear(depth=1.0)  # depth only: every colour is masked
            self._masked(screen, (False, True, True, False))
            self._draw(right, (0, 0, fw, fh))

    def _masked(self, screen, mask) -> None:
        # moderngl applies a framebuffer's colour mask when the framebuffer is used
        screen.color_mask = mask
        screen.use()

    def read_back_buffer(self, buffer: str = "left") -> np.ndarray:
        """The back buffer as (H, W, 4) uint8, top row first: what :meth:`present`
        will show. Call after :meth:`render_frame` (a swap leaves the back buffer
        undefined). ``buffer="right"`` reads the right back buffer of a
        quad-buffered window."""
        ctx = self.window.ctx
        with ctx:
            fw, fh = self.window.framebuffer_size()
            if buffer == "right":
                if not self.quad_buffered:
                    raise RendererError("this window has no right back buffer (not quad-buffered stereo)")
                data = _read_pixels(fw, fh, _GL_BACK_RIGHT)
            else:
                data = ctx.screen.read(viewport=(0, 0, fw, fh), components=4, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(fh, fw, 4)[::-1].copy()

    def shown_image(self) -> np.ndarray:
        """Render the current view and return what the window shows: the back
        buffer, or for a quad-buffered window both eyes composed as requested."""
        self.render_frame()
        if not self.quad_buffered:
            return self.read_back_buffer()
        from .stereo import compose

        return compose(self.read_back_buffer("left"), self.read_back_buffer("right"), self.stereo)

    def screenshot(self, path=None) -> Path:
        """Save exactly what is shown (the view re-rendered into the back buffer and
        read back) as a PNG; the default name is ``SCENE-NNN.png`` in
        ``screenshot_dir``, never overwriting a file. Returns the path."""
        from .image_io import save_png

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
        parts.append(self.course.status() if self.course is not None else self.state.summary())
        if self.course is not None:
            parts.append(self.state.summary())
        return " | ".join(parts)

    def step(self, wait: float = 0.0) -> bool:
        """One turn of the loop: handle events (waiting up to ``wait`` seconds for
        one when nothing needs drawing), redraw and swap if anything changed.
        Returns False once the window should close."""
        if self._dirty:
            glfw.poll_events()
        elif wait > 0:
            glfw.wait_events_timeout(wait)
        else:
            glfw.poll_events()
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
                from .gl.context import collect_garbage

                with window.ctx:
                    self.drawer.release()
                    collect_garbage(window.ctx)
        finally:
            window.destroy()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Viewer {self.name} {self.controls} stereo={self.stereo}>"


_SPECIAL: dict = {}


def _special_keys() -> dict:
    """GLFW key codes of the keys without a character, by the names :meth:`Viewer.press` takes."""
    if not _SPECIAL:
        _SPECIAL.update({glfw.KEY_ESCAPE: "escape", glfw.KEY_LEFT: "left", glfw.KEY_RIGHT: "right",
                         glfw.KEY_UP: "up", glfw.KEY_DOWN: "down", glfw.KEY_HOME: "home",
                         **{getattr(glfw, f"KEY_F{i}"): f"f{i}" for i in range(1, 13)}})
    return _SPECIAL


_GL_BACK_LEFT = 0x0402
_GL_BACK_RIGHT = 0x0403
_GL_READ_FRAMEBUFFER = 0x8CA8
_GL_PACK_ALIGNMENT = 0x0D05
_GL_RGBA = 0x1908
_GL_UNSIGNED_BYTE = 0x1401


def _read_pixels(width: int, height: int, buffer: int) -> bytes:
    """glReadPixels of one colour buffer of the default framebuffer (moderngl reads
    only the left one); the window's context must be current."""
    def fn(name, *argtypes):
        address = glfw.get_proc_address(name)
        if not address:
            raise RendererError(f"{name} is not available")
        return ctypes.CFUNCTYPE(None, *argtypes)(address)

    u, i = ctypes.c_uint, ctypes.c_int
    fn("glBindFramebuffer", u, u)(_GL_READ_FRAMEBUFFER, 0)
    fn("glReadBuffer", u)(buffer)
    fn("glPixelStorei", u, i)(_GL_PACK_ALIGNMENT, 1)
    out = ctypes.create_string_buffer(width * height * 4)
    fn("glReadPixels", i, i, i, i, u, u, ctypes.c_void_p)(0, 0, width, height, _GL_RGBA, _GL_UNSIGNED_BYTE, out)
    fn("glReadBuffer", u)(_GL_BACK_LEFT)  # as moderngl expects to find it
    return out.raw
