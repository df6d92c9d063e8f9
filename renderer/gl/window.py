"""A GLFW window as a render target: an OpenGL 3.3 core context with a
double-buffered default framebuffer (drawn into the back buffer, then swapped),
vsync, and quad-buffered stereo where GLFW and the driver offer it.

The moderngl context on the window's GL context is made by
:func:`renderer.gl.context.create_window_context`, the package's one place that
creates contexts; this module only opens the window and hands moderngl a loader that
resolves GL functions through GLFW and makes the window current when the context is
entered (``with ctx:``). Every GLFW call must be made on the main thread.
"""

from __future__ import annotations

import contextlib
import ctypes
import os

import glfw
import numpy as np

from ..errors import GLUnavailableError
from .context import GLContext, create_window_context
from .platforms import BEFORE_HEADLESS

NO_DISPLAY = ("no display: renderer view needs a window system (DISPLAY is not set); "
              "use `renderer render SCENE` for images")

GL_BACK_LEFT = 0x0402
GL_BACK_RIGHT = 0x0403
GL_BACK = 0x0405
_GL_READ_FRAMEBUFFER = 0x8CA8
_GL_PACK_ALIGNMENT = 0x0D05
_GL_RGBA = 0x1908
_GL_UNSIGNED_BYTE = 0x1401

_users = 0  # open windows; GLFW is terminated when the last one closes


@contextlib.contextmanager
def _quiet_glfw():
    """GLFW errors are returned (through :func:`_last_error`) instead of being
    warned about: a failed attempt at a stereo or multisampled window is expected."""
    saved = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        yield
    finally:
        glfw.ERROR_REPORTING = saved


def _last_error() -> str:
    try:
        code, description = glfw.get_error()
    except Exception:
        return "unknown GLFW error"
    if not code:
        return "unknown GLFW error"
    if isinstance(description, bytes):
        description = description.decode("utf-8", "replace")
    return (description or f"GLFW error {code:#x}").strip().splitlines()[0]


def _acquire_glfw() -> None:
    global _users
    if _users == 0:
        if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
            raise GLUnavailableError(NO_DISPLAY)
        with _quiet_glfw():
            glfw.get_error()  # clear
            if not glfw.init():
                raise GLUnavailableError(
                    f"no display: the window system cannot be opened ({_last_error()}); "
                    "use `renderer render SCENE` for images")
    _users += 1


def _release_glfw() -> None:
    global _users
    _users = max(0, _users - 1)
    if _users == 0:
        glfw.terminate()


_egl = None


def _drop_current_egl_context() -> None:
    """Leave no EGL context current on this thread. libglvnd keeps one current
    context per thread and refuses ``glXMakeCurrent`` (X error BadAccess, which
    ends the process) while an EGL context is current -- as one is after a
    headless context was created and released outside a ``with ctx:`` block."""
    global _egl
    if _egl is None:
        try:  # only if libEGL is already loaded: nothing to undo otherwise
            _egl = ctypes.CDLL("libEGL.so.1", mode=os.RTLD_NOLOAD | os.RTLD_LOCAL)
        except OSError:
            return
        _egl.eglGetCurrentContext.restype = ctypes.c_void_p
        _egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
        _egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
        _egl.eglMakeCurrent.restype = ctypes.c_uint
    if _egl.eglGetCurrentContext():
        _egl.eglMakeCurrent(_egl.eglGetCurrentDisplay(), None, None, None)


def _release_current_window() -> None:
    """Leave no window context current on this thread, before a headless EGL
    context is made current (see :data:`renderer.gl.platforms.BEFORE_HEADLESS`);
    a window's code makes its context current again before it draws
    (:func:`make_current`)."""
    if _users and glfw.get_current_context():
        glfw.make_context_current(None)


BEFORE_HEADLESS.append(_release_current_window)


def make_current(handle) -> None:
    """Make a GLFW window's context current on this thread (the main thread).

    Always really rebinds it (releasing it first if GLX believes it is still
    current): a headless context used meanwhile (OSMesa, which shares Mesa's
    dispatch table with GLX's driver without telling GLX, or EGL) leaves GLX's
    record of the current context stale, and ``glXMakeCurrent`` of the context it
    thinks is current does nothing -- after which drawing or swapping crashes."""
    _drop_current_egl_context()
    if _same(glfw.get_current_context(), handle):
        glfw.make_context_current(None)
    glfw.make_context_current(handle)


def _same(a, b) -> bool:
    """Whether two GLFW window pointers are the same window (False for NULL)."""
    try:
        return ctypes.addressof(a.contents) == ctypes.addressof(b.contents)
    except (ValueError, AttributeError):
        return False


class _GlfwLoader:
    """What moderngl needs of a context it did not create: GL function addresses
    (through ``glfwGetProcAddress``) and a way to make the context current."""

    def __init__(self, handle):
        self.handle = handle

    def load_opengl_function(self, name: str) -> int:
        return glfw.get_proc_address(name) or 0

    def __enter__(self):
        make_current(self.handle)

    def __exit__(self, *exc):
        pass  # the window's context stays current: GLFW windows expect it

    def release(self):
        pass


_KEY_NAMES: dict[int, str] = {}


def key_names() -> dict[int, str]:
    """GLFW key codes of the keys without a character, by the names the viewer's
    key table uses (``"escape"``, ``"left"``, ``"home"``, ``"f1"`` ...)."""
    if not _KEY_NAMES:
        _KEY_NAMES.update({glfw.KEY_ESCAPE: "escape", glfw.KEY_LEFT: "left", glfw.KEY_RIGHT: "right",
                           glfw.KEY_UP: "up", glfw.KEY_DOWN: "down", glfw.KEY_HOME: "home",
                           **{getattr(glfw, f"KEY_F{i}"): f"f{i}" for i in range(1, 13)}})
    return _KEY_NAMES


_BUTTON_NAMES = {glfw.MOUSE_BUTTON_LEFT: "left", glfw.MOUSE_BUTTON_RIGHT: "right", glfw.MOUSE_BUTTON_MIDDLE: "middle"}


class WindowEvents:
    """What a window reports, in words rather than GLFW codes; a viewer subclasses
    it. Keys with a character arrive through :meth:`on_char` whatever the keyboard
    layout; the others (Escape, arrows, Home, F-keys) through :meth:`on_key`, by
    name, when pressed or repeated."""

    def on_key(self, name: str) -> None: ...
    def on_char(self, char: str) -> None: ...
    def on_mouse_button(self, button: str, pressed: bool, shift: bool) -> None: ...
    def on_cursor_pos(self, x: float, y: float) -> None: ...
    def on_scroll(self, dx: float, dy: float) -> None: ...
    def on_framebuffer_size(self, width: int, height: int) -> None: ...
    def on_refresh(self) -> None: ...


def read_pixels(width: int, height: int, buffer: int) -> bytes:
    """glReadPixels of one colour buffer of the default framebuffer (moderngl reads
    only the left one), RGBA bytes, bottom row first; the window's context must be current."""
    def fn(name, *argtypes):
        address = glfw.get_proc_address(name)
        if not address:
            raise GLUnavailableError(f"{name} is not available")
        return ctypes.CFUNCTYPE(None, *argtypes)(address)

    u, i = ctypes.c_uint, ctypes.c_int
    fn("glBindFramebuffer", u, u)(_GL_READ_FRAMEBUFFER, 0)
    fn("glReadBuffer", u)(buffer)
    fn("glPixelStorei", u, i)(_GL_PACK_ALIGNMENT, 1)
    out = ctypes.create_string_buffer(width * height * 4)
    fn("glReadPixels", i, i, i, i, u, u, ctypes.c_void_p)(0, 0, width, height, _GL_RGBA, _GL_UNSIGNED_BYTE, out)
    fn("glReadBuffer", u)(GL_BACK_LEFT)  # as moderngl expects to find it
    return out.raw


class ScreenTarget:
    """The window's default framebuffer as a render target: its back buffer (left
    or right, for quad-buffered stereo), viewports within it, colour masks, and
    readback of what :meth:`Window.swap` will show. Use inside ``with window.ctx:``."""

    def __init__(self, window: "Window"):
        self.window = window

    @property
    def _screen(self):
        return self.window.ctx.screen

    def use(self, viewport: tuple[int, int, int, int]) -> None:
        self._screen.use()
        self.window.ctx.viewport = viewport

    def set_viewport(self, viewport: tuple[int, int, int, int]) -> None:
        self.window.ctx.viewport = viewport

    def clear(self, rgb) -> None:
        r, g, b = rgb
        self._screen.clear(r, g, b, 1.0, depth=1.0)

    def clear_depth(self) -> None:
        self._screen.clear(depth=1.0)

    def color_mask(self, red: bool, green: bool, blue: bool, alpha: bool) -> None:
        # moderngl applies a framebuffer's colour mask when the framebuffer is used
        self._screen.color_mask = (red, green, blue, alpha)
        self._screen.use()

    def select(self, buffer: str) -> None:
        """Draw into the ``"left"`` or ``"right"`` back buffer (quad-buffered stereo)."""
        self.window.draw_buffer(GL_BACK_RIGHT if buffer == "right" else GL_BACK_LEFT)

    def finish(self) -> None:
        """Leave the masks as moderngl expects them and wait for the frame to be drawn."""
        if self._screen.color_mask != (True, True, True, True):
            self.color_mask(True, True, True, True)
        self.window.ctx.finish()

    def read(self, buffer: str = "left") -> np.ndarray:
        """A back buffer as (H, W, 4) uint8, top row first."""
        fw, fh = self.window.framebuffer_size()
        if buffer == "right":
            data = read_pixels(fw, fh, GL_BACK_RIGHT)
        else:
            data = self._screen.read(viewport=(0, 0, fw, fh), components=4, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(fh, fw, 4)[::-1].copy()


class Window:
    """One GLFW window with its moderngl context.

    ``width`` x ``height`` is the window size in screen coordinates; the framebuffer
    (what is drawn and read) can be larger on high-DPI displays: use
    :meth:`framebuffer_size` for viewports. ``stereo=True`` asks for a quad-buffered
    stereo framebuffer and falls back to an ordinary one (:attr:`stereo` says which
    was obtained); ``samples > 1`` asks for a multisampled one, with the same fallback.
    """

    def __init__(self, width: int, height: int, title: str = "renderer", *, samples: int = 1,
                 stereo: bool = False, visible: bool = True, vsync: bool = True, resizable: bool = True):
        self._acquired = False
        self.handle = None
        self.gl: GLContext | None = None
        self.stereo, self.samples = False, 1
        _acquire_glfw()
        self._acquired = True
        try:
            self.handle, self.stereo, self.samples = self._create(width, height, title, samples, stereo,
                                                                  visible, resizable)
            make_current(self.handle)
            glfw.swap_interval(1 if vsync else 0)
            self.vsync = vsync
            self.gl = create_window_context(_GlfwLoader(self.handle))
            self._draw_buffer = None
            self.screen = ScreenTarget(self)
        except BaseException:
            self.destroy()
            raise

    @staticmethod
    def _create(width, height, title, samples, stereo, visible, resizable):
        attempts = []
        if stereo:
            attempts.append((True, samples))
        attempts.append((False, samples))
        if samples > 1:
            attempts.append((False, 1))
        reason = ""
        with _quiet_glfw():
            for want_stereo, want_samples in attempts:
                glfw.default_window_hints()
                glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
                glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
                glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
                glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
                glfw.window_hint(glfw.DOUBLEBUFFER, True)
                glfw.window_hint(glfw.DEPTH_BITS, 24)
                glfw.window_hint(glfw.SRGB_CAPABLE, False)
                glfw.window_hint(glfw.SAMPLES, want_samples if want_samples > 1 else 0)
                glfw.window_hint(glfw.STEREO, bool(want_stereo))
                glfw.window_hint(glfw.VISIBLE, bool(visible))
                glfw.window_hint(glfw.RESIZABLE, bool(resizable))
                glfw.window_hint(glfw.SCALE_TO_MONITOR, True)
                glfw.window_hint(glfw.COCOA_RETINA_FRAMEBUFFER, True)
                glfw.get_error()
                _drop_current_egl_context()  # GLFW makes the new context current to check it
                handle = glfw.create_window(int(width), int(height), title, None, None)
                if handle:
                    return handle, want_stereo, want_samples
                reason = _last_error()
        raise GLUnavailableError(f"window: no OpenGL 3.3 core window could be created ({reason})")

    # --------------------------------------------------------------------------------
    @property
    def ctx(self):
        if self.gl is None:
            raise GLUnavailableError("this window is closed")
        return self.gl.ctx

    def make_current(self) -> None:
        make_current(self.handle)

    def framebuffer_size(self) -> tuple[int, int]:
        """The default framebuffer's size in pixels (not the window size)."""
        w, h = glfw.get_framebuffer_size(self.handle)
        return int(w), int(h)

    def window_size(self) -> tuple[int, int]:
        """The window's size in screen coordinates (what cursor positions are in)."""
        w, h = glfw.get_window_size(self.handle)
        return int(w), int(h)

    def set_title(self, title: str) -> None:
        glfw.set_window_title(self.handle, title)

    def set_size(self, width: int, height: int) -> None:
        glfw.set_window_size(self.handle, int(width), int(height))

    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.handle))

    def request_close(self) -> None:
        glfw.set_window_should_close(self.handle, True)

    def swap(self) -> None:
        # With the window's context current: another (headless) context may have been
        # made current since the frame was drawn, and Mesa's swap uses the current one.
        make_current(self.handle)
        glfw.swap_buffers(self.handle)

    @staticmethod
    def poll() -> None:
        glfw.poll_events()

    @staticmethod
    def wait(timeout: float) -> None:
        """Wait up to ``timeout`` seconds for an event, then handle what came."""
        glfw.wait_events_timeout(timeout)

    def cursor_pos(self) -> tuple[float, float]:
        x, y = glfw.get_cursor_pos(self.handle)
        return float(x), float(y)

    def set_events(self, events: WindowEvents) -> None:
        """Send this window's events to ``events`` (GLFW's callbacks translated)."""
        h = self.handle
        names = key_names()

        def key(window, code, scancode, action, mods):
            if action in (glfw.PRESS, glfw.REPEAT) and code in names:
                events.on_key(names[code])

        def button(window, code, action, mods):
            if code in _BUTTON_NAMES and action in (glfw.PRESS, glfw.RELEASE):
                events.on_mouse_button(_BUTTON_NAMES[code], action == glfw.PRESS, bool(mods & glfw.MOD_SHIFT))

        glfw.set_key_callback(h, key)
        glfw.set_char_callback(h, lambda window, codepoint: events.on_char(chr(codepoint)))
        glfw.set_mouse_button_callback(h, button)
        glfw.set_cursor_pos_callback(h, lambda window, x, y: events.on_cursor_pos(float(x), float(y)))
        glfw.set_scroll_callback(h, lambda window, dx, dy: events.on_scroll(float(dx), float(dy)))
        glfw.set_framebuffer_size_callback(h, lambda window, w, h_: events.on_framebuffer_size(int(w), int(h_)))
        glfw.set_window_refresh_callback(h, lambda window: events.on_refresh())

    def draw_buffer(self, which: int) -> None:
        """Select the default framebuffer's colour buffer to draw into
        (``GL_BACK_LEFT`` / ``GL_BACK_RIGHT`` of a quad-buffered window). Call with
        the context current, after ``ctx.screen.use()``."""
        if self._draw_buffer is None:
            address = glfw.get_proc_address("glDrawBuffer")
            if not address:
                raise GLUnavailableError("glDrawBuffer is not available")
            self._draw_buffer = ctypes.CFUNCTYPE(None, ctypes.c_uint)(address)
        self._draw_buffer(which)

    def destroy(self) -> None:
        """Release the GL context and close the window. Safe to call twice."""
        if not self._acquired:
            return
        try:
            if self.gl is not None:
                gl, self.gl = self.gl, None
                if self.handle is not None:
                    make_current(self.handle)
                gl.release()
        finally:
            if self.handle is not None:
                handle, self.handle = self.handle, None
                glfw.destroy_window(handle)
            self._acquired = False
            _release_glfw()

    def __repr__(self) -> str:
        if not self._acquired:
            return "<Window closed>"
        w, h = self.framebuffer_size()
        return f"<Window {w}x{h} stereo={self.stereo} samples={self.samples}>"
