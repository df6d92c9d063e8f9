"""A headless OpenGL context from OSMesa (Mesa's off-screen renderer), for moderngl.

OSMesa renders on the CPU (llvmpipe or softpipe) and needs no display, no GPU and no
EGL device, which makes it the fallback of last resort.  This module talks to
``libOSMesa`` through :mod:`ctypes` and hands moderngl a *loader* object, the same kind
of object the ``glcontext`` backends return:

* ``load_opengl_function(name) -> int``: the address of a GL entry point;
* ``__enter__()`` / ``__exit__(*args)``: make the context current / restore the
  previous one (called by ``with ctx:`` on the :class:`moderngl.Context`);
* ``release()``: destroy the context (called once by ``ctx.release()``).

Public API
----------
:class:`OSMesaContext`
    the loader (one OSMesa context plus a tiny backing colour buffer).
:func:`create_osmesa_context`
    a :class:`moderngl.Context` around a new :class:`OSMesaContext`, behaving like
    ``moderngl.create_standalone_context()``: it has no default framebuffer
    (``ctx.screen is None``, ``ctx.fbo is None``; render into ``ctx.framebuffer(...)``)
    and does not become moderngl's global default context.

Several contexts at once
------------------------
Only one OpenGL context is current per thread, and moderngl does **not** switch
contexts by itself: every moderngl call (object creation, ``read``, ``release`` of an
object ...) goes to whatever context is current in the calling thread.  A new context
is current right after it was created.  With more than one context alive, wrap all
work on a context in ``with ctx:``:

* entering makes this context current;
* leaving makes the previously current context current again when that was another
  OSMesa context of this module or an EGL context; when nothing was current it leaves
  this context current.

OSMesa and Mesa's EGL share ``libglapi`` and therefore one "current context".  Making an
OSMesa context current first unbinds a current EGL context through EGL (only when
``libEGL.so.1`` is already loaded), because otherwise EGL would still believe its context
is current and a later ``with egl_ctx:`` would silently do nothing.  Note that leaving
``with egl_ctx:`` (moderngl's glcontext backend) unbinds *everything*, so after it no
context is current until the next ``with``.

Release an object inside ``with`` of its own context and before ``ctx.release()``:
moderngl deletes it by name in the *current* context, so a stray ``buffer.release()``
can delete another context's object that happens to have the same name.

A context is current only in the thread that made it current; other threads must use
``with ctx:`` as well.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
import weakref

import moderngl

from ..errors import GLUnavailableError
from .platforms import OSMESA_PACKAGE, reason, wrap

__all__ = ["OSMesaContext", "OSMesaPlatform", "create_osmesa_context", "osmesa_available"]

# From GL/osmesa.h (Mesa).
OSMESA_RGBA = 0x1908  # == GL_RGBA
OSMESA_FORMAT = 0x22
OSMESA_DEPTH_BITS = 0x30
OSMESA_STENCIL_BITS = 0x31
OSMESA_ACCUM_BITS = 0x32
OSMESA_PROFILE = 0x33
OSMESA_CORE_PROFILE = 0x34
OSMESA_COMPAT_PROFILE = 0x35
OSMESA_CONTEXT_MAJOR_VERSION = 0x36
OSMESA_CONTEXT_MINOR_VERSION = 0x37
GL_UNSIGNED_BYTE = 0x1401

# Core-profile versions tried, best first.
_VERSIONS = ((4, 5), (4, 4), (4, 3), (4, 2), (4, 1), (4, 0), (3, 3))

_INSTALL_HINT = "install the Debian/Ubuntu package libosmesa6"

_lib: ctypes.CDLL | None = None
_lib_lock = threading.Lock()

# OSMesaContext handle (int) -> the live OSMesaContext object that owns it.
_live: "weakref.WeakValueDictionary[int, OSMesaContext]" = weakref.WeakValueDictionary()

# libEGL, once some other part of the process (moderngl's EGL backend) has loaded it.
_egl: ctypes.CDLL | None = None
_EGL_DRAW = 0x3059
_EGL_READ = 0x305A


def _loaded_egl() -> ctypes.CDLL | None:
    """libEGL if it is already loaded in this process (never loads it), else None."""
    global _egl
    if _egl is None:
        try:
            egl = ctypes.CDLL("libEGL.so.1", mode=os.RTLD_NOLOAD | os.RTLD_LOCAL)
        except OSError:
            return None
        c_void_p = ctypes.c_void_p
        egl.eglGetCurrentContext.argtypes = []
        egl.eglGetCurrentContext.restype = c_void_p
        egl.eglGetCurrentDisplay.argtypes = []
        egl.eglGetCurrentDisplay.restype = c_void_p
        egl.eglGetCurrentSurface.argtypes = [ctypes.c_int]
        egl.eglGetCurrentSurface.restype = c_void_p
        egl.eglMakeCurrent.argtypes = [c_void_p, c_void_p, c_void_p, c_void_p]
        egl.eglMakeCurrent.restype = ctypes.c_uint
        _egl = egl
    return _egl


def _unbind_egl() -> tuple | None:
    """Unbind a current EGL context, returning what is needed to bind it again.

    OSMesa and Mesa's EGL share libglapi, so making an OSMesa context current silently
    replaces a current EGL context - but EGL still believes its context is current and
    a later eglMakeCurrent of that same context does nothing.  Telling EGL first keeps
    both sides in agreement.
    """
    egl = _loaded_egl()
    if egl is None:
        return None
    context = egl.eglGetCurrentContext()
    if not context:
        return None
    state = (
        egl.eglGetCurrentDisplay(),
        egl.eglGetCurrentSurface(_EGL_DRAW),
        egl.eglGetCurrentSurface(_EGL_READ),
        context,
    )
    egl.eglMakeCurrent(state[0], None, None, None)
    return state


def _library_names() -> list[str]:
    """The names or paths to try, in order, when opening libOSMesa."""
    env = os.environ.get("RENDERER_OSMESA_LIBRARY")
    if env:  # an explicit choice: that library or none
        return [env]
    names = []
    found = ctypes.util.find_library("OSMesa")
    if found:
        names.append(found)
    for name in ("libOSMesa.so.8", "libOSMesa.so"):
        if name not in names:
            names.append(name)
    return names


def _declare(lib: ctypes.CDLL) -> None:
    c_void_p, c_int = ctypes.c_void_p, ctypes.c_int
    lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(c_int), c_void_p]
    lib.OSMesaCreateContextAttribs.restype = c_void_p
    lib.OSMesaMakeCurrent.argtypes = [c_void_p, c_void_p, ctypes.c_uint, c_int, c_int]
    lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
    lib.OSMesaGetCurrentContext.argtypes = []
    lib.OSMesaGetCurrentContext.restype = c_void_p
    lib.OSMesaDestroyContext.argtypes = [c_void_p]
    lib.OSMesaDestroyContext.restype = None
    lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
    lib.OSMesaGetProcAddress.restype = c_void_p


def _load_library() -> ctypes.CDLL:
    """Open libOSMesa once (cached) or raise :class:`GLUnavailableError`."""
    global _lib
    with _lib_lock:
        if _lib is not None:
            return _lib
        lib = None
        for name in _library_names():
            try:
                # RTLD_LOCAL (ctypes' default, spelled out): libOSMesa exports ~1300
                # gl* symbols of its own, which must not interpose on libGL's.
                lib = ctypes.CDLL(name, mode=os.RTLD_LOCAL | os.RTLD_NOW)
                break
            except OSError:
                continue
        if lib is None:
            raise GLUnavailableError(
                f"OSMesa is not available: libOSMesa.so.8 not found ({_INSTALL_HINT})"
            )
        try:
            _declare(lib)
        except AttributeError as exc:
            raise GLUnavailableError(
                f"OSMesa is not available: {lib._name} lacks {exc.args[0].split()[-1]} "
                f"(needs Mesa >= 12; {_INSTALL_HINT})"
            ) from None
        _lib = lib
        return lib


def osmesa_available() -> bool:
    """Whether libOSMesa can be opened (does not create a context)."""
    try:
        _load_library()
    except GLUnavailableError:
        return False
    return True


class OSMesaContext:
    """One OSMesa core-profile context, usable as a moderngl context loader.

    ``require`` is the lowest acceptable GL version as a moderngl version code
    (330 = OpenGL 3.3).  The context renders into a small RGBA buffer kept alive here;
    real rendering is meant to go to framebuffer objects.  After construction the
    context is current in the calling thread.
    """

    def __init__(self, require: int = 330, *, width: int = 16, height: int = 16):
        self._lib = _load_library()
        self._handle: int | None = None
        self._width = int(width)
        self._height = int(height)
        self._buffer = (ctypes.c_ubyte * (self._width * self._height * 4))()
        # What was current before each __enter__: an OSMesaContext, EGL state or None.
        self._previous: list = []
        self.version: tuple[int, int] | None = None

        for major, minor in _VERSIONS:
            if major * 100 + minor * 10 < require:
                continue
            attribs = (ctypes.c_int * 13)(
                OSMESA_FORMAT, OSMESA_RGBA,
                OSMESA_DEPTH_BITS, 24,
                OSMESA_STENCIL_BITS, 8,
                OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                OSMESA_CONTEXT_MAJOR_VERSION, major,
                OSMESA_CONTEXT_MINOR_VERSION, minor,
                0,
            )
            handle = self._lib.OSMesaCreateContextAttribs(attribs, None)
            if handle:
                self._handle = handle
                self.version = (major, minor)
                break
        if self._handle is None:
            raise GLUnavailableError(
                "OSMesa could not create an OpenGL core-profile context of version "
                f"{require // 100}.{require % 100 // 10} or newer"
            )
        _live[self._handle] = self
        try:
            self.make_current()
        except GLUnavailableError:
            self.release()
            raise

    # -- the loader protocol moderngl uses --------------------------------------------

    def load_opengl_function(self, name: str) -> int:
        """The address of the GL function ``name`` (0 when unknown)."""
        return self._lib.OSMesaGetProcAddress(name.encode("ascii")) or 0

    def __enter__(self) -> "OSMesaContext":
        egl_state = _unbind_egl()
        if egl_state is not None:
            previous = egl_state
        else:
            # When an EGL context is current this returns a pointer that is not an
            # OSMesaContext; it is only ever looked up, never used.
            current = self._lib.OSMesaGetCurrentContext()
            previous = _live.get(current) if current else None
        self._previous.append(previous)
        self.make_current()
        return self

    def __exit__(self, *args) -> None:
        previous = self._previous.pop() if self._previous else None
        if isinstance(previous, OSMesaContext):
            if previous is not self and previous.alive:
                previous.make_current()
        elif previous is not None:  # an EGL context was current: bind it again
            self._lib.OSMesaMakeCurrent(None, None, GL_UNSIGNED_BYTE, 0, 0)
            egl = _loaded_egl()
            if egl is not None:
                egl.eglMakeCurrent(*previous)
        return None

    def release(self) -> None:
        """Destroy the OSMesa context; later calls do nothing."""
        handle, self._handle = self._handle, None
        if handle is None:
            return
        _live.pop(handle, None)
        current = self._lib.OSMesaGetCurrentContext()
        other = _live.get(current) if current and current != handle else None
        self._lib.OSMesaDestroyContext(handle)
        # Destroying a context that is not current must not leave another of ours
        # unbound or half-bound: bind the one that was current again.
        if other is not None and other.alive:
            other.make_current()
        self._buffer = None

    # -- helpers ----------------------------------------------------------------------

    @property
    def alive(self) -> bool:
        """Whether the context exists (has not been released)."""
        return self._handle is not None

    @property
    def handle(self) -> int | None:
        """The raw ``OSMesaContext`` pointer as an int (None once released)."""
        return self._handle

    def make_current(self) -> None:
        """Make this context current in the calling thread."""
        if self._handle is None:
            raise GLUnavailableError("the OSMesa context has been released")
        _unbind_egl()
        ok = self._lib.OSMesaMakeCurrent(
            self._handle, self._buffer, GL_UNSIGNED_BYTE, self._width, self._height
        )
        if not ok:
            raise GLUnavailableError("OSMesaMakeCurrent failed")

    def __del__(self):
        # Only reached when nothing (no moderngl.Context) refers to the loader any more.
        try:
            self.release()
        except Exception:
            pass

    def __repr__(self) -> str:
        state = f"GL {self.version[0]}.{self.version[1]} core" if self.alive else "released"
        return f"<OSMesaContext {state}>"


class OSMesaPlatform:
    name = "osmesa"
    headless = True

    def open(self, require: int) -> moderngl.Context:
        loader = OSMesaContext(require)  # GLUnavailableError naming the package when missing
        try:
            ctx = wrap(require, True, context=loader)
        except Exception as exc:
            loader.release()
            raise GLUnavailableError(f"OSMesa: moderngl could not start: {reason(exc)} "
                                     f"(install {OSMESA_PACKAGE})") from None
        ctx.extra = {"osmesa": loader}
        return ctx


def create_osmesa_context(require: int = 330) -> moderngl.Context:
    """A standalone :class:`moderngl.Context` rendered by OSMesa.

    Like ``moderngl.create_standalone_context(require=require)``: no default
    framebuffer (``ctx.screen`` and ``ctx.fbo`` are None). ``ctx.release()``
    destroys the OSMesa context too. The loader is kept in ``ctx.extra["osmesa"]``.

    Raises :class:`GLUnavailableError` when libOSMesa is missing, no context of at
    least version ``require`` can be created, or moderngl cannot start on it.
    """
    return OSMesaPlatform().open(require)
