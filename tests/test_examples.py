"""The scripts of ``examples/`` (the README's gallery, and the ports of
pyrender's, PyVista's and Open3D's own examples), each run at a small size and
checked against geometry worked out here: analytic ray-sphere depth, the
projection of bounding boxes with ``transforms.project``, OpenCV's pinhole
formula with the saved camera JSON, the framing rule of ``Camera.fit``.

The peers themselves are not installed in CI (they need their own GL stacks);
``examples/`` says what each port stands in for, and ``benchmarks/`` compares
with pyrender and PyVista where their venvs exist."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from renderer import Camera, transforms as T

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(name, tmp_path, size, **kwargs):
    return example(name).main(tmp_path, size, **kwargs)


def projected_box(corners, camera, w, h, near=0.1, far=100.0):
    """The pixel columns and rows (inclusive) that the projection of world-space
    ``corners`` (N, 3) covers, rows counted from the top."""
    win = T.project(np.asarray(corners, float), np.eye(4), camera.view, camera.projection_matrix(w / h, near, far),
                    (0, 0, w, h)).window
    x0, x1 = np.floor(win[:, 0].min()), np.floor(win[:, 0].max())
    y0, y1 = np.floor(win[:, 1].min()), np.floor(win[:, 1].max())
    return x0, x1, h - 1 - y1, h - 1 - y0


def world_corners(drawable) -> np.ndarray:
    return (drawable.mesh.corners() @ drawable.world.T)[:, :3]


def check_ids_inside_boxes(scene, result, camera, pad=1.0, expect_visible=()):
    """Every object's id pixels lie inside the projection of its world bounding
    box (``pad`` pixels of slack: point sizes, line widths, edge pixels)."""
    h, w = result.instance.shape
    boxes = {}
    for d in scene.collect()[0]:
        node_id = next(i for i, n in result.instances.items() if n is d.node or n in d.path)
        box = projected_box(world_corners(d), camera, w, h, result.near, result.far)
        boxes.setdefault(node_id, []).append(box)
    rows, cols = np.indices((h, w))
    for node_id, parts in boxes.items():
        mask = result.instance == node_id
        inside = np.zeros_like(mask)
        for x0, x1, y0, y1 in parts:
            inside |= (cols >= x0 - pad) & (cols <= x1 + pad) & (rows >= y0 - pad) & (rows <= y1 + pad)
        assert not (mask & ~inside).any(), f"id {node_id} drawn outside its projected bounds"
    for node in expect_visible:
        node_id = next(i for i, n in result.instances.items() if n is node)
        assert (result.instance == node_id).sum() > 0, f"{node.name} is not seen"


def pixel_rays(camera: Camera, w: int, h: int):
    """OpenCV's back-projection of every pixel centre: the eye and (H, W, 3)
    directions with z = 1 in the camera's frame, in world space (so the ray
    parameter is the depth along the optical axis)."""
    K = camera.intrinsics(w, h)
    pose = camera.camera_to_world("opencv")
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    d = np.stack([u, v, np.ones_like(u)], -1).astype(np.float64) @ np.linalg.inv(K).T
    return pose[:3, 3], d @ pose[:3, :3].T


def sphere_depth(eye, dirs, centre, radius):
    """Depth (ray parameter for z = 1 rays) of the first hit of each ray with a
    sphere, inf for a miss; and each ray's closest distance to the centre."""
    oc = eye - np.asarray(centre, float)
    a = np.einsum("...i,...i", dirs, dirs)
    b = 2 * np.einsum("...i,i", dirs, oc)
    c = oc @ oc - radius ** 2
    disc = b * b - 4 * a * c
    t = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a), np.inf)
    closest = np.sqrt(np.maximum(c + radius ** 2 - (b * b) / (4 * a), 0))
    return t, closest


def test_pyrender_quickstart_depth_is_the_exact_sphere(tmp_path):
    w = h = 128
    out = run("pyrender_quickstart", tmp_path, (w, h))
    result, radius = out["result"], out["radius"]
    camera = result.camera
    np.testing.assert_allclose(camera.camera_to_world("opengl"), out["pose"], atol=1e-12)  # the pose, as given
    eye, dirs = pixel_rays(camera, w, h)
    expected, closest = sphere_depth(eye, dirs, (0, 0, 0), radius)
    footprint = np.linalg.norm(eye) * math.tan(math.radians(30)) / (h / 2)  # a pixel's size at the sphere, about
    inner, outer = closest < radius - footprint, closest > radius + footprint
    assert inner.sum() > 200
    assert np.isfinite(result.depth[inner]).all() and np.isinf(result.depth[outer]).all()
    # The icosphere's faces lie inside the sphere, the farthest (its sagitta) r minus the
    # nearest face plane's distance from the centre (about 5.5e-5); a ray meeting the surface
    # at up to 45 degrees (closest < r / sqrt 2) finds a face at most sagitta / cos 45 later.
    mesh = next(d.mesh for d in out["scene"].collect()[0])
    tri = mesh.positions[mesh.triangles()].astype(np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    sagitta = radius - np.min(np.abs(np.einsum("ij,ij->i", n, tri[:, 0])) / np.linalg.norm(n, axis=1))
    steep = closest < radius / math.sqrt(2)
    error = result.depth[steep] - expected[steep]
    assert error.min() > -1e-6 and error.max() < sagitta * math.sqrt(2) + 1e-6, (error.max(), sagitta)
    assert (out["depth"][outer] == 0).all()  # pyrender's convention for the background


def test_pyrender_example_objects_are_where_their_bounds_project(tmp_path):
    w, h = 128, 96
    out = run("pyrender_example", tmp_path, (w, h))
    result = out["result"]
    check_ids_inside_boxes(out["scene"], result, out["camera"], pad=2.0, expect_visible=out["nodes"])
    assert (tmp_path / "pyrender_example.png").is_file()


def test_pyvista_sphere_is_framed_and_orange(tmp_path):
    w, h = 96, 72
    out = run("pyvista_sphere", tmp_path, (w, h))
    result, r = out["result"], out["radius"]
    # Camera.fit: the bounds' circumscribed sphere (r sqrt 3) fills the 45-degree vertical field
    d = r * math.sqrt(3) / math.sin(math.radians(22.5))
    pixels = (h / 2) * math.tan(math.asin(r / d)) / math.tan(math.radians(22.5))
    drawn = result.instance >= 0
    assert drawn.sum() == pytest.approx(math.pi * pixels ** 2, rel=0.08)
    centre = result.color[h // 2, w // 2, :3].astype(float)
    assert centre[2] == 0 and centre[1] / centre[0] == pytest.approx(out["color"][1], abs=0.02)  # orange's hue
    assert (tmp_path / "sphere.png").is_file()


def test_open3d_render_to_image_views(tmp_path):
    w, h = 128, 96
    out = run("open3d_render_to_image", tmp_path, (w, h))
    for camera, result in out["results"]:
        check_ids_inside_boxes(out["scene"], result, camera, pad=2.0, expect_visible=list(out["nodes"].values()))
    assert (tmp_path / "open3d_test.png").is_file() and (tmp_path / "open3d_test2.png").is_file()


def test_opencv_camera_points_land_where_opencv_projects_them(tmp_path):
    w, h = 160, 120
    out = run("opencv_camera", tmp_path, (w, h))
    result, K, t = out["result"], out["K"], out["t"]
    angle = np.linalg.norm(out["rvec"])
    k = out["rvec"] / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx  # Rodrigues, by hand
    ball = np.array([-0.6, 0.0, 0.0])
    x = K @ (R @ ball + t)
    u, v = int(round(x[0] / x[2])), int(round(x[1] / x[2]))
    assert result.instance[v, u] == 2  # the ball's centre projects onto the ball
    # the depth at that pixel: OpenCV's ray through (u, v) meets the sphere of radius 0.5
    ray = np.linalg.inv(K) @ [u, v, 1.0]
    o = -(R @ ball + t)  # the eye relative to the ball, in the camera frame
    b, c = 2 * ray @ o, o @ o - 0.25
    depth = (-b - math.sqrt(b * b - 4 * (ray @ ray) * c)) / (2 * (ray @ ray))
    # the 48 x 24 UV sphere's faces lie inside the sphere, at most r (1 - cos 5.3 deg) = 2.2e-3 from it
    assert depth - 1e-6 <= result.depth[v, u] <= depth + 2.2e-3
    record = json.loads((tmp_path / "opencv_frame.camera.json").read_text())
    np.testing.assert_allclose(record["K"], K, atol=1e-9)
    np.testing.assert_allclose(np.load(tmp_path / "opencv_frame.instance.npy"), result.instance)


def test_gltf_asset_labels_every_part_of_each_model(tmp_path):
    w, h = 160, 120
    out = run("gltf_asset", tmp_path, (w, h))
    result = out["result"]
    assert set(np.unique(result.instance)) == {-1, 10, 11, 12}
    assert [m.name for m in out["mugs"]] == ["mug0", "mug1", "mug2"]
    check_ids_inside_boxes(out["scene"], result, out["camera"], pad=1.0, expect_visible=out["mugs"])


def test_point_cloud_points_are_drawn_where_they_project(tmp_path):
    w, h = 96, 72
    out = run("point_cloud", tmp_path, (w, h), points=300)
    result = out["result"]
    camera = result.camera
    win = T.project(out["xyz"], np.eye(4), camera.view, camera.projection_matrix(w / h, result.near, result.far),
                    (0, 0, w, h)).window
    cols, rows = np.floor(win[:, 0]).astype(int), h - 1 - np.floor(win[:, 1]).astype(int)
    assert (result.instance[rows, cols] == 1).all()  # every point's own pixel is drawn
    # and nothing is drawn more than a point's radius (1.5 px) from a point
    drawn = np.argwhere(result.instance == 1)
    centres = np.column_stack([h - win[:, 1], win[:, 0]])
    nearest = np.min(np.linalg.norm(drawn[:, None, :] + 0.5 - centres[None], axis=-1), axis=1)
    assert nearest.max() <= 1.5 * math.sqrt(2) + 1e-9


def test_turntable_gif_orbits_the_centre(tmp_path):
    from PIL import Image

    out = run("turntable", tmp_path, (48, 36), frames=6)
    with Image.open(out["path"]) as gif:
        assert gif.n_frames == 6 and gif.size == (48, 36)
    lo, hi = out["scene"].bounds()
    centre = np.append((lo + hi) / 2, 1.0)
    for camera in out["cameras"]:
        eye = camera.view @ centre
        assert abs(eye[0]) < 1e-9 and abs(eye[1]) < 1e-9 and eye[2] < 0  # on the optical axis, in front
    assert not np.array_equal(out["images"][0], out["images"][3])


def test_dataset_depth_and_camera_json_put_the_floor_at_y_0(tmp_path):
    w, h = 64, 48
    out = run("dataset", tmp_path, (w, h), views=2)
    for i in range(2):
        stem = out["folder"] / f"{i:04d}"
        record = json.loads(stem.with_suffix(".camera.json").read_text())
        depth, ids = np.load(f"{stem}.depth.npy"), np.load(f"{stem}.instance.npy")
        K, pose = np.array(record["K"]), np.array(record["camera_to_world_opencv"])
        v, u = np.nonzero(ids == 0)  # the floor's pixels
        assert len(u) > 50
        rays = np.column_stack([u, v, np.ones_like(u)]).astype(float) @ np.linalg.inv(K).T
        world = (rays * depth[v, u][:, None]) @ pose[:3, :3].T + pose[:3, 3]
        np.testing.assert_allclose(world[:, 1], 0.0, atol=2e-3)  # back on the floor plane


def test_custom_shader_quantizes_the_shading(tmp_path):
    def eroded(mask, steps=2):  # pixels whose 8 neighbours, `steps` deep, are all in the mask
        for _ in range(steps):
            m = np.pad(mask, 1)
            mask = np.all([m[1 + dy:m.shape[0] - 1 + dy, 1 + dx:m.shape[1] - 1 + dx]
                           for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)
        return mask

    out = run("custom_shader", tmp_path, (96, 72))
    counts = []
    for result in out["results"]:
        inner = eroded(result.instance == 1)
        counts.append(len(np.unique(result.color[inner][:, :3], axis=0)))
    plain, four, two = counts
    assert two < four < plain / 4, counts  # (measured: 660 colours plain, 100 in four bands, 87 in two)


def test_shadows_darken_the_floor_below_the_sphere_only(tmp_path):
    w, h = 160, 120
    out = run("shadows", tmp_path, (w, h))
    camera = out["camera"]

    def pixel(p):
        x, y = T.project(np.asarray(p, float), np.eye(4), camera.view, camera.projection_matrix(w / h),
                         (0, 0, w, h)).window[:2]
        return h - 1 - int(y), int(x)

    below = pixel((-0.6, 0.0, 0.0))  # straight below the sphere: inside its disc of shadow (radius 0.5)
    away = pixel((-2.0, 0.0, 1.8))   # far from both objects' shadows
    assert out["with"][below][:3].sum() < out["without"][below][:3].sum() - 60
    np.testing.assert_allclose(out["with"][away][:3], out["without"][away][:3], atol=2)


def test_notebook_shows_every_output(tmp_path):
    from PIL import Image

    w, h = 64, 48
    out = run("notebook", tmp_path, (w, h))
    with Image.open(tmp_path / "notebook.png") as im:
        assert im.size == (4 * w + 3 * 4, h)
    assert out["picture"].image.shape == (h, 2 * w + 4, 3)
    ids = out["result"].instance
    assert set(np.unique(ids)) == {-1, 1, 2}
