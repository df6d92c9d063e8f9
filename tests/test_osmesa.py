"""Tests of the OSMesa context (renderer.gl.osmesa)."""

from __future__ import annotations

import struct

import moderngl
import pytest

from renderer.errors import GLUnavailableError
from renderer.gl import osmesa

from renderer.gl.osmesa import OSMesaContext, create_osmesa_context

from conftest import no_gl


def needs_no_osmesa(test):
    """Marks a test that runs where OSMesa is not installed, too."""
    test.needs_no_osmesa = True
    return test


@pytest.fixture(autouse=True)
def _osmesa_installed(request):
    """Every test here but those marked ``needs_no_osmesa`` needs libOSMesa: they
    skip without it (fail with RENDERER_REQUIRE_GL=1)."""
    if not getattr(request.function, "needs_no_osmesa", False) and not osmesa.osmesa_available():
        no_gl("libOSMesa not found (install the Debian/Ubuntu package libosmesa6)")

VERTEX = """
#version 330
in vec2 in_pos;
void main() { gl_Position = vec4(in_pos, 0.0, 1.0); }
"""
FRAGMENT = """
#version 330
uniform vec3 color;
out vec4 frag;
void main() { frag = vec4(color, 1.0); }
"""
SIZE = 64
TRIANGLE = (-0.5, -0.5, 0.5, -0.5, 0.0, 0.5)
TRIANGLE_RGB = (0.2, 0.6, 1.0)
CLEAR_RGB = (0.0, 0.0, 0.0)


def _close(actual, expected_rgb, tolerance=1):
    expected = [round(c * 255) for c in expected_rgb]
    return all(abs(a - e) <= tolerance for a, e in zip(actual, expected))


def _pixel(data: bytes, x: int, y: int, width: int = SIZE):
    """RGB of pixel (x, y) of an RGBA8 read-back; y counts up from the bottom row."""
    offset = (y * width + x) * 4
    return tuple(data[offset : offset + 3])


def draw_triangle(ctx: moderngl.Context) -> bytes:
    """Render the test triangle into a 64x64 FBO with depth; return its RGBA bytes."""
    fbo = ctx.framebuffer(
        color_attachments=[ctx.renderbuffer((SIZE, SIZE))],
        depth_attachment=ctx.depth_renderbuffer((SIZE, SIZE)),
    )
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    program["color"].value = TRIANGLE_RGB
    vbo = ctx.buffer(struct.pack("6f", *TRIANGLE))
    vao = ctx.vertex_array(program, [(vbo, "2f", "in_pos")])
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.clear(*CLEAR_RGB, 1.0, depth=1.0)
    vao.render(moderngl.TRIANGLES)
    data = fbo.read(components=4)
    for obj in (vao, vbo, program, fbo):
        obj.release()
    return data


def assert_triangle(data: bytes) -> None:
    assert len(data) == SIZE * SIZE * 4
    # Centroid (0, -1/6) in NDC -> pixel (32, 26); corners show the clear colour.
    cx = int((0.0 + 1) / 2 * SIZE)
    cy = int((-1 / 6 + 1) / 2 * SIZE)
    assert _close(_pixel(data, cx, cy), TRIANGLE_RGB), _pixel(data, cx, cy)
    for x, y in ((0, 0), (SIZE - 1, SIZE - 1), (0, SIZE - 1), (SIZE - 1, 0)):
        assert _close(_pixel(data, x, y), CLEAR_RGB), (x, y, _pixel(data, x, y))


def _egl_context():
    try:
        return moderngl.create_standalone_context(backend="egl")
    except Exception as exc:  # no EGL here: not what these tests are about
        no_gl(f"EGL context unavailable: {exc}")


@pytest.fixture
def ctx():
    context = create_osmesa_context()
    yield context
    context.release()


def test_context_info(ctx):
    assert ctx.version_code >= 330
    # OSMesa is Mesa's, whatever rasterizes for it (llvmpipe, softpipe, swrast): say
    # that, not which of them, which depends on the build and on GALLIUM_DRIVER.
    assert "Mesa" in ctx.info["GL_VERSION"] and ctx.info["GL_RENDERER"].strip()
    assert ctx.info["GL_CONTEXT_PROFILE_MASK"] == 1  # core profile


def test_behaves_like_standalone(ctx):
    assert moderngl._store.default_context is not ctx
    assert ctx.screen is None
    assert ctx.fbo is None
    assert isinstance(ctx.extra["osmesa"], OSMesaContext)
    assert ctx.extra["osmesa"].alive


def test_draw_triangle(ctx):
    assert_triangle(draw_triangle(ctx))


def test_release_frees_osmesa_once():
    context = create_osmesa_context()
    loader = context.extra["osmesa"]
    context.release()
    assert not loader.alive
    context.release()  # a second release does nothing
    loader.release()


def test_many_contexts():
    for _ in range(50):
        context = create_osmesa_context()
        fbo = context.framebuffer([context.renderbuffer((4, 4))])
        fbo.use()
        context.clear(1.0, 0.0, 0.0, 1.0)
        assert fbo.read(components=4)[:4] == b"\xff\x00\x00\xff"
        context.release()


def test_two_contexts_switch_with_enter():
    a = create_osmesa_context()
    b = create_osmesa_context()  # b is current now
    try:
        with a:
            fa = a.framebuffer([a.renderbuffer((4, 4))])
            fa.use()
            a.clear(1.0, 0.0, 0.0, 1.0)
        with b:
            fb = b.framebuffer([b.renderbuffer((4, 4))])
            fb.use()
            b.clear(0.0, 1.0, 0.0, 1.0)
            with a:  # nested: leaving it makes b current again
                assert fa.read(components=4)[:4] == b"\xff\x00\x00\xff"
            assert fb.read(components=4)[:4] == b"\x00\xff\x00\xff"
        with a:
            assert_triangle(draw_triangle(a))
        with b:
            a.release()  # destroying a non-current context leaves b current
            assert fb.read(components=4)[:4] == b"\x00\xff\x00\xff"
            assert_triangle(draw_triangle(b))
    finally:
        a.release()
        b.release()


def test_egl_then_osmesa():
    egl = _egl_context()
    assert_triangle(draw_triangle(egl))
    egl.release()
    context = create_osmesa_context()
    assert_triangle(draw_triangle(context))
    context.release()


def test_osmesa_then_egl():
    context = create_osmesa_context()
    assert_triangle(draw_triangle(context))
    context.release()
    egl = _egl_context()
    with egl:
        assert_triangle(draw_triangle(egl))
    egl.release()


def _marker(ctx, rgb):
    """A 4x4 framebuffer cleared to ``rgb``: reading it back shows which context is current."""
    fbo = ctx.framebuffer([ctx.renderbuffer((4, 4))])
    fbo.use()
    ctx.clear(*rgb, 1.0)
    return fbo


def test_egl_and_osmesa_alive_together():
    egl = _egl_context()
    with egl:
        egl_marker = _marker(egl, (0.0, 1.0, 0.0))
    context = create_osmesa_context()
    try:
        with context:
            osmesa_marker = _marker(context, (1.0, 0.0, 0.0))
        for _ in range(2):
            with egl:
                assert egl_marker.read(components=4)[:4] == b"\x00\xff\x00\xff"
                assert_triangle(draw_triangle(egl))
            with context:
                assert osmesa_marker.read(components=4)[:4] == b"\xff\x00\x00\xff"
                assert_triangle(draw_triangle(context))
        with egl:
            with context:  # leaving it binds the EGL context again
                assert osmesa_marker.read(components=4)[:4] == b"\xff\x00\x00\xff"
            assert egl_marker.read(components=4)[:4] == b"\x00\xff\x00\xff"
    finally:
        context.release()
        egl.release()


def test_osmesa_created_while_egl_current():
    egl = _egl_context()  # current after creation; EGL believes it stays current
    egl_marker = _marker(egl, (0.0, 1.0, 0.0))
    context = create_osmesa_context()  # takes over (and tells EGL)
    try:
        osmesa_marker = _marker(context, (1.0, 0.0, 0.0))
        with egl:
            assert egl_marker.read(components=4)[:4] == b"\x00\xff\x00\xff"
        with context:
            assert osmesa_marker.read(components=4)[:4] == b"\xff\x00\x00\xff"
    finally:
        context.release()
        egl.release()


@needs_no_osmesa
def test_missing_library(monkeypatch):
    monkeypatch.setattr(osmesa, "_lib", None)
    monkeypatch.setattr(osmesa, "_library_names", lambda: ["libOSMesa-missing.so.8"])
    with pytest.raises(GLUnavailableError, match="libosmesa6") as info:
        create_osmesa_context()
    assert "\n" not in str(info.value)
    assert not osmesa.osmesa_available()


def test_version_too_high():
    with pytest.raises(GLUnavailableError, match="9.9"):
        create_osmesa_context(require=990)
