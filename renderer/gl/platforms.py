"""Where an OpenGL context comes from: one small protocol, three platforms.

A :class:`Platform` opens a :class:`moderngl.Context` of at least the required GL
version on a GL context of its own making:

* :class:`EGLPlatform`: headless, through EGL (Mesa's llvmpipe without a GPU, the
  vendor's driver with one); the context loader is glcontext's, entered only after
  a window's context current on the thread is released (:data:`BEFORE_HEADLESS`);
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

from typing import Callable, Protocol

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


#: What runs before a headless EGL context is made current (each ``with ctx:``):
#: :mod:`renderer.gl.window` adds the release of a window's context that is current
#: on the thread. libglvnd keeps one current context per thread and refuses
#: ``eglMakeCurrent`` while a GLX context is current; glcontext does not report the
#: failure, so every GL call of the block would go to the window's context instead
#: (drawing with objects that do not exist there, such as a pooled context's programs).
BEFORE_HEADLESS: list[Callable[[], None]] = []


class _EGLLoader:
    """glcontext's EGL loader, entered only after :data:`BEFORE_HEADLESS` ran."""

    def __init__(self, inner):
        self._inner = inner

    def load_opengl_function(self, name: str) -> int:
        return self._inner.load_opengl_function(name)

    def __enter__(self):
        for release in BEFORE_HEADLESS:
            release()
        return self._inner.__enter__()

    def __exit__(self, *exc):
        return self._inner.__exit__(*exc)

    def release(self) -> None:
        self._inner.release()


class EGLPlatform:
    name = "egl"
    headless = True

    def open(self, require: int) -> moderngl.Context:
        try:
            import glcontext

            for release in BEFORE_HEADLESS:  # a new context is made current at once
                release()
            loader = _EGLLoader(glcontext.get_backend_by_name("egl")(mode="standalone", glversion=require))
            ctx = wrap(require, True, context=loader)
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

