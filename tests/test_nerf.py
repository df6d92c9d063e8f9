"""``transforms.json`` (NeRF, instant-ngp, nerfstudio): written from our cameras by
``renderer dataset`` and read back into the same cameras."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from renderer import ArgumentError, Camera, Scene, shapes
from renderer.loaders.nerf import intrinsics, read_transforms, transforms_dict, write_transforms
from renderer.math import transforms
from renderer.scene.camera_paths import KeyframePath, RandomViews
from test_batch import SCENES, run


def pixels(cam: Camera, points, w, h):
    """OpenCV-style pixel coordinates (centres at integers, v down) of world points."""
    proj = cam.projection_matrix(w / h, 0.5, 50.0)
    win = transforms.project(points, np.eye(4), cam.view, proj, (0, 0, w, h)).window
    return np.stack([win[:, 0] - 0.5, h - win[:, 1] - 0.5], axis=1)


def scene():
    s = Scene()
    s.add(shapes.cube(2.0))
    return s


def test_transforms_json_round_trips_to_our_cameras(tmp_path):
    w, h = 64, 48
    cams = RandomViews(12, seed=4, fovy=40).cameras(scene(), w / h)
    files = [f"images/{i:04d}.png" for i in range(len(cams))]
    write_transforms(tmp_path / "transforms.json", cams, files, w, h, bounds=scene().bounds())
    meta = json.loads((tmp_path / "transforms.json").read_text())
    assert meta["w"] == w and meta["h"] == h and meta["camera_model"] == "OPENCV"
    assert meta["cx"] == pytest.approx(w / 2) and meta["cy"] == pytest.approx(h / 2)  # centred, corner-based
    assert meta["fl_y"] == pytest.approx(h / 2 / np.tan(np.radians(20)))
    assert meta["fl_x"] == pytest.approx(meta["fl_y"])  # square pixels
    assert meta["camera_angle_x"] == pytest.approx(2 * np.arctan(w / (2 * meta["fl_x"])))
    back = read_transforms(tmp_path / "transforms.json")
    assert [f.file_path for f in back] == files
    points = np.random.default_rng(0).uniform(-1, 1, (50, 3))
    for cam, frame in zip(cams, back):
        c2w = np.array(meta["frames"][back.index(frame)]["transform_matrix"])
        assert np.allclose(c2w, np.linalg.inv(cam.view))  # camera-to-world, OpenGL axes
        assert np.allclose(c2w[:3, 3], cam.eye)
        assert np.allclose(-c2w[:3, 2], (cam.center - cam.eye) / np.linalg.norm(cam.center - cam.eye))
        assert np.allclose(frame.camera.view, cam.view)
        assert (frame.width, frame.height) == (w, h)
        assert np.allclose(pixels(frame.camera, points, w, h), pixels(cam, points, w, h), atol=1e-9)
    # instant-ngp's scale and offset put the scene's bounding sphere in the middle of its unit cube
    scale, offset = meta["scale"], np.array(meta["offset"])
    b = scene().bounds()
    assert np.allclose(b.mean(axis=0) * scale + offset, 0.5)
    assert np.linalg.norm(b[1] - b[0]) / 2 * scale == pytest.approx(0.5)


def test_an_off_centre_principal_point_and_a_zoom_round_trip(tmp_path):
    w, h = 80, 60
    cv = Camera.from_intrinsics(90.0, 85.0, 30.25, 33.5, w, h).look_at((0, 0, 6), (0, 0, 0), (0, 1, 0))
    k = intrinsics(cv, w, h)
    assert k["cx"] == pytest.approx(30.75) and k["cy"] == pytest.approx(34.0)  # +0.5: corner-based pixels
    assert k["fl_x"] == pytest.approx(90.0) and k["fl_y"] == pytest.approx(85.0)
    zoom = KeyframePath([{"eye": [0, 0, 5], "center": [0, 0, 0], "fovy": 60},
                         {"eye": [5, 0, 0], "center": [0, 0, 0], "fovy": 20}], frames=3).cameras()
    cams = [cv] + zoom
    write_transforms(tmp_path / "t.json", cams, ["a.png", "b.png", "c.png", "d.png"], w, h)
    meta = json.loads((tmp_path / "t.json").read_text())
    assert "fl_x" not in meta and all("fl_x" in f for f in meta["frames"])  # intrinsics per frame
    points = np.random.default_rng(1).uniform(-1, 1, (30, 3))
    for cam, frame in zip(cams, read_transforms(tmp_path / "t.json")):
        assert np.allclose(pixels(frame.camera, points, w, h), pixels(cam, points, w, h), atol=1e-9)
    with pytest.raises(ArgumentError, match="orthographic"):
        transforms_dict([Camera.orthographic().look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))], ["x.png"], w, h)


def test_the_original_nerf_layout_reads_too(tmp_path):
    (tmp_path / "t.json").write_text(json.dumps({"camera_angle_x": 0.69, "frames": [
        {"file_path": "./train/r_0", "transform_matrix": np.eye(4).tolist()}]}))
    Image.new("RGB", (40, 40)).save(tmp_path / "first.png")
    with pytest.raises(Exception):
        read_transforms(tmp_path / "t.json")  # no w/h and no image to take them from
    meta = json.loads((tmp_path / "t.json").read_text())
    meta.update(w=40, h=40)
    (tmp_path / "t.json").write_text(json.dumps(meta))
    frame = read_transforms(tmp_path / "t.json")[0]
    assert intrinsics(frame.camera, 40, 40)["fl_x"] == pytest.approx(20 / np.tan(0.345))


def test_dataset_writes_images_depth_and_transforms_that_render_back(gl_available, tmp_path, make_renderer):
    from renderer.loaders.scene_file import load_scene

    out = tmp_path / "ds"
    res = run("dataset", SCENES / "spheres.txt", "--views", "6", "--out", out, "--size", "64x48", "--samples", "1",
              "--hemisphere", "--seed", "3", "--depth", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert "renderer dataset: 6 done" in res.stdout
    meta = json.loads((out / "transforms.json").read_text())
    assert len(meta["frames"]) == 6 and meta["depth_unit_scale_factor"] == pytest.approx(0.001)
    for i, f in enumerate(meta["frames"]):
        assert f["file_path"] == f"images/{i:04d}.png" and f["depth_file_path"] == f"depth/{i:04d}.png"
        assert (out / f["file_path"]).is_file() and (out / f["depth_file_path"]).is_file()
    frames = read_transforms(out / "transforms.json")
    spheres = load_scene(SCENES / "spheres.txt")
    r = make_renderer(64, 48, samples=1)
    want = RandomViews(6, seed=3, hemisphere=True).cameras(spheres, 64 / 48)
    for frame, cam in zip(frames, want):
        assert np.allclose(frame.camera.view, cam.view)
        assert cam.eye[2] >= spheres.bounds().mean(axis=0)[2]  # the upper hemisphere (z up)
        # rendered through the decoded camera: the image written, up to rounding at edges
        again = r.render(spheres, frame.camera, method="auto")[:, :, :3].astype(int)  # as the dataset's default
        written = np.asarray(Image.open(out / frame.file_path)).astype(int)
        assert np.mean(np.abs(again - written) > 2) < 0.01
    res = run("dataset", SCENES / "spheres.txt", "--views", "6", "--out", out, "--size", "64x48", "--samples", "1",
              "--hemisphere", "--seed", "3", "--depth", "--quiet")
    assert res.returncode == 0 and "0 done, 6 skipped" in res.stdout  # resumable too


def test_dataset_writes_the_geometry_outputs_asked_for(gl_available, tmp_path):
    out = tmp_path / "ds"
    res = run("dataset", SCENES / "teapot_room.txt", "--views", "2", "--out", out, "--size", "32x24", "--samples",
              "1", "--outputs", "color,normals,instance", "--workers", "1", "--quiet")
    assert res.returncode == 0, res.stderr
    for i in range(2):
        assert (out / "images" / f"{i:04d}.png").is_file()
        assert np.load(out / "normals" / f"{i:04d}.npy").shape == (24, 32, 3)
        assert np.load(out / "instance" / f"{i:04d}.npy").dtype == np.int32
    assert len(json.loads((out / "transforms.json").read_text())["frames"]) == 2
    res = run("dataset", SCENES / "teapot_room.txt", "--views", "2", "--out", out, "--outputs", "color,motion")
    assert res.returncode == 2 and "unknown output 'motion'" in res.stderr


def test_dataset_and_turntable_render_each_view_once_with_its_depth(gl_available, tmp_path, monkeypatch):
    """A dataset view's colour and depth come from one render(outputs=...) call (the
    batch's render_outputs), not a colour render and a render_depth; a turntable
    frame is one render too."""
    from renderer.cli import main
    from renderer.render.offscreen import OffscreenRenderer

    calls = []
    real_render = OffscreenRenderer.render

    def render(self, *args, **kwargs):
        calls.append(kwargs.get("outputs"))
        return real_render(self, *args, **kwargs)

    def render_depth(self, *args, **kwargs):
        raise AssertionError("depth drawn by a pass of its own")

    monkeypatch.setattr(OffscreenRenderer, "render", render)
    monkeypatch.setattr(OffscreenRenderer, "render_depth", render_depth)
    assert main(["dataset", str(SCENES / "teapot_room.txt"), "--views", "3", "--out", str(tmp_path / "ds"),
                 "--size", "32x24", "--samples", "1", "--depth", "--workers", "1", "--quiet"]) == 0
    assert calls == [["color", "depth"]] * 3
    assert len(list((tmp_path / "ds" / "depth").glob("*.png"))) == 3
    calls.clear()
    assert main(["turntable", str(SCENES / "teapot_room.txt"), "--frames", "3", "--out-dir", str(tmp_path / "tt"),
                 "--size", "32x24", "--samples", "1", "--workers", "1", "--quiet"]) == 0
    assert calls == [None] * 3
