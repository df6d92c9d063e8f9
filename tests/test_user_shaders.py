"""Your own shaders (renderer.Program, Material(shader=...)): a user's GLSL files,
anywhere on disk, that include our blocks and get our uniforms. Checked against
analytic normals of a sphere, our own lighting (the same equation through the
user's file), the silhouette a displacing vertex shader must give, and error
messages that name the user's own file and line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from renderer import Camera, Material, PointLight, Program, Scene, shapes
from renderer.errors import ArgumentError, ArgumentTypeError, SceneError, ShaderError
from renderer.loaders.scene_file import parse_scene

USER = Path(__file__).resolve().parent / "fixtures" / "user_shaders"
SIZE = 96
XMAG = 1.25  # the orthographic camera sees [-1.25, 1.25]^2


def _ortho_camera():
    return Camera.orthographic(XMAG, XMAG, near=1.0, far=10.0).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))


def _pixel_centres(size=SIZE):
    """World x, y of every pixel centre (image rows top first) for _ortho_camera."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x = np.broadcast_to(c[None, :], (size, size)) * XMAG
    y = np.broadcast_to(c[::-1, None], (size, size)) * XMAG
    return x, y


def _sphere_scene(material):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 96, 48), material=material)
    scene.add(PointLight(position=(2, 3, 4), color=(1, 1, 1)))
    return scene


def test_a_user_shader_outputting_the_normal_gives_the_analytic_normal_of_a_sphere(make_renderer):
    program = Program.from_files(fragment=USER / "normal.frag", uniforms={"gain": 1.0})
    r = make_renderer(SIZE, SIZE)
    image = r.render(_sphere_scene(Material(shader=program)), _ortho_camera())
    x, y = _pixel_centres()
    rr = x * x + y * y
    inside = rr < 0.9 ** 2
    analytic = np.stack([x, y, np.sqrt(np.clip(1 - rr, 0, 1))], axis=-1)  # eye space = world, rotated by nothing
    got = image[..., :3].astype(np.float64) / 255.0 * 2.0 - 1.0
    error = np.abs(got - analytic)[inside]
    # 96 x 48 facets: the interpolated normal of a facet's point and the sphere's
    # normal at the same pixel differ by under a degree (0.015); quantization adds 1/255.
    assert error.max() < 0.025, error.max()
    assert (image[~(rr < 1.02)][:, :3] == 0).all()  # nothing outside the sphere


def test_user_uniforms_set_from_python_take_effect_without_a_recompile(make_renderer):
    program = Program.from_files(fragment=USER / "normal.frag", uniforms={"gain": 1.0})
    scene = _sphere_scene(Material(shader=program))
    r = make_renderer(SIZE, SIZE)
    full = r.render(scene, _ortho_camera()).astype(int)
    compiled = len(r._frames.drawer.programs)
    program["gain"] = 0.5
    half = r.render(scene, _ortho_camera()).astype(int)
    assert len(r._frames.drawer.programs) == compiled
    inside = full[..., 0] > 0
    assert np.abs(half[inside, :3] - full[inside, :3] / 2.0).max() <= 1.0


def test_a_user_shader_gets_our_matrices_lights_and_material(make_renderer):
    """lit.frag evaluates our lighting equation (include "lighting.glsl") on the
    uniforms the renderer sets: the same image as our own Phong program."""
    material = dict(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.4, 0.2), specular=(0.5, 0.5, 0.5), shininess=30)
    r = make_renderer(SIZE, SIZE)
    camera = Camera.perspective(40).look_at((1, 1.5, 4), (0, 0, 0), (0, 1, 0))
    ours = r.render(_sphere_scene(Material(**material)), camera).astype(int)
    program = Program.from_files(USER / "lit.frag", uniforms={"tint": (1, 1, 1)})
    theirs = r.render(_sphere_scene(Material(**material, shader=program)), camera).astype(int)
    assert np.abs(ours - theirs).max() <= 1
    assert (ours[..., :3] > 0).any()
    program["tint"] = (1, 0, 0)
    red = r.render(_sphere_scene(Material(**material, shader=program)), camera).astype(int)
    assert red[..., 1:3].max() == 0 and np.abs(red[..., 0] - ours[..., 0]).max() <= 1


def test_a_user_vertex_shader_moves_the_silhouette_where_it_says(make_renderer):
    program = Program.from_files(vertex=USER / "swell.vert", fragment=USER / "normal.frag",
                                 uniforms={"swell": 0.1, "gain": 1.0})
    r = make_renderer(SIZE, SIZE)
    image = r.render(_sphere_scene(Material(shader=program)), _ortho_camera())
    x, y = _pixel_centres()
    radius = np.sqrt(x * x + y * y)
    covered = image[..., :3].any(axis=2)
    pixel = 2 * XMAG / SIZE
    assert covered[radius < 1.1 - pixel].all() and not covered[radius > 1.1 + pixel].any()


def test_a_user_shader_with_an_error_is_reported_by_its_own_file_and_line(make_renderer, tmp_path):
    path = tmp_path / "mine" / "broken.frag"
    path.parent.mkdir()
    shutil.copy(USER / "broken.frag", path)
    r = make_renderer(16, 16)
    with pytest.raises(ShaderError) as info:
        r.render(_sphere_scene(Material(shader=Program.from_files(path))), _ortho_camera())
    first = str(info.value).splitlines()[0]
    assert first.startswith(f"GLSL compile error in the fragment stage, {path}:6:"), first
    assert "not_a_variable" in str(info.value)


def test_a_user_shader_under_the_current_folder_is_named_relative_to_it(make_renderer, tmp_path, monkeypatch):
    shutil.copy(USER / "broken.frag", tmp_path / "broken.frag")
    monkeypatch.chdir(tmp_path)
    r = make_renderer(16, 16)
    with pytest.raises(ShaderError, match=r"^GLSL compile error in the fragment stage, broken\.frag:6:"):
        r.render(_sphere_scene(Material(shader=Program.from_files("broken.frag"))), _ortho_camera())


@pytest.mark.parametrize("call, error, words", [
    (lambda: Program(), ArgumentError, "at least one shader file"),
    (lambda: Program(fragment="/nonexistent/x.frag"), ArgumentError, "fragment shader: file not found"),
    (lambda: Program.from_files(USER / "normal.frag", USER / "normal.frag"), ArgumentError, "two fragment"),
    (lambda: Program.from_files(USER), ArgumentError, "cannot tell the stage"),
    (lambda: Program(fragment=3), ArgumentTypeError, "fragment must be a path"),
    (lambda: Program(fragment=USER / "normal.frag", uniforms={"model_view": 1.0}), ArgumentError, "set by the renderer"),
    (lambda: Program(fragment=USER / "normal.frag", uniforms={"gain": "x"}), ArgumentTypeError, "must be a number"),
    (lambda: Program(fragment=USER / "normal.frag", uniforms={"gain": [1, 2, 3, 4, 5]}), ArgumentError, "5 numbers"),
    (lambda: Program(fragment=USER / "normal.frag", uniforms={"1x": 1.0}), ArgumentError, "GLSL identifier"),
    (lambda: Material(shader="toon.frag"), ArgumentTypeError, "shader must be a renderer.Program"),
])
def test_bad_programs_are_refused_naming_the_argument(call, error, words):
    with pytest.raises(error, match=words):
        call()


def test_uniform_values_are_converted_as_gl_takes_them(tmp_path):
    (tmp_path / "u.frag").write_text("#version 330 core\nuniform bool a;\nuniform int b;\nuniform float c;\n"
                                     "uniform vec3 d;\nuniform mat4 e;\nout vec4 f;\nvoid main() { f = vec4(c); }\n")
    m = np.arange(16.0).reshape(4, 4)
    p = Program(fragment=tmp_path / "u.frag", uniforms={"a": True, "b": 2, "c": 0.5, "d": (1, 2, 3), "e": m})
    assert p["a"] == 1 and p["b"] == 2 and p["c"] == 0.5 and p["d"] == (1.0, 2.0, 3.0)
    assert p["e"] == tuple(m.T.reshape(-1))  # column by column, as GL reads a mat4


def test_the_scene_file_shader_and_uniform_commands(make_renderer, tmp_path):
    shutil.copy(USER / "normal.frag", tmp_path / "normal.frag")
    text = ("size 32 32\ncamera 0 0 5 0 0 0 0 1 0 30\nshader normal.frag\nuniform gain 1\nsphere 0 0 0 1\n"
            "uniform gain 0.5\nsphere 0 0 -50 1\n")
    scene = parse_scene(text, path="s.txt", base_dir=tmp_path)
    near, far = (n.material for n in scene.nodes if n.mesh is not None)
    assert near.shader["gain"] == 1.0 and far.shader["gain"] == 0.5  # each keeps its own
    assert near.shader.stages == {"fragment": str(tmp_path / "normal.frag")}
    image = make_renderer(32, 32).render(scene)
    assert abs(int(image[16, 16, 2]) - 255) <= 2  # the normal at the centre faces the eye: blue 1


@pytest.mark.parametrize("text, words", [
    ("shader missing.frag\n", "s.txt:1: shader: fragment shader: file not found"),
    ("shader file.txt\n", "s.txt:1: shader: cannot tell the stage"),
    ("uniform gain 1\n", "s.txt:1: uniform: no shader is set"),
    ("shader normal.frag\nuniform projection 1\n", "s.txt:2: uniform: uniform 'projection' is set by the renderer"),
    ("shader normal.frag\nuniform gain 1 2 3 4 5\n", "s.txt:2: uniform expects a uniform name and 1 to 4"),
])
def test_bad_shader_lines_name_the_file_and_line(tmp_path, text, words):
    shutil.copy(USER / "normal.frag", tmp_path / "normal.frag")
    with pytest.raises(SceneError, match=words.replace("(", r"\(")):
        parse_scene(text + "camera 0 0 5 0 0 0 0 1 0 30\nsphere 0 0 0 1\n",
                    path="s.txt", base_dir=tmp_path)


# ------------------------------------------------------------------------------------
# programs as data read once: by content, declared uniforms


SOLID = "#version 330 core\nout vec4 frag_color;\nvoid main() {{ frag_color = vec4({rgb}, 1.0); }}\n"


def test_an_edited_shader_file_is_compiled_again_and_an_unchanged_one_is_not(make_renderer, tmp_path):
    path = tmp_path / "solid.frag"
    path.write_text(SOLID.format(rgb="1.0, 0.0, 0.0"))
    r = make_renderer(16, 16)
    camera = _ortho_camera()
    red = r.render(_sphere_scene(Material(shader=Program.from_files(path))), camera)
    assert tuple(red[8, 8, :3]) == (255, 0, 0)
    compiled = len(r._frames.drawer.programs)
    again = r.render(_sphere_scene(Material(shader=Program.from_files(path))), camera)  # the same file, made again
    assert tuple(again[8, 8, :3]) == (255, 0, 0) and len(r._frames.drawer.programs) == compiled
    path.write_text(SOLID.format(rgb="0.0, 1.0, 0.0"))
    edited = Program.from_files(path)
    green = r.render(_sphere_scene(Material(shader=edited)), camera)
    assert tuple(green[8, 8, :3]) == (0, 255, 0)  # the edited file, not the program compiled before
    assert len(r._frames.drawer.programs) > compiled
    path.unlink()  # read when it was made: the file is not needed any more
    assert tuple(r.render(_sphere_scene(Material(shader=edited.copy())), camera)[8, 8, :3]) == (0, 255, 0)


def test_an_error_in_a_users_include_names_the_include_and_its_line(make_renderer, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "helpers.glsl").write_text("// helpers\n\nfloat helper() { return not_declared_here; }\n")
    (tmp_path / "mine" / "main.frag").write_text('#version 330 core\nout vec4 c;\n#include "helpers.glsl"\n'
                                                 "void main() { c = vec4(helper()); }\n")
    with pytest.raises(ShaderError) as info:
        make_renderer(16, 16).render(_sphere_scene(Material(shader=Program.from_files(tmp_path / "mine" / "main.frag"))),
                                     _ortho_camera())
    message = str(info.value)
    assert message.startswith(f"GLSL compile error in the fragment stage, {tmp_path / 'mine' / 'helpers.glsl'}:3:"), message
    assert "not_declared_here" in message


def test_a_misspelt_uniform_is_refused_naming_those_the_program_declares(tmp_path):
    program = Program.from_files(USER / "lit.frag", uniforms={"tint": (1, 1, 1)})
    words = r"program 'lit' \(lit\.frag\) declares no uniform 'tnit' \(did you mean 'tint'\?\); the uniforms it declares: tint$"
    with pytest.raises(ArgumentError, match=words):
        Program.from_files(USER / "lit.frag", uniforms={"tnit": (1, 0, 0)})
    with pytest.raises(ArgumentError, match=words):
        program.set(tnit=(1, 0, 0))
    with pytest.raises(ArgumentError, match=words):
        program["tnit"] = (1, 0, 0)
    with pytest.raises(ArgumentError, match="declares no uniform 'strenght'; the uniforms it declares: tint$"):
        program.copy(strenght=1.0)
    assert program["tint"] == (1.0, 1.0, 1.0) and set(program.uniforms) == {"tint"}  # nothing was set
    shutil.copy(USER / "lit.frag", tmp_path / "lit.frag")
    with pytest.raises(SceneError, match=r"s\.txt:2: uniform: program 'lit' \(lit\.frag\) declares no uniform 'tnit'"):
        parse_scene("shader lit.frag\nuniform tnit 1 0 0\ncamera 0 0 5 0 0 0 0 1 0 30\nsphere 0 0 0 1\n",
                    path="s.txt", base_dir=tmp_path)
    (tmp_path / "none.frag").write_text("#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n")
    with pytest.raises(ArgumentError, match="declares no uniform 'gain'; it declares no uniforms of its own"):
        Program.from_files(tmp_path / "none.frag", uniforms={"gain": 1.0})


def test_a_declared_uniform_the_compiler_optimizes_out_can_be_set(make_renderer, tmp_path):
    (tmp_path / "unused.frag").write_text("#version 330 core\nuniform float unused;\nuniform vec3 color;\n"
                                          "out vec4 c;\nvoid main() { c = vec4(color, 1.0); }\n")
    program = Program.from_files(tmp_path / "unused.frag", uniforms={"unused": 2.0, "color": (0, 0, 1)})
    image = make_renderer(16, 16).render(_sphere_scene(Material(shader=program)), _ortho_camera())
    assert tuple(image[8, 8, :3]) == (0, 0, 255)


def test_uniform_declarations_are_read_from_the_source_text():
    from renderer.scene.program import declared_uniforms

    text = """
    uniform float a;                      // one
    uniform vec3 b, c[4];                 /* several, an array */
    layout(location = 3) uniform highp mat4 d;
    uniform vec2 e = vec2(1.0, f(2.0)), g;
    // uniform float commented_out;
    /* uniform float also_commented;
       out */
    layout(std140) uniform Block { vec4 member; } block;
    uniform sampler2D
        tex;
    float uniform_scale;
    """
    assert declared_uniforms(text) == {"a", "b", "c", "d", "e", "g", "tex"}


def test_a_uniform_a_program_does_not_set_has_its_initial_value_whoever_set_it_before(gl_available, tmp_path):
    """One compiled program serves every Program of the same sources, and outlives
    renderers (the pooled context keeps it): a uniform one Program sets must not
    leak into another's draws, in the same frame or in a later renderer's."""
    from renderer.gl.context import release_pooled_contexts
    from renderer.render.offscreen import OffscreenRenderer

    path = tmp_path / "gain.frag"
    path.write_text("#version 330 core\nuniform float gain = 1.0;\nout vec4 c;\n"
                    "void main() { c = vec4(gain, 0.0, 0.0, 1.0); }\n")

    def scene(*programs):
        s = Scene(background=(0, 0, 0))
        for k, program in enumerate(programs):
            s.add(shapes.cube(0.4), matrix=np.array([[1, 0, 0, 0.6 * (2 * k - 1)], [0, 1, 0, 0], [0, 0, 1, 0],
                                                     [0, 0, 0, 1.0]]), material=Material(shader=program))
        return s

    def reds(image):
        return int(image[16, 8, 0]), int(image[16, 24, 0])

    set_half, unset = Program.from_files(path, uniforms={"gain": 0.5}), Program.from_files(path)
    with OffscreenRenderer(32, 32, backend="egl") as r:
        assert reds(r.render(scene(set_half, unset), _ortho_camera())) == (128, 255)  # in one frame
    with OffscreenRenderer(32, 32, backend="egl") as r:  # the pooled context: gain was last set to 0.5
        assert reds(r.render(scene(unset, unset), _ortho_camera())) == (255, 255)
    release_pooled_contexts()
