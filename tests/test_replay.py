"""HW2's keyboard controls (CourseControls), the grader's key scripts (keyscript)
and replaying them headlessly (replay), down to the grader images of the course.

The semantics come from the HW2 skeleton's main.cpp (keyboard, specialKey),
variables.h (amountinit = 5) and readfile.cpp (eye/up/amount/scale/translate set
up after reading), with Transform::left/up as the two students whose grader images
we compare with implemented them; see renderer/course_controls.py.
"""

from __future__ import annotations

import argparse
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from renderer import transforms
from renderer.controls.course import CourseControls
from renderer.errors import SceneError
from renderer.loaders.keyscript import ESC, Action, load_keyscript, parse_keyscript
from renderer.cli.replay import add_replay_parser, cmd_replay
from renderer.render.replay import output_name, replay
from renderer.loaders.scene_file import SceneWarning, parse_scene

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "cse167x"
HW2 = SHARED / "hw2"
S2 = math.sqrt(2.0)


def demo_controls() -> CourseControls:
    """demo.txt's camera: eye (0, -2, 2), center 0, up (0, 1, 1), fovy 30."""
    return CourseControls.from_scene(parse_scene("size 50 50\ncamera 0 -2 2 0 0 0 0 1 1 30\nteapot 0.1\n"))


def presses(controls, keys):
    return [controls.press(k) for k in keys]


# ------------------------------------------------------------------------------------
# CourseControls


def test_from_scene_takes_the_camera_line_and_orthogonalizes_up():
    c = demo_controls()
    np.testing.assert_allclose(c.eye, (0, -2, 2))
    np.testing.assert_allclose(c.up, (0, 1 / S2, 1 / S2))
    np.testing.assert_allclose(c.center, (0, 0, 0), atol=1e-12)
    assert (c.amount, c.mode, c.tx, c.ty, c.sx, c.sy) == (5, "view", 0.0, 0.0, 1.0, 1.0)
    # readfile.cpp: upinit = Transform::upvector(up, eye - center): (0 1 1) against eye (0 0 5) is (0 1 0)
    c = CourseControls.from_scene(parse_scene("camera 0 0 5 0 0 0 0 1 1 45\nteapot 1\n"))
    np.testing.assert_allclose(c.up, (0, 1, 0), atol=1e-12)
    cam = c.camera()
    assert (cam.kind, cam.fovy, cam.near, cam.far) == ("perspective", 45.0, 0.1, 99.0)  # HW2's near/far


def test_left_and_right_rotate_the_eye_about_up():
    c = demo_controls()
    c.amount = 90
    assert c.press("left")
    # R(up, 90) e = up x e for e orthogonal to up: (0 1 1)/sqrt2 x (0 -2 2) = (4 0 0)/sqrt2
    np.testing.assert_allclose(c.eye, (2 * S2, 0, 0), atol=1e-12)
    np.testing.assert_allclose(c.up, (0, 1 / S2, 1 / S2), atol=1e-12)  # left does not turn up
    assert c.press("right")
    np.testing.assert_allclose(c.eye, (0, -2, 2), atol=1e-12)
    # the eye went towards the camera's right (+x: cross(forward, up) at the start)
    c.amount = 5
    c.press("left")
    assert c.eye[0] > 0


def test_up_and_down_rotate_eye_and_up_about_up_cross_eye():
    c = demo_controls()
    c.amount = 90
    assert c.press("up")
    # axis = up x eye = +x; rotate(-90, x): (0 -2 2) -> (0 2 2), the eye moved towards up
    np.testing.assert_allclose(c.eye, (0, 2, 2), atol=1e-12)
    np.testing.assert_allclose(c.up, (0, 1 / S2, -1 / S2), atol=1e-12)  # minus the old eye direction
    assert c.press("down")
    np.testing.assert_allclose(c.eye, (0, -2, 2), atol=1e-12)
    np.testing.assert_allclose(c.up, (0, 1 / S2, 1 / S2), atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(["left", "right", "up", "down", "+", "-"]), max_size=60))
def test_up_stays_unit_and_orthogonal_to_eye(keys):
    c = demo_controls()
    presses(c, keys)
    assert abs(np.linalg.norm(c.up) - 1) < 1e-9
    assert abs(np.dot(c.up, c.eye)) < 1e-9
    assert abs(np.linalg.norm(c.eye) - 2 * S2) < 1e-9  # rotations about the origin
    assert np.all(np.isfinite(c.camera().view))


def test_translate_and_scale_modes_move_by_amount_hundredths():
    c = demo_controls()
    eye = c.eye.copy()
    assert c.press("t") is False and c.mode == "translate"
    assert c.press("right") and c.tx == pytest.approx(0.05)
    assert c.press("up") and c.ty == pytest.approx(0.05)
    c.press("+")  # amount 6
    c.press("left")
    c.press("down")
    assert (c.tx, c.ty) == (pytest.approx(-0.01), pytest.approx(-0.01))
    np.testing.assert_array_equal(c.eye, eye)  # the view does not move
    assert c.press("s") is False and c.mode == "scale"
    c.press("up")
    c.press("left")
    assert (c.sx, c.sy) == (pytest.approx(0.94), pytest.approx(1.06))
    expected = transforms.translate(-0.01, -0.01, 0) @ transforms.scale(0.94, 1.06, 1)
    np.testing.assert_allclose(c.object_transform(), expected)
    c.press("v")
    assert c.mode == "view" and c.press("left") and not np.allclose(c.eye, eye)


def test_amount_is_an_unclamped_int_and_r_resets_everything():
    c = demo_controls()
    presses(c, ["+"] * 3)
    assert c.amount == 8
    presses(c, ["-"] * 8)
    assert c.amount == 0
    assert c.press("left") is False  # zero degrees: nothing moves
    c.press("-")
    assert c.amount == -1  # main.cpp: amount-- with no bound; negative amounts reverse the arrows
    presses(c, ["t", "+", "+", "+", "+", "+", "+", "right", "up", "s", "right", "v", "up", "g"])
    assert c.use_glu
    assert c.press("r")
    assert (c.amount, c.mode, c.tx, c.ty, c.sx, c.sy) == (5, "view", 0.0, 0.0, 1.0, 1.0)
    np.testing.assert_allclose(c.eye, (0, -2, 2))
    np.testing.assert_allclose(c.up, (0, 1 / S2, 1 / S2))
    assert c.use_glu  # 'r' does not touch the glm switch (nor does it change the image)
    np.testing.assert_allclose(c.camera().view, transforms.look_at((0, -2, 2), (0, 0, 0), (0, 1, 1)), atol=1e-12)


@pytest.mark.parametrize("key", ["0", "h", "i", "g", "x", ESC, "home", "f1", "special:200"])
def test_other_keys_change_no_view(key):
    c = demo_controls()
    before = (c.eye.copy(), c.up.copy(), c.amount, c.mode)
    assert c.press(key) is False
    assert np.array_equal(before[0], c.eye) and np.array_equal(before[1], c.up)
    assert before[2:] == (c.amount, c.mode)


def test_status_is_one_line():
    c = demo_controls()
    c.press("t")
    s = c.status()
    assert "\n" not in s and "translate" in s and "amount 5" in s


def test_lights_do_not_move_with_the_translate_control(make_renderer):
    """A wide diffuse floor lit by a point light just above the origin, and a small
    emissive red square at the origin: translating moves the square by tx but the
    lit spot stays under the light (display.cpp applies translate/scale to the
    objects only, after the lights have been transformed by the view)."""
    from renderer import Material, PointLight, Scene, shapes

    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.plane(20, 20), material=Material(ambient=(0, 0, 0), diffuse=(1, 1, 1)))
    scene.add(shapes.plane(0.4, 0.4), matrix=transforms.translate(0, 0, 0.01),
              material=Material(ambient=(0, 0, 0), emission=(1, 0, 0)))
    scene.add(PointLight(position=(0, 0, 0.6), color=(1, 1, 1), attenuation=(0, 0, 1)))
    c = CourseControls(eye=(0, 0, 5), up=(0, 1, 0), fovy=45)
    r = make_renderer(64, 64, samples=1)

    def centroids():
        img = r.render(scene, c.camera(), object_transform=c.object_transform()).astype(float)
        red = (img[:, :, 0] > 200) & (img[:, :, 1] < 50)
        g = img[:, :, 1]
        lit = g > 0.5 * g.max()
        return np.argwhere(red).mean(axis=0), np.argwhere(lit).mean(axis=0)

    square0, spot0 = centroids()
    presses(c, ["t"] + ["right"] * 10)  # tx = 0.5
    assert c.tx == pytest.approx(0.5)
    square1, spot1 = centroids()
    expected_shift = 0.5 / (5 * math.tan(math.radians(22.5))) * 32  # 7.7 px
    assert square1[1] - square0[1] == pytest.approx(expected_shift, abs=1.0)
    assert abs(square1[0] - square0[0]) < 0.5
    assert np.abs(spot1 - spot0).max() < 1.0, "the light moved with the object transform"


# ------------------------------------------------------------------------------------
# key scripts


def test_parse_aliases_quoted_codes_literals_and_inputsave():
    text = "\n".join([
        "# a comment",
        "alias left '100'",
        "alias up '101'",
        'alias esc "27"',
        "alias twice '102' '102'   # an alias may stand for several keys",
        "",
        "input r",
        "save",
        "input + left up",
        "inputsave twice",
        'inputsave "43" esc',
        "input",
        "inputsave",
    ])
    actions = parse_keyscript(text, path="k.txt")
    assert [str(a) for a in actions] == [
        "press 'r'", "save",
        "press '+'", "press 'left' (special 100)", "press 'up' (special 101)",
        "press 'right' (special 102)", "press 'right' (special 102)", "save",
        "press '+'", "press '\\x1b'", "save",
        "save",
    ]
    assert actions[3] == Action("press", "left", 100, True, 9)
    assert actions[9] == Action("press", ESC, 27, False, 11)
    assert actions[-1].line == 13


def test_the_course_input_txt(shared_dir):
    actions = load_keyscript(shared_dir / "hw2" / "input.txt")
    assert sum(a.kind == "save" for a in actions) == 13
    keys = [a.key for a in actions if a.kind == "press"]
    assert keys[0] == "r" and keys.count("g") == 2 and "0" in keys
    assert set(keys) == {"r", "+", "-", "left", "right", "up", "down", "0", "t", "g", "s"}


@pytest.mark.parametrize("line,message", [
    ("alias x '100'", "alias names must be longer than 1 character"),
    ("alias left", "alias left expects one or more keys"),
    ("alias", "alias expects a name"),
    ("input left", "unknown key 'left': not an alias defined above"),
    ("input '10x'", "bad special key code '10x'"),
    ("input '100", "bad special key code '100"),
    ('input "300"', 'key code "300" is not a character code'),
    ("inputsave r é", "unknown key 'é'"),
    ("inptu r", "unknown command 'inptu' (expected alias, input, inputsave or save; did you mean 'input'?)"),
    ("save now", "save takes no arguments"),
    ("alias spin '100'\nalias spin2 spin", "alias spin2: spin is an alias"),
])
def test_malformed_lines_name_the_file_and_line(line, message):
    text = "# header\ninput r\n" + line + "\n"
    with pytest.raises(SceneError) as info:
        parse_keyscript(text, path="keys.txt")
    err = info.value
    line_no = 2 + line.count("\n") + 1
    assert (err.path, err.line) == ("keys.txt", line_no)
    assert str(err).startswith(f"keys.txt:{line_no}: {message}"), str(err)
    assert "\n" not in str(err)


def test_lenient_warns_and_skips_as_the_grader_did():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        actions = parse_keyscript("bogus 1\ninput r nope +\nsave\n", path="k", lenient=True)
    assert [a.key for a in actions if a.kind == "press"] == ["r", "+"]
    assert [str(w.message).split(":")[1] for w in caught] == ["1", "2"]
    assert all(issubclass(w.category, SceneWarning) for w in caught)


def test_load_keyscript_errors(tmp_path):
    with pytest.raises(SceneError, match="key script not found"):
        load_keyscript(tmp_path / "missing.txt")
    with pytest.raises(SceneError, match="is a directory"):
        load_keyscript(tmp_path)
    bad = tmp_path / "bin.txt"
    bad.write_bytes(b"input r\n\xff\xfe\n")
    with pytest.raises(SceneError, match="not UTF-8"):
        load_keyscript(bad)


# ------------------------------------------------------------------------------------
# replay


def test_output_name_is_the_graders():
    assert output_name("/a/b/demo.txt", "../input.txt", 7) == "demo.txt.input.txt.007.png"


def test_bad_key_script_fails_before_anything_is_written(tmp_path):
    scene = tmp_path / "s.txt"
    scene.write_text("size 20 20\ncamera 0 0 5 0 0 0 0 1 0 45\nteapot 1\n")
    keys = tmp_path / "k.txt"
    keys.write_text("input r\nsave\ninput wobble\nsave\n")
    out = tmp_path / "out"
    with pytest.raises(SceneError, match=r"k\.txt:3: unknown key 'wobble'"):
        replay(scene, keys, out)
    assert not out.exists()
    keys.write_text("# no saves\ninput r\n")
    assert replay(scene, keys, out) == [] and not out.exists()


def test_replay_subcommand(gl_available, tmp_path, capsys):
    scene = tmp_path / "s.txt"
    scene.write_text("size 40 30\ncamera 0 0 5 0 0 0 0 1 0 45\ndiffuse 1 0 0 1\nlight 0 0 1 0 1 1 1 1\nteapot 1\n")
    keys = tmp_path / "k.txt"
    keys.write_text("alias left '100'\ninputsave r\ninputsave left\ninput t + + + + +\ninputsave left\n"
                    'input "27"\nsave\n')  # ESC ends the run, as the viewer exits
    parser = argparse.ArgumentParser(prog="renderer")
    add_replay_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["replay", str(scene), str(keys), "--out-dir", str(tmp_path / "o"), "--size", "32x24"])
    assert (args.samples, args.lenient) == (1, False)
    assert cmd_replay(args) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [f"s.txt.k.txt.{i:03d}.png" for i in range(3)]
    assert lines == [f"wrote {tmp_path / 'o' / n} (32x24, samples=1)" for n in names]
    images = [np.asarray(Image.open(tmp_path / "o" / n)) for n in names]
    assert all(im.shape == (24, 32, 3) for im in images)
    assert not np.array_equal(images[0], images[1])  # left turned the view
    assert not np.array_equal(images[1], images[2])  # translate moved the teapot
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == names


# ------------------------------------------------------------------------------------
# the course's grader run: transforms demo.txt input.txt, then 'i'

# Share of pixels within 2 levels (max channel |diff| <= 2) measured on llvmpipe,
# against TomFahey / SabreHawk:
#   000 98.85/98.84  001 98.77/98.79  002 99.02/99.01  003 98.83/98.83  004 99.03/99.00
#   005 98.72/98.72  006 99.03/99.02  007 98.83/98.82  008 99.07/99.07  009 99.07/99.07
#   010 98.46/98.46  011 98.83/98.82  012 97.34/97.33
# Every differing pixel is in the teapot (see the second test), which the course
# draws from teapot.obj, tessellated differently from our Newell patches. Image 012
# is scaled 2.3 x 1.62 with the teapot in front, so the teapot covers more pixels:
# its threshold is lower than 0.985 for that reason alone.
THRESHOLDS = [0.985, 0.985, 0.988, 0.985, 0.987, 0.985, 0.988, 0.985, 0.988, 0.988, 0.982, 0.985, 0.970]
STUDENTS = ["TomFahey", "SabreHawk"]


def _rgb(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)


@pytest.fixture(scope="module")
def grader_run(shared_dir, gl_available, tmp_path_factory):
    """The 13 images of replay(demo.txt, input.txt); skips without the course data
    (shared_dir: ../shared/cse167x beside the checkout) or without OpenGL."""
    assert shared_dir == SHARED
    out = tmp_path_factory.mktemp("replay")
    return replay(HW2 / "demo.txt", HW2 / "input.txt", out)


def test_replay_of_input_txt_matches_the_grader_images(grader_run):
    assert [p.name for p in grader_run] == [f"demo.txt.input.txt.{i:03d}.png" for i in range(13)]
    rows, failures = [], []
    for i, path in enumerate(grader_run):
        ours = _rgb(path)
        assert ours.shape == (500, 500, 3)
        shares = []
        for student in STUDENTS:
            ref = _rgb(HW2 / "reference_consensus" / student / path.name)
            shares.append(float((np.abs(ours - ref).max(axis=2) <= 2).mean()))
        rows.append(f"{i:03d}  " + "  ".join(f"{s:8.4%}" for s in shares) + f"   >= {THRESHOLDS[i]:.1%}")
        failures += [f"{path.name} vs {st_}: {s:.4%} < {THRESHOLDS[i]:.1%}"
                     for st_, s in zip(STUDENTS, shares) if s < THRESHOLDS[i]]
    print("\nimage  " + "  ".join(f"{s:>9}" for s in STUDENTS) + "   (share within 2 levels)")
    print("\n".join(rows))
    assert not failures, failures


def test_replay_differs_from_the_grader_images_only_in_the_teapot(grader_run):
    """Outside the teapot (where our teapot is drawn, grown by 3 pixels for the
    other tessellation's silhouette) every image matches to within 2 levels."""
    from renderer.render.offscreen import OffscreenRenderer
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(HW2 / "demo.txt")
    no_teapot = load_scene(HW2 / "demo.txt")
    for node, _ in no_teapot.traverse():
        if node.mesh is not None and node.mesh.name == "teapot":
            node.mesh = None
    controls = CourseControls.from_scene(scene)
    masks = []
    with OffscreenRenderer(500, 500, samples=1) as r:
        for action in load_keyscript(HW2 / "input.txt"):
            if action.kind == "press":
                controls.press(action.key)
                continue
            cam, obj = controls.camera(), controls.object_transform()
            teapot = np.any(r.render(scene, cam, object_transform=obj) != r.render(no_teapot, cam, object_transform=obj),
                            axis=2)
            grown = teapot.copy()
            for dy in range(-3, 4):
                for dx in range(-3, 4):
                    grown |= np.roll(np.roll(teapot, dy, 0), dx, 1)
            masks.append(grown)
    assert len(masks) == 13
    for i, (path, mask) in enumerate(zip(grader_run, masks)):
        ours = _rgb(path)
        for student in STUDENTS:
            ok = np.abs(ours - _rgb(HW2 / "reference_consensus" / student / path.name)).max(axis=2) <= 2
            outside = ok[~mask].mean()
            print(f"{path.name} vs {student}: {outside:.4%} within 2 levels outside the teapot "
                  f"({mask.mean():.1%} of the image)")
            assert outside >= 0.999, (path.name, student, outside)
