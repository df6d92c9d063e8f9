from __future__ import annotations

import contextlib
import functools
import gc
import os
import signal
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "cse167x"

# What is missing makes a test skip, unless the run says it must be there (see
# tests/README.md): RENDERER_REQUIRE_GL=1 turns "no OpenGL" (no EGL or OSMesa
# context, no OSMesa for the OSMesa tests, no Xvfb or GLFW window for the viewer's)
# into failures; RENDERER_REQUIRE_COURSE_DATA=1 does the same for the course data at
# ../shared/cse167x. .ci/run sets both.
REQUIRE_GL = "RENDERER_REQUIRE_GL"
REQUIRE_COURSE_DATA = "RENDERER_REQUIRE_COURSE_DATA"


def required(variable: str) -> bool:
    return os.environ.get(variable, "").strip() not in ("", "0")


def missing(variable: str, reason: str):
    """Skip the test for ``reason`` (which names what is missing), or fail it
    where ``variable`` says that this run must have it."""
    if required(variable):
        pytest.fail(f"{reason} ({variable}=1: this run must have it)", pytrace=False)
    pytest.skip(reason)


def no_gl(reason: str):
    """Skip (or, with RENDERER_REQUIRE_GL=1, fail) for a missing OpenGL piece."""
    missing(REQUIRE_GL, reason)


def course_file(rel: str) -> Path:
    """A file of the course data, ``rel`` to ../shared/cse167x; skips (or, with
    RENDERER_REQUIRE_COURSE_DATA=1, fails) where it is not there."""
    path = SHARED / rel
    if not path.is_file():
        missing(REQUIRE_COURSE_DATA, f"course data not found: {path}")
    return path


@functools.lru_cache(maxsize=None)
def _loaded(path: str):
    from renderer.loaders.scene_file import load_scene

    return load_scene(path)


def course_scene(path):
    """The course's scene file at ``path`` (in ../shared/cse167x) as loaded by
    ``load_scene``, loaded once for the session: for the tests that render it or read
    it and change nothing (the files are read-only data, and scene7's 100,000
    triangles take a second to parse). A test of the loading itself loads its own."""
    path = Path(path).resolve()
    if SHARED.resolve() not in path.parents:
        raise ValueError(f"{path} is not course data")
    return _loaded(str(path))


def pytest_addoption(parser):
    parser.addoption("--soak", action="store_true", help="run the full-length soak tests")


def pytest_collection_finish(session):
    """What collection made (every test module, its imports and the test items) lives
    for the whole session: freeze it out of the cyclic garbage collector's scans, so
    that a full collection during the tests (the memory tests' gc.collect() among
    them) walks what the tests made, not all of that again (the full collections of a
    run: 3.9 s before, 2.2 s after, measured; what the tests make is collected as
    before)."""
    gc.collect()
    gc.freeze()


def pytest_report_header(config):
    wanted = [v for v in (REQUIRE_GL, REQUIRE_COURSE_DATA) if required(v)]
    return "required (missing ones fail, not skip): " + (", ".join(wanted) if wanted else "nothing")


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The course's conformance data, beside the checkout; tests skip without it
    (fail with RENDERER_REQUIRE_COURSE_DATA=1)."""
    if not SHARED.is_dir():
        missing(REQUIRE_COURSE_DATA, f"course data not found at {SHARED}")
    return SHARED


@pytest.fixture(scope="session")
def gl_available():
    from renderer.gl.context import create_context
    from renderer.errors import GLUnavailableError

    try:
        gl = create_context()
    except GLUnavailableError as exc:
        no_gl(f"no OpenGL: {exc}")
    gl.release()
    return True


@pytest.fixture
def make_renderer(gl_available):
    """Factory for OffscreenRenderers that are closed after the test."""
    from renderer.render.offscreen import OffscreenRenderer

    made = []

    def make(width=64, height=64, samples=1, backend=None):
        r = OffscreenRenderer(width, height, samples=samples, backend=backend)
        made.append(r)
        return r

    yield make
    for r in made:
        r.close()


def count_live_gl_objects(ctx, max_name: int | None = None) -> dict:
    """How many buffers, vertex arrays, textures, renderbuffers, framebuffers and
    programs exist in ``ctx`` (which must be current, and an EGL context): asks GL
    itself with glIsBuffer & co. for every name up to ``max_name``. Independent of
    our own bookkeeping, so it catches objects we forgot."""
    import ctypes

    egl = ctypes.CDLL("libEGL.so.1")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    probe = ctx.buffer(reserve=4)  # names are handed out in increasing order
    top = max_name or probe.glo + 16
    probe.release()
    # Programs and shaders have a namespace of their own: probe it with a new program.
    create_program = ctypes.CFUNCTYPE(ctypes.c_uint)(egl.eglGetProcAddress(b"glCreateProgram"))
    delete_program = ctypes.CFUNCTYPE(None, ctypes.c_uint)(egl.eglGetProcAddress(b"glDeleteProgram"))
    program_probe = create_program()
    delete_program(program_probe)
    counts = {}
    for kind in ("Buffer", "VertexArray", "Texture", "Renderbuffer", "Framebuffer", "Program"):
        fn = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(egl.eglGetProcAddress(f"glIs{kind}".encode()))
        last = max(top, program_probe + 16) if kind == "Program" and not max_name else top
        counts[kind] = sum(1 for name in range(1, last + 1) if fn(name))
    # A deleted program that is still bound lives on, flagged for deletion, until
    # another is bound (the GL spec); it is released, so it does not count.
    get_program = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.POINTER(ctypes.c_int))(
        egl.eglGetProcAddress(b"glGetProgramiv"))
    is_program = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(egl.eglGetProcAddress(b"glIsProgram"))
    GL_DELETE_STATUS = 0x8B80
    for name in range(1, (max(top, program_probe + 16) if not max_name else top) + 1):
        if is_program(name):
            flag = ctypes.c_int(0)
            get_program(name, GL_DELETE_STATUS, ctypes.byref(flag))
            counts["Program"] -= bool(flag.value)
    return counts


@contextlib.contextmanager
def hang_guard(seconds: int):
    """Raise TimeoutError in the test (instead of blocking the suite) after ``seconds``."""
    def expire(signum, frame):
        raise TimeoutError("blocked")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
