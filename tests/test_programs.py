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
