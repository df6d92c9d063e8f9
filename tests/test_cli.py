"""The command line, as a user runs it: in this process through ``renderer.cli.main``
(tests/cli_inproc.py, which restores what a command changes), and ``python -m
renderer`` itself as a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from cli_inproc import run_cli
from conftest import REPO

SCENES = REPO / "scenes"


def run(*args, cwd=None):
    """``renderer ARGS`` in this process, from ``cwd`` (default: the checkout)."""
    return run_cli(*args, cwd=cwd or REPO)


def run_process(*args, cwd=None):
    """``python -m renderer ARGS``, a process of its own."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or REPO, env=env)


def test_render_bundled_scene(gl_available, tmp_path):
    out = tmp_path / "room.png"
    res = run("render", SCENES / "teapot_room.txt", "-o", out)
    assert res.returncode == 0, res.stderr
    img = np.asarray(Image.open(out))
    assert img.shape == (480, 640, 3)  # the scene's `size`
    # the background colour of the scene file fills the top-left corner
    assert tuple(img[0, 0]) == tuple(round(255 * c) for c in (0.08, 0.09, 0.12))
    assert img.std() > 20  # something was drawn


def test_size_samples_and_depth_flags(gl_available, tmp_path):
    out, depth = tmp_path / "s.png", tmp_path / "d.png"
    res = run("render", SCENES / "spheres.txt", "-o", out, "--size", "160x120", "--samples", "1", "--depth", depth)
    assert res.returncode == 0, res.stderr
    assert Image.open(out).size == (160, 120)
    d = np.asarray(Image.open(depth))
    assert d.dtype == np.uint16 and d.shape == (120, 160)
    assert d[0, 0] == 0  # background (the sky) has no depth
    # the floor's centre pixel: the camera is about 6.9 units from the look-at point
    assert 4000 < d[60, 80] < 9000


def test_output_name_from_scene_output_line_and_from_scene_name(gl_available, tmp_path):
    res = run("render", SCENES / "spheres.txt", "--size", "32x24", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "spheres.png").is_file()  # the `output` line
    res = run("render", SCENES / "teapot_room.txt", "--size", "32x24", cwd=tmp_path)
    assert (tmp_path / "teapot_room.png").is_file(), res.stderr  # SCENE's name with .png


def test_bad_scene_is_one_line_exit_2_and_no_file(tmp_path):
    scene = tmp_path / "bad.txt"
    scene.write_text("size 10 10\ncamera 0 0 5 0 0 0 0 1 0 45\nrotate 1 0 0\n")
    out = tmp_path / "bad.png"
    res = run("render", scene, "-o", out)
    assert res.returncode == 2
    assert not out.exists()
    err = res.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert "bad.txt:3:" in err and "rotate expects 4 numbers" in err


def test_missing_scene_file(tmp_path):
    res = run("render", tmp_path / "nope.txt")
    assert res.returncode == 2 and "nope.txt" in res.stderr and "Traceback" not in res.stderr


def test_unknown_command_is_an_error_unless_lenient(gl_available, tmp_path):
    scene = tmp_path / "odd.txt"
    scene.write_text("size 8 8\ncamera 0 0 5 0 0 0 0 1 0 45\nfrobnicate 1 2\nsphere 0 0 0 1\n")
    res = run("render", scene, "-o", tmp_path / "odd.png")
    assert res.returncode == 2 and "odd.txt:3" in res.stderr and "frobnicate" in res.stderr
    res = run("render", scene, "-o", tmp_path / "odd.png", "--lenient")
    assert res.returncode == 0 and (tmp_path / "odd.png").is_file()
    assert "frobnicate" in res.stderr  # still warned about


def test_impossible_size_is_refused(gl_available, tmp_path):
    res = run("render", SCENES / "spheres.txt", "-o", tmp_path / "x.png", "--size", "100000x10")
    assert res.returncode == 2 and "GL_MAX" in res.stderr and not (tmp_path / "x.png").exists()
    res = run("render", SCENES / "spheres.txt", "--size", "0x10")
    assert res.returncode == 2 and "size" in res.stderr


def test_python_dash_m_and_help():
    res = run_process("--help")  # python -m renderer: its process
    assert res.returncode == 0 and "render" in res.stdout and "info" in res.stdout
    res = run("render", "--help")  # a subcommand's help: what the command prints, in process
    assert res.returncode == 0 and "--samples" in res.stdout and "--depth" in res.stdout


def test_post_edges_and_normals_flags_render_what_python_does(make_renderer, tmp_path):
    from renderer.loaders.scene_file import load_scene
    from renderer.render.post import Blur, ToneMap

    out = tmp_path / "post.png"
    res = run("render", SCENES / "spheres.txt", "-o", out, "--size", "96x72", "--samples", "1",
              "--post", "blur:2,tonemap:1.5:aces", "--edges", "--normal-lines", "vertex")
    assert res.returncode == 0, res.stderr
    expected = make_renderer(96, 72).render(load_scene(SCENES / "spheres.txt"), edges=True, normal_lines="vertex",
                                            post=[Blur(2), ToneMap(1.5, "aces")])
    assert np.abs(np.asarray(Image.open(out)).astype(int) - expected[..., :3].astype(int)).max() <= 1


@pytest.mark.parametrize("spec, words", [
    ("sharpen", "unknown effect 'sharpen'"),
    ("blur:x", "radius must be a number"),
    ("blur:0", "radius must be a whole number of pixels, 1 to 32"),
    ("fxaa,,blur", "an empty effect"),
    ("missing.frag", "file not found: missing.frag"),
])
def test_bad_post_specs_are_one_line_and_write_nothing(tmp_path, spec, words):
    out = tmp_path / "x.png"
    res = run("render", SCENES / "spheres.txt", "-o", out, "--post", spec)
    assert res.returncode == 2 and not out.exists()
    assert res.stderr.startswith("renderer: error: post") and words in res.stderr and res.stderr.count("\n") == 1
