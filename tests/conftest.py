from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "cse167x"


def pytest_addoption(parser):
    parser.addoption("--soak", action="store_true", help="run the full-length soak tests")


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The course's conformance data, beside the checkout; tests skip without it."""
    if not SHARED.is_dir():
        pytest.skip(f"course data not found at {SHARED}")
    return SHARED


@pytest.fixture(scope="session")
def gl_available():
    from renderer.gl.context import create_context
    from renderer.errors import GLUnavailableError

    try:
        gl = create_context()
    except GLUnavailableError as exc:
        pytest.skip(f"no OpenGL: {exc}")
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
    counts = {}
    for kind in ("Buffer", "VertexArray", "Texture", "Renderbuffer", "Framebuffer", "Program"):
        fn = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(egl.eglGetProcAddress(f"glIs{kind}".encode()))
        counts[kind] = sum(1 for name in range(1, top + 1) if fn(name))
    # A deleted program that is still bound lives on, flagged for deletion, until
    # another is bound (the GL spec); it is released, so it does not count.
    get_program = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.POINTER(ctypes.c_int))(
        egl.eglGetProcAddress(b"glGetProgramiv"))
    is_program = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(egl.eglGetProcAddress(b"glIsProgram"))
    GL_DELETE_STATUS = 0x8B80
    for name in range(1, top + 1):
        if is_program(name):
            flag = ctypes.c_int(0)
            get_program(name, GL_DELETE_STATUS, ctypes.byref(flag))
            counts["Program"] -= bool(flag.value)
    return counts
