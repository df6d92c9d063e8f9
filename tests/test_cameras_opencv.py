"""OpenCV cameras both ways and camera records, in numpy against OpenCV's own
pinhole formula (no context needed)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from renderer import Camera, transforms as T
from renderer.errors import ArgumentError
from renderer.io.sidecar import json_text, load_json, save_json

K = np.array([[612.4, 0.0, 331.7], [0.0, 598.1, 228.3], [0.0, 0.0, 1.0]])
RVEC = np.array([0.3, -0.5, 0.2])  # Rodrigues, as cv2.solvePnP returns it
TVEC = np.array([0.2, -0.1, 4.5])


def rodrigues(rvec):
    """cv2.Rodrigues, written out: rotation by |r| radians about r."""
    angle = np.linalg.norm(rvec)
    k = rvec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def opencv_project(points, k, r, t):
    """cv2.projectPoints without distortion: K (R X + t), divided by Z."""
    cam = points @ r.T + t
    uv = cam @ k.T
    return uv[:, :2] / uv[:, 2:3]


def test_from_opencv_then_intrinsics_and_extrinsics_give_back_k_r_t():
    cam = Camera.from_opencv(K, RVEC, TVEC, 640, 480)
    np.testing.assert_allclose(cam.intrinsics(640, 480), K, rtol=0, atol=1e-9)
    r, t = cam.extrinsics()
    np.testing.assert_allclose(r, rodrigues(RVEC), atol=1e-12)
    np.testing.assert_allclose(t, TVEC, atol=1e-12)
    # the same with R as a matrix
    cam2 = Camera.from_opencv(K, rodrigues(RVEC), TVEC, 640, 480)
    np.testing.assert_allclose(cam2.view, cam.view, atol=1e-12)


def test_points_project_to_the_same_pixels_as_opencv_through_the_gl_matrices():
    w, h = 640, 480
    cam = Camera.from_opencv(K, RVEC, TVEC, w, h, near=0.5, far=50)
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.5, 1.5, (20, 3))
    uv = opencv_project(points, K, rodrigues(RVEC), TVEC)
    win = T.project(points, np.eye(4), cam.view, cam.projection_matrix(w / h), (0, 0, w, h)).window
    # OpenCV pixel (u, v) is at window (u + 1/2, h - v - 1/2)
    np.testing.assert_allclose(win[:, 0], uv[:, 0] + 0.5, atol=1e-9)
    np.testing.assert_allclose(win[:, 1], h - uv[:, 1] - 0.5, atol=1e-9)


def test_intrinsics_of_a_perspective_camera_is_the_pinhole_of_its_field_of_view():
    cam = Camera.perspective(60)
    k = cam.intrinsics(800, 600)
    f = 300 / np.tan(np.radians(30))  # half the height over tan(fovy / 2)
    np.testing.assert_allclose(k, [[f, 0, 399.5], [0, f, 299.5], [0, 0, 1]], atol=1e-9)
    # and it round-trips through from_opencv: the same projection
    again = Camera.from_opencv(k, np.eye(3), np.zeros(3), 800, 600, near=0.1, far=100)
    np.testing.assert_allclose(again.projection_matrix(800 / 600), cam.projection_matrix(800 / 600), atol=1e-12)


def test_camera_to_world_in_both_conventions():
    cam = Camera.perspective(45).look_at((1, 2, 3), (0, 0, 0), (0, 1, 0))
    gl = cam.camera_to_world("opengl")
    cv = cam.camera_to_world("opencv")
    np.testing.assert_allclose(gl[:3, 3], (1, 2, 3), atol=1e-12)  # the eye
    forward = -np.array([1, 2, 3]) / np.linalg.norm([1, 2, 3])
    np.testing.assert_allclose(-gl[:3, 2], forward, atol=1e-12)  # OpenGL looks down -z
    np.testing.assert_allclose(cv[:3, 2], forward, atol=1e-12)  # OpenCV looks down +z
    np.testing.assert_allclose(cv[:3, 1], -gl[:3, 1], atol=1e-12)  # y down


@pytest.mark.parametrize("make", [
    lambda: Camera.perspective(50, near=0.3, far=30).look_at((1, 2, 3), (0, 0.5, 0), (0, 1, 0)),
    lambda: Camera.perspective(50, near=None, far=None).look_at((1, 2, 3), (0, 0.5, 0), (0, 1, 0)),
    lambda: Camera.orthographic(2, 1.5, near=-1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)),
    lambda: Camera.from_opencv(K, RVEC, TVEC, 640, 480, near=0.2, far=20),
])
def test_camera_record_as_json_loads_back_into_the_same_camera(make, tmp_path):
    cam = make()
    path = save_json(tmp_path / "camera.json", cam.record(640, 480, near=0.3, far=30))
    back = Camera.load_json(path)
    assert back.kind == cam.kind and back.near == cam.near and back.far == cam.far
    np.testing.assert_allclose(back.view, cam.view, atol=1e-12)
    np.testing.assert_allclose(back.projection_matrix(640 / 480, 0.3, 30), cam.projection_matrix(640 / 480, 0.3, 30),
                               atol=1e-12)
    data = load_json(path)
    assert data["near"] == 0.3 and data["far"] == 30 and (data["width"], data["height"]) == (640, 480)
    np.testing.assert_allclose(np.array(data["camera_to_world_opengl"]) @ cam.view, np.eye(4), atol=1e-12)
    if cam.kind != "orthographic":
        np.testing.assert_allclose(data["K"], cam.intrinsics(640, 480), atol=1e-9)
        # a record reduced to K, the pose and near/far still gives the same projection
        bare = {k: data[k] for k in ("K", "world_to_camera_opencv", "width", "height", "near", "far")}
        pinhole = Camera.from_record(bare)
        np.testing.assert_allclose(pinhole.projection_matrix(640 / 480), cam.projection_matrix(640 / 480, 0.3, 30),
                                   atol=1e-9)
    else:
        assert data["K"] is None


def test_json_is_strict_and_numbers_lists_are_one_line():
    text = json_text({"a": np.eye(2), "b": float("inf"), "c": -0.0})
    assert json.loads(text) == {"a": [[1.0, 0.0], [0.0, 1.0]], "b": "inf", "c": 0.0}
    assert "[1.0, 0.0]" in text


@pytest.mark.parametrize("k,r,t,message", [
    ([[500, 1, 320], [0, 500, 240], [0, 0, 1]], np.eye(3), np.zeros(3), "skew"),
    ([[500, 0, 320], [0, 500, 240], [0, 0, 2]], np.eye(3), np.zeros(3), "K must be"),
    (np.eye(2), np.eye(3), np.zeros(3), "3x3"),
    (K, np.eye(3) * 2, np.zeros(3), "rotation"),
    (K, [1, 2], np.zeros(3), "R must be"),
    (K, np.eye(3), [1, 2], "t must be"),
    ([[-5, 0, 320], [0, 500, 240], [0, 0, 1]], np.eye(3), np.zeros(3), "fx"),
])
def test_bad_opencv_cameras_are_argument_errors(k, r, t, message):
    with pytest.raises(ArgumentError, match=message):
        Camera.from_opencv(k, r, t, 640, 480)


def test_orthographic_cameras_have_no_intrinsics():
    with pytest.raises(ArgumentError, match="orthographic"):
        Camera.orthographic().intrinsics(64, 64)
