"""Contexts, backends and shader error reporting."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from renderer import Camera, Material, PointLight, Scene, shapes
from renderer.errors import GLUnavailableError, ShaderError
from renderer.gl.programs import ShaderSource, build_program

from cli_inproc import run_cli
from conftest import REPO, no_gl


def _scene():
    s = Scene(background=(0.1, 0.2, 0.3))
    s.add(shapes.sphere(0.6, 24, 16), material=Material(diffuse=(0.8, 0.3, 0.1), specular=(1, 1, 1), shininess=30))
    s.add(PointLight((1, 2, 3), (1, 1, 1)))
    return s


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_each_backend_renders(make_renderer, backend):
    try:
        r = make_renderer(48, 32, samples=1, backend=backend)
    except GLUnavailableError as exc:
        no_gl(f"{backend} not available here: {exc}")
    assert r.backend == backend
    cam = Camera.perspective(40).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))
    image = r.render(_scene(), cam)
    assert tuple(image[0, 0]) == (26, 51, 76, 255)  # the background, 0.1 0.2 0.3
    assert image[16, 24, 0] > 100  # the sphere is drawn at the centre


def test_egl_and_osmesa_give_the_same_pixels(make_renderer):
    try:
        a = make_renderer(40, 40, samples=1, backend="egl")
        b = make_renderer(40, 40, samples=1, backend="osmesa")
    except GLUnavailableError as exc:
        no_gl(str(exc))
    cam = Camera.perspective(40).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))
    scene = _scene()
    ia, ib = a.render(scene, cam), b.render(scene, cam)
    diff = np.abs(ia.astype(int) - ib.astype(int)).max(axis=2)
    if a.ctx.info["GL_RENDERER"] == b.ctx.info["GL_RENDERER"]:  # one implementation behind both (llvmpipe here)
        assert diff.max() <= 1
    else:  # EGL on a GPU's driver, OSMesa in software: the same within rounding but for
        # silhouette pixels (about 4 % of this image: the sphere's outline is ~62 of 1600)
        assert (diff <= 2).mean() >= 0.95 and np.median(diff) <= 1
    # two renderers alive in one process, used alternately, each keep their state
    assert np.array_equal(a.render(scene, cam), ia)


def _run(args, **env):
    e = dict(os.environ)
    e.update(env)
    return subprocess.run([sys.executable, "-m", "renderer", *args], capture_output=True, text=True, env=e, cwd=REPO)


def test_renderer_info_prints_backend_and_limits(gl_available):
    out = run_cli("info", cwd=REPO)  # in process (tests/cli_inproc.py); the library loading below needs fresh ones
    assert out.returncode == 0, out.stderr
    for key in ("backend:", "GL renderer:", "GL version:", "max texture size:", "max samples:", "max renderbuffer size:"):
        assert key in out.stdout


def test_no_egl_falls_back_to_osmesa(gl_available):
    """Whether OSMesa is there is decided here, by loading the library, not from
    what the run prints: a fallback that is broken (and says so on stderr) fails
    this test instead of passing for "OSMesa not installed"."""
    from renderer.gl import osmesa

    if not osmesa.osmesa_available():
        no_gl("libOSMesa not found (install the Debian/Ubuntu package libosmesa6): no fallback to test")
    out = _run(["info"], GLCONTEXT_LINUX_LIBEGL="/nonexistent/libEGL.so.1", RENDERER_GL="auto")
    assert out.returncode == 0, out.stderr
    assert "backend:               osmesa" in out.stdout, (out.stdout, out.stderr)


def test_no_opengl_at_all_is_one_clear_line():
    out = _run(["info"], GLCONTEXT_LINUX_LIBEGL="/nonexistent/libEGL.so.1",
               RENDERER_OSMESA_LIBRARY="/nonexistent/libOSMesa.so.8", RENDERER_GL="auto")
    assert out.returncode == 1
    err = out.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert "libegl" in err.lower() and "libosmesa6" in err


def test_unknown_backend_is_refused():
    out = run_cli("info", env={"RENDERER_GL": "vulkan"}, cwd=REPO)  # refused before any library is loaded
    assert out.returncode == 1 and "RENDERER_GL" in out.stderr


def test_includes_carry_line_numbers_per_file(tmp_path):
    (tmp_path / "include").mkdir()
    (tmp_path / "include" / "util.glsl").write_text("// util\nfloat twice(float x) { return 2.0 * x; }\n")
    (tmp_path / "a.frag").write_text('#version 330 core\n#include "util.glsl"\nout vec4 c;\nvoid main() { c = vec4(twice(0.5)); }\n')
    src = ShaderSource("a.frag", {"FOO": 1}, root=tmp_path)
    assert src.files == ["shaders/a.frag", "shaders/include/util.glsl"]
    # file k's line n is numbered k * LINE_STRIDE + n (source string k): see renderer/gl/programs.py
    assert "#define FOO 1" in src.text and "#line 10001 1" in src.text and "#line 3 0" in src.text


def test_compile_error_names_file_and_line(gl_available, tmp_path):
    from renderer.gl.context import create_context

    (tmp_path / "include").mkdir()
    (tmp_path / "include" / "bad.glsl").write_text("// a helper\n\nfloat broken() { return undefined_name; }\n")
    (tmp_path / "ok.vert").write_text("#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    (tmp_path / "main.frag").write_text('#version 330 core\nout vec4 c;\n#include "bad.glsl"\nvoid main() { c = vec4(broken()); }\n')
    (tmp_path / "typo.frag").write_text("#version 330 core\nout vec4 c;\n\nvoid main() { c = vec4(1.0) }\n")
    gl = create_context()
    try:
        with gl.ctx:
            with pytest.raises(ShaderError) as info:
                build_program(gl.ctx, {"vertex": "ok.vert", "fragment": "main.frag"}, root=tmp_path)
            assert "shaders/include/bad.glsl:3" in str(info.value)
            assert "undefined_name" in str(info.value)
            with pytest.raises(ShaderError) as info:
                build_program(gl.ctx, {"vertex": "ok.vert", "fragment": "typo.frag"}, root=tmp_path)
            assert "shaders/typo.frag:4" in str(info.value)
    finally:
        gl.poolable = False  # moderngl leaves the failed programs behind: destroy, don't reuse
        gl.release()


@pytest.mark.parametrize("features_on", [False, True])
def test_the_shipped_shader_variants_compile(make_renderer, features_on):
    from renderer.render.variants import DepthVariant, MeshVariant, OutputFeatures
    from renderer.scene.material import ILLUMINATIONS, SHADINGS

    r = make_renderer(8, 8)
    with r.ctx:
        for shading in SHADINGS:
            for illumination in ILLUMINATIONS:
                on = features_on
                prog = r._frames.drawer.program(MeshVariant(shading, illumination, "sampled" if on else "none", on,
                                                             output=OutputFeatures(srgb=on, spot=on)))
                assert "model_view" in prog and "num_lights" in prog
                assert ("material_texture" in prog) == on
        assert "model_view" in r._frames.drawer.program(DepthVariant())


def test_link_error_names_both_files(gl_available, tmp_path):
    from renderer.gl.context import create_context

    (tmp_path / "a.vert").write_text("#version 330 core\nout vec3 v_x;\nvoid main() { v_x = vec3(1.0); gl_Position = vec4(0.0); }\n")
    (tmp_path / "b.frag").write_text("#version 330 core\nin vec4 v_x;\nout vec4 c;\nvoid main() { c = v_x; }\n")
    gl = create_context()
    try:
        with gl.ctx:
            with pytest.raises(ShaderError) as info:
                build_program(gl.ctx, {"vertex": "a.vert", "fragment": "b.frag"}, root=tmp_path)
        msg = str(info.value)
        assert "link" in msg and "shaders/a.vert" in msg and "shaders/b.frag" in msg and "v_x" in msg
    finally:
        gl.poolable = False
        gl.release()
