"""Where an OpenGL context comes from: one small protocol, three platforms.

A :class:`Platform` opens a :class:`moderngl.Context` of at least the required GL
version on a GL context of its own making:

* :class:`EGLPlatform`: headless, through EGL (Mesa's llvmpipe without a GPU, the
  vendor's driver with one); the context loader is glcontext's;
* :class:`~renderer.gl.osmesa.OSMesaPlatform`: headless, through Mesa's off-screen library (the fallback
  of last resort); the loader is :class:`renderer.gl.osmesa.OSMesaContext`;
* :class:`WindowPlatform`: the GL context of a window (GLFW), whose default
  framebuffer is the window's; the loader is the window's.

Every platform hands moderngl a *loader* (``load_opengl_function``, ``__enter__``,
``__exit__``, ``release``) through :func:`wrap`, so the three differ only in where
the loader comes from. ``renderer.gl.context`` chooses the headless platform and
pools their contexts.
"""

from __future__ import annotations

from typing import Protocol

import moderngl

from ..errors import GLUnavailableError

EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
OSMESA_PACKAGE = "libosmesa6"


class Platform(Protocol):
    name: str
    headless: bool

    def open(self, require: int) -> moderngl.Context:
        """A new moderngl context of at least GL ``require`` (moderngl's version
        code, 330 = 3.3), or :class:`GLUnavailableError` saying why not and what
        to install."""


def reason(exc: Exception) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def wrap(require: int, standalone: bool, **settings) -> moderngl.Context:
    """moderngl on a context loader (``context=``) or a glcontext backend
    (``backend=``); ``standalone`` contexts have no default framebuffer. None of
    ours becomes moderngl's process-wide default context (``moderngl.get_context()``),
    which would keep a released or pooled context referenced for ever."""
    store = moderngl._store
    previous = store.default_context
    try:
        ctx = moderngl.create_context(require=require, standalone=standalone, **settings)
    finally:
        store.default_context = previous
    ctx.gc_mode = "context_gc"  # dropped GL objects are released by ctx.gc(), with the context current
    return ctx


class EGLPlatform:
    name = "egl"
    headless = True

    def open(self, require: int) -> moderngl.Context:
        try:
            ctx = wrap(require, True, backend="egl")
        except Exception as exc:  # glcontext raises bare Exceptions with a reason
            raise GLUnavailableError(f"EGL: {reason(exc)} (install {EGL_PACKAGES})") from exc
        # A new context is left current; leaving a `with` block unbinds it, so that no
        # context stays current outside the calls that use it (a window system's
        # context, made current later in this thread, would otherwise clash with it).
        with ctx:
            pass
        return ctx


class WindowPlatform:
    """The GL context of a window; ``loader`` resolves GL functions through the
    window system and makes the window's context current when entered. The
    window's context must be current when :meth:`open` is called."""

    name = "window"
    headless = False

    def __init__(self, loader):
        self.loader = loader

    def open(self, require: int) -> moderngl.Context:
        try:
            return wrap(require, False, context=self.loader)
        except Exception as exc:
            raise GLUnavailableError(f"window: the OpenGL context is not usable: {reason(exc)}") from exc

