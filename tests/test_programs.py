"""Programs with any set of stages (renderer.gl.programs), on the fixture shaders in
tests/fixtures/shaders/: each stage really runs (pixels, primitive counts and buffer
values that only that stage can produce), and errors name the stage, file and line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer.errors import ArgumentError, ShaderError
from renderer.gl.programs import ProgramLibrary, build_program, check_stages

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "shaders"


@pytest.fixture
def gl(gl_available):
    from renderer.gl.context import create_context

    context = create_context()
    with context.ctx:
        if context.ctx.version_code < 430:
            context.release()
            pytest.skip(f"needs OpenGL 4.3 (tessellation, compute); this one has {context.ctx.version_code}")
        yield context
    context.poolable = False  # a failed compile leaves an object behind: do not reuse the context
    context.release()


def test_a_geometry_stage_turns_points_into_quads(gl):
    ctx = gl.ctx
    prog = build_program(ctx, {"vertex": "pass.vert", "geometry": "grow.geom", "fragment": "red.frag"}, root=FIXTURES)
    fbo = ctx.simple_framebuffer((64, 64))
    fbo.use()
    fbo.clear(0, 0, 0, 1)
    vbo = ctx.buffer(np.zeros(2, np.float32).tobytes())
    ctx.vertex_array(prog, [(vbo, "2f", "in_position")]).render(mode=ctx.POINTS, vertices=1)
    image = np.frombuffer(fbo.read(components=3), np.uint8).reshape(64, 64, 3)
    red = image[..., 0] > 127
    # One point at the centre; the geometry shader emits the quad [-0.5, 0.5]^2 in NDC:
    # window x, y in [16, 48], so exactly the 32 x 32 pixels whose centres lie inside.
    expected = np.zeros((64, 64), bool)
    expected[16:48, 16:48] = True
    np.testing.assert_array_equal(red, expected)


@pytest.mark.parametrize("level", [1, 3, 6])
def test_tessellation_stages_subdivide_a_patch_by_its_level(gl, level):
    ctx = gl.ctx
    prog = build_program(ctx, {"vertex": "pass.vert", "tess_control": "quad.tesc", "tess_evaluation": "quad.tese",
                               "fragment": "red.frag"}, root=FIXTURES)
    prog["level"].value = float(level)
    fbo = ctx.simple_framebuffer((32, 32))
    fbo.use()
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)
    vao = ctx.vertex_array(prog, [(ctx.buffer(corners.tobytes()), "2f", "in_position")])
    ctx.patch_vertices = 4
    query = ctx.query(primitives=True)
    with query:
        vao.render(mode=ctx.PATCHES, vertices=4)
    # A quad domain at equal inner and outer level n is n x n quads, two triangles each.
    assert query.primitives == 2 * level * level


def test_a_compute_program_runs_over_a_buffer(gl):
    ctx = gl.ctx
    shader = build_program(ctx, {"compute": "double.comp"}, root=FIXTURES)
    data = np.arange(1, 17, dtype=np.float32)
    buffer = ctx.buffer(data.tobytes())
    buffer.bind_to_storage_buffer(0)
    shader.run(group_x=2)
    np.testing.assert_array_equal(np.frombuffer(buffer.read(), np.float32), data * 2)


def test_a_compile_error_names_the_stage_file_and_line(gl):
    with pytest.raises(ShaderError) as info:
        build_program(gl.ctx, {"vertex": "pass.vert", "geometry": "broken.geom", "fragment": "red.frag"},
                      root=FIXTURES)
    message = str(info.value)
    assert message.startswith("GLSL compile error in the geometry stage, shaders/broken.geom:6"), message
    assert "not_declared" in message


def test_the_library_caches_by_stages_and_defines(gl):
    library = ProgramLibrary(gl.ctx, root=FIXTURES)
    stages = {"vertex": "pass.vert", "fragment": "red.frag"}
    a = library.program(stages)
    assert library.program(dict(reversed(stages.items()))) is a
    assert library.program(stages, {"EXTRA": 1}) is not a
    assert len(library) == 2
    library.release()
    assert len(library) == 0


@pytest.mark.parametrize("stages, words", [
    ({"vertex": "a.vert"}, "fragment"),
    ({"compute": "a.comp", "vertex": "a.vert"}, "compute stage only"),
    ({"vertex": "a.vert", "tess_control": "a.tesc", "fragment": "a.frag"}, "tess_evaluation"),
    ({"vertex": "a.vert", "pixel": "a.frag"}, "unknown shader stage 'pixel'"),
])
def test_impossible_stage_sets_are_refused(stages, words):
    with pytest.raises(ArgumentError, match=words):
        check_stages(stages)


def test_stages_come_out_in_pipeline_order():
    given = {"fragment": "f", "geometry": "g", "vertex": "v", "tess_evaluation": "e", "tess_control": "c"}
    assert list(check_stages(given)) == ["vertex", "tess_control", "tess_evaluation", "geometry", "fragment"]


# ------------------------------------------------------------------------------------
# the library lives with the context


def _user_scene(tmp_path, colour: str):
    """A sphere drawn by a user program whose source is new to this process (so the
    first renderer must compile it), and a cube drawn by ours."""
    from renderer import Camera, Material, PointLight, Program, Scene, shapes

    path = tmp_path / f"solid{len(list(tmp_path.iterdir()))}.frag"
    path.write_text(f"#version 330 core\n// {path}\nout vec4 c;\nvoid main() {{ c = vec4({colour}, 1.0); }}\n")
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 16, 8), material=Material(shader=Program.from_files(path)))
    scene.add(shapes.cube(0.5), material=Material(diffuse=(0.8, 0.5, 0.2)))
    scene.add(PointLight(position=(2, 3, 4), color=(1, 1, 1)))
    return scene, Camera.perspective(45).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))


def test_a_second_renderer_on_the_pooled_context_compiles_nothing(gl_available, tmp_path, monkeypatch):
    import moderngl

    from conftest import count_live_gl_objects
    from renderer.gl.context import release_pooled_contexts
    from renderer.render.offscreen import OffscreenRenderer

    monkeypatch.delenv("RENDERER_GL_POOL", raising=False)
    scene, camera = _user_scene(tmp_path, "1.0, 0.5, 0.0")
    with OffscreenRenderer(32, 32, backend="egl") as first:
        ctx, library = first.ctx, first._frames.drawer.programs
        before = library.compiles
        expected = first.render(scene, camera)
        compiled = library.compiles - before
        programs = list(library._programs.values())
    assert compiled >= 2  # the user's program, ours for the cube
    assert (expected[16, 16, :3] == (255, 128, 0)).all()
    with OffscreenRenderer(32, 32, backend="egl") as second:
        assert second.ctx is ctx  # the pooled context ...
        with second.ctx:  # ... still holds the programs: closing the first released none
            assert count_live_gl_objects(second.ctx)["Program"] == len(library) == len(programs)
        mine = second._frames.drawer.programs
        before = mine.compiles
        np.testing.assert_array_equal(second.render(scene, camera), expected)
        assert mine.compiles == before  # nothing compiled again
    assert not any(isinstance(p.mglo, moderngl.InvalidObject) for p in programs)
    release_pooled_contexts()  # the context's destruction releases its programs
    assert len(library) == 0 and all(isinstance(p.mglo, moderngl.InvalidObject) for p in programs)


def test_a_context_that_saw_a_failed_compile_is_destroyed_with_its_programs(gl_available, tmp_path):
    import moderngl

    from renderer.render.offscreen import OffscreenRenderer

    scene, camera = _user_scene(tmp_path, "1.0, 0.0, 0.0")
    broken, _ = _user_scene(tmp_path, "not_declared")
    with OffscreenRenderer(16, 16, backend="egl") as r:
        ctx, library = r.ctx, r._frames.drawer.programs
        r.render(scene, camera)
        programs = list(library._programs.values())
        with pytest.raises(ShaderError, match="not_declared"):
            r.render(broken, camera)
        assert library.failed
    assert len(library) == 0 and all(isinstance(p.mglo, moderngl.InvalidObject) for p in programs)
    with OffscreenRenderer(16, 16, backend="egl") as r:
        assert r.ctx is not ctx and not r._frames.drawer.programs.failed


def test_a_pooled_context_keeps_at_most_pooled_programs(gl_available, tmp_path, monkeypatch):
    import moderngl

    from renderer.gl import context
    from renderer.render.offscreen import OffscreenRenderer

    monkeypatch.delenv("RENDERER_GL_POOL", raising=False)
    monkeypatch.setattr(context, "POOLED_PROGRAMS", 1)
    scene, camera = _user_scene(tmp_path, "0.0, 0.0, 1.0")
    with OffscreenRenderer(16, 16, backend="egl") as r:
        ctx, library = r.ctx, r._frames.drawer.programs
        r.render(scene, camera)
        programs = list(library._programs.values())
    assert len(programs) > 1 and len(library) == 0  # pooled without them ...
    assert all(isinstance(p.mglo, moderngl.InvalidObject) for p in programs)
    with OffscreenRenderer(16, 16, backend="egl") as r:
        assert r.ctx is ctx and r._frames.drawer.programs is library  # ... but pooled
        assert (r.render(scene, camera)[8, 8, :3] == (0, 0, 255)).all()
