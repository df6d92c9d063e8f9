"""Creating an OpenGL context: the only place in the package that does (through
the platforms of :mod:`renderer.gl.platforms`).

Headless by default through EGL (Mesa's llvmpipe on a machine without a GPU, the
vendor driver where there is one); OSMesa when EGL is missing or when
``RENDERER_GL=osmesa`` is set. ``RENDERER_GL=egl`` uses EGL only.

Headless contexts are pooled: when a renderer closes, its context (with every GL
object it made already released) is kept for the next renderer of the same backend,
up to :data:`POOL_SIZE` idle contexts per backend. Mesa does not give back all the
memory of a destroyed context (about 40 KB each, with EGL and OSMesa alike), so a
process that opens and closes renderers for hours would otherwise grow.
``release_pooled_contexts()`` destroys the idle ones; ``RENDERER_GL_POOL=0`` turns
pooling off. The compiled programs stay with the context (its library,
:func:`renderer.gl.programs.library_of`, up to :data:`POOLED_PROGRAMS` of them), so
the next renderer compiles nothing its predecessor compiled; destroying a context
releases them first. A context that saw a failed compile is destroyed, not pooled
(its owner sets ``poolable`` false).

Fork safety: Mesa's state (its threads, locks and display connections) does not
survive ``fork``; a child of a process that has opened a context blocks forever in
the driver if it makes one, or uses or even releases one it inherited. So the first
context a process opens records its pid, and in any other process (a forked child)
:func:`check_not_forked` raises :class:`~renderer.errors.ForkError`, which says to
use the ``spawn`` start method, before anything touches GL; the contexts a child
inherits are kept (never released: releasing would block) and never used. A child
forked from a process that has not used OpenGL opens fresh contexts as usual.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass

import moderngl

from ..errors import ForkError, GLUnavailableError
from .osmesa import OSMesaPlatform
from .platforms import EGL_PACKAGES, OSMESA_PACKAGE, EGLPlatform, Platform, WindowPlatform
from .programs import library_of, release_library

REQUIRED_GL = 330
GL_43 = 430  # compute shaders (the ray and path tracers) and multi-draw-indirect (the drawer's pooled calls)
HEADLESS: dict[str, Platform] = {"egl": EGLPlatform(), "osmesa": OSMesaPlatform()}
BACKENDS = tuple(HEADLESS)  # tried in this order


POOL_SIZE = 4
POOLED_PROGRAMS = 256  # a context whose library holds more is pooled without them (see GLContext.release)
_pool: dict[str, list[moderngl.Context]] = {}
_pool_lock = threading.Lock()


_gl_pid: int | None = None  # the process that opened a context (None: none yet)
_inherited: list = []  # what a forked child inherited: kept alive, never released or used

FORK_MESSAGE = (
    "this process was forked from one that had already used OpenGL, and OpenGL cannot work in such a child "
    "(the driver's threads and locks do not survive fork: it would block forever); start worker processes "
    "with the 'spawn' start method, e.g. multiprocessing.get_context('spawn').Pool() or "
    "ProcessPoolExecutor(mp_context=multiprocessing.get_context('spawn'))")


def forked() -> bool:
    """Whether this process is a fork of one that had used OpenGL."""
    return _gl_pid is not None and _gl_pid != os.getpid()


def check_not_forked() -> None:
    """Raise :class:`ForkError` in a forked child of a process that used OpenGL."""
    if forked():
        raise ForkError(FORK_MESSAGE)


def keep_inherited(*objects) -> None:
    """Keep a forked child's inherited GL objects alive without touching them."""
    _inherited.extend(objects)


def _after_fork_in_child() -> None:
    global _pool_lock
    _pool_lock = threading.Lock()  # the parent's might have been held by another thread
    keep_inherited(*(c for idle in _pool.values() for c in idle))
    _pool.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def _pooling() -> bool:
    return os.environ.get("RENDERER_GL_POOL", "1").strip() not in ("0", "false", "no", "off")


@dataclass
class GLContext:
    """A moderngl context and the backend it came from."""

    ctx: moderngl.Context
    backend: str
    poolable: bool = False

    def release(self) -> None:
        """Give the context back: to the pool if it is a headless one and the pool
        has room (the caller has released the GL objects it made, except the
        programs of the context's library, which stay with it), else destroy it
        (and those programs first)."""
        if self.ctx is None:
            return
        ctx, self.ctx = self.ctx, None
        if forked():
            keep_inherited(ctx)
            return
        if self.poolable and _pooling():
            with _pool_lock:
                idle = _pool.setdefault(self.backend, [])
                if len(idle) < POOL_SIZE:
                    with ctx:
                        collect_garbage(ctx)
                        ctx.wireframe = False
                        library = library_of(ctx, create=False)
                        if library is not None and len(library) > POOLED_PROGRAMS:
                            library.release()  # a process making program after program keeps none
                    idle.append(ctx)
                    return
        _destroy(ctx)


def release_pooled_contexts() -> int:
    """Destroy the idle pooled contexts; returns how many there were."""
    with _pool_lock:
        contexts = [c for idle in _pool.values() for c in idle]
        _pool.clear()
    if forked():
        keep_inherited(*contexts)
        return len(contexts)
    for ctx in contexts:
        _destroy(ctx)
    return len(contexts)


def _destroy(ctx: moderngl.Context) -> None:
    """Destroy a context, releasing first the programs that lived with it."""
    try:
        release_library(ctx)
    finally:
        ctx.release()


def pooled_context_count() -> int:
    with _pool_lock:
        return sum(len(idle) for idle in _pool.values())


def requested_backends(backend: str | None = None) -> tuple[str, ...]:
    """The backends to try, in order, from the argument or ``RENDERER_GL``."""
    choice = (backend or os.environ.get("RENDERER_GL") or "auto").strip().lower()
    if choice == "auto":
        return BACKENDS
    if choice not in BACKENDS:
        raise GLUnavailableError(
            f"unknown OpenGL backend {choice!r} (from {'the argument' if backend else 'RENDERER_GL'}); "
            f"use one of: auto, {', '.join(BACKENDS)}"
        )
    return (choice,)


def create_context(backend: str | None = None) -> GLContext:
    """A new standalone context of OpenGL 3.3 core or later.

    Raises :class:`GLUnavailableError` naming each backend tried, why it failed and
    the package that provides it.
    """
    global _gl_pid
    check_not_forked()
    failures = []
    for name in requested_backends(backend):
        with _pool_lock:
            idle = _pool.get(name)
            if idle:
                return GLContext(idle.pop(), name, poolable=True)
        _gl_pid = os.getpid()  # from the first try on: a failed open may have started the driver
        try:
            ctx = HEADLESS[name].open(REQUIRED_GL)
        except GLUnavailableError as exc:
            failures.append(str(exc))
            continue
        return GLContext(ctx, name, poolable=True)
    raise GLUnavailableError(
        "no OpenGL 3.3 context could be created: " + "; ".join(failures)
        + ". On Debian/Ubuntu: apt-get install " + EGL_PACKAGES + " " + OSMESA_PACKAGE
    )


def gl_info(ctx: moderngl.Context) -> dict:
    """What ``renderer info`` prints: the implementation and the limits that matter."""
    info = ctx.info
    return {
        "vendor": info.get("GL_VENDOR"),
        "renderer": info.get("GL_RENDERER"),
        "version": info.get("GL_VERSION"),
        "max_texture_size": int(info.get("GL_MAX_TEXTURE_SIZE")),
        "max_samples": int(info.get("GL_MAX_SAMPLES")),
        "max_renderbuffer_size": int(info.get("GL_MAX_RENDERBUFFER_SIZE")),
        "max_viewport_dims": tuple(int(v) for v in info.get("GL_MAX_VIEWPORT_DIMS")),
        "point_size_range": _range(info.get("GL_POINT_SIZE_RANGE")),
        "line_width_range": _range(info.get("GL_ALIASED_LINE_WIDTH_RANGE")),
        "uniform_buffer_offset_alignment": int(info.get("GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT") or 256),
    }


def _range(value) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        return (1.0, 1.0)  # what every GL must support
    return (low, high)


def collect_garbage(ctx: moderngl.Context) -> int:
    """Release the GL objects whose Python wrappers were dropped (``gc_mode =
    "context_gc"`` queues them); call with the context current. Objects already
    released explicitly are skipped (moderngl queues those too)."""
    count = 0
    queue = ctx.objects
    while queue:
        obj = queue.popleft()
        release = getattr(obj, "release", None)
        if release is not None:
            release()
            count += 1
    return count


def create_window_context(loader) -> GLContext:
    """A moderngl context on a window system's OpenGL context (the viewer's window;
    see :class:`~renderer.gl.platforms.WindowPlatform`). It is entered for GL work
    with ``with ctx:``, as the headless contexts are."""
    global _gl_pid
    check_not_forked()
    _gl_pid = os.getpid()
    return GLContext(WindowPlatform(loader).open(REQUIRED_GL), "window")
