"""``renderer render --outputs``: the files it writes, the camera JSON sidecar, and
its errors, run as a user runs it (in process: see tests/test_cli.py's ``run``)."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from conftest import REPO
from test_cli import run

SCENE = REPO / "scenes" / "spheres.txt"


def test_outputs_are_written_beside_the_image_with_a_camera_sidecar(gl_available, tmp_path):
    from renderer import Camera, load_scene

    out = tmp_path / "sp.png"
    res = run("render", SCENE, "-o", out, "--size", "80x60", "--samples", "4",
              "--outputs", "color,depth,distance,normals,instance", "--normal-space", "world")
    assert res.returncode == 0, res.stderr
    assert Image.open(out).size == (80, 60)
    depth = np.load(tmp_path / "sp.depth.npy")
    distance = np.load(tmp_path / "sp.distance.npy")
    normals = np.load(tmp_path / "sp.normals.npy")
    instance = np.load(tmp_path / "sp.instance.npy")
    assert depth.dtype == distance.dtype == normals.dtype == np.float32 and instance.dtype == np.int32
    assert depth.shape == (60, 80) and normals.shape == (60, 80, 3)
    drawn = instance >= 0
    np.testing.assert_array_equal(np.isfinite(depth), drawn)
    assert (distance[drawn] >= depth[drawn] * (1 - 1e-6)).all()  # a ray is never shorter than its depth
    np.testing.assert_allclose(np.linalg.norm(normals[drawn], axis=-1), 1.0, atol=1e-5)
    # the floor faces +z in the world (the scene file's up)
    floor = instance == 0
    assert floor.sum() > 100
    np.testing.assert_allclose(normals[floor], np.broadcast_to([0, 0, 1], normals[floor].shape), atol=1e-5)

    record = json.loads((tmp_path / "sp.camera.json").read_text())
    assert (record["width"], record["height"]) == (80, 60)
    ids = [i["id"] for i in record["instances"]]
    assert ids == list(range(5))  # the floor and four spheres, in the file's order
    assert set(np.unique(instance[drawn]).tolist()) <= set(ids)
    scene_camera = load_scene(SCENE).camera
    back = Camera.load_json(tmp_path / "sp.camera.json")
    n, f = record["near"], record["far"]
    np.testing.assert_allclose(back.view, scene_camera.view, atol=1e-12)
    np.testing.assert_allclose(back.projection_matrix(80 / 60, n, f), scene_camera.projection_matrix(80 / 60, n, f),
                               atol=1e-12)
    # the pose: the scene file's eye, looking at its centre
    c2w = np.array(record["camera_to_world_opencv"])
    np.testing.assert_allclose(c2w[:3, 3], (0, -6, 3.5), atol=1e-12)
    look = np.array([0, 6, -2.9]) / np.linalg.norm([0, 6, -2.9])
    np.testing.assert_allclose(c2w[:3, 2], look, atol=1e-12)
    # depth through K: the floor's centre pixel back-projects onto the plane z = 0
    k = np.array(record["K"])
    v, u = 45, 40
    ray = c2w[:3, :3] @ np.linalg.inv(k) @ [u, v, 1]  # its z component is 1 in the camera frame
    point = c2w[:3, 3] + depth[v, u] * ray
    assert abs(point[2]) < 1e-4


def test_outputs_without_color_write_no_image(gl_available, tmp_path):
    res = run("render", SCENE, "-o", tmp_path / "d.png", "--size", "32x24", "--outputs", "depth")
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.camera.json", "d.depth.npy"]


def test_bad_outputs_are_one_line_and_write_nothing(tmp_path):
    for args, message in [
        (("--outputs", "color,colour"), "unknown output 'colour'"),
        (("--outputs", "segmentation"), "needs classes"),
        (("--outputs", "depth", "--stereo", "anaglyph"), "cannot be combined with --stereo"),
        (("--outputs", "depth", "-o", tmp_path / "missing" / "x.png"), "does not exist"),
    ]:
        res = run("render", SCENE, "--size", "16x16", *args, cwd=tmp_path)
        assert res.returncode == 2, (args, res.stderr)
        assert res.stderr.startswith("renderer: error: ") and message in res.stderr
        assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
        assert list(tmp_path.iterdir()) == []
