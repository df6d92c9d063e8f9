"""Camera paths (pure numpy): orbits fitted to the scene, keyframed look-at paths,
seeded random views, and cameras as plain data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REPO
from renderer import ArgumentError, Camera, Scene, shapes
from renderer.math import transforms
from renderer.scene.camera_paths import (KeyframePath, Orbit, RandomViews, camera_from_dict, camera_to_dict,
                                         direction, framing, path_from_dict)


def cube_scene(size=2.0, at=(0.0, 0.0, 0.0)) -> Scene:
    s = Scene()
    s.add(shapes.cube(size), matrix=transforms.translate(*at))
    return s


def forward(cam: Camera) -> np.ndarray:
    """The camera's line of sight in world space."""
    return -np.linalg.inv(cam.view)[:3, 2]


def test_orbit_circles_the_centre_at_one_radius_and_elevation_looking_at_it():
    scene = cube_scene(2.0, at=(1.0, 2.0, 3.0))
    orbit = Orbit(12, elevation=30.0, radius=5.0)
    cams = orbit.cameras(scene)
    centre = np.array([1.0, 2.0, 3.0])
    assert len(cams) == 12
    for cam in cams:
        d = cam.eye - centre
        assert np.linalg.norm(d) == pytest.approx(5.0)
        assert math.degrees(math.asin(d[1] / 5.0)) == pytest.approx(30.0)  # y up: no scene camera
        assert np.allclose(forward(cam), -d / 5.0)
        # the centre projects to the middle of the image
        p = transforms.project(centre, np.eye(4), cam.view, cam.projection_matrix(1.0, 0.1, 100.0),
                               (0, 0, 100, 100)).window
        assert np.allclose(p[..., :2], 50.0)
    # equal steps of 30 degrees about the up axis, and frame 12 would be frame 0 again
    for a, b in zip(cams, cams[1:] + cams[:1]):
        u, v = a.eye - centre, b.eye - centre
        cos = np.dot(u[[0, 2]], v[[0, 2]]) / (np.linalg.norm(u[[0, 2]]) * np.linalg.norm(v[[0, 2]]))
        assert math.degrees(math.acos(np.clip(cos, -1, 1))) == pytest.approx(30.0)


def test_orbit_turns_toward_plus_x_from_azimuth_zero():
    cams = Orbit(4, elevation=0.0, radius=3.0).cameras(cube_scene())
    assert np.allclose(cams[0].eye, (0, 0, 3))  # y up: azimuth 0 is +z
    assert np.allclose(cams[1].eye, (3, 0, 0))  # 90 degrees: +x
    assert np.allclose(cams[2].eye, (0, 0, -3))


def test_orbit_radius_fits_the_bounding_sphere_in_the_view():
    scene = cube_scene(2.0)
    radius_of_bounds = math.sqrt(3.0)
    for aspect in (None, 2.0, 0.5):
        cam = Orbit(1, fovy=40.0, margin=1.0).cameras(scene, aspect)[0]
        dist = np.linalg.norm(cam.eye)
        half = math.radians(20.0)
        if aspect is not None and aspect < 1:
            half = math.atan(math.tan(half) * aspect)  # the narrower, horizontal field of view
        assert math.asin(radius_of_bounds / dist) == pytest.approx(half)


def test_orbit_takes_up_fovy_and_start_from_the_scene_camera(tmp_path):
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(REPO / "scenes" / "teapot_room.txt")  # camera 0 -4.2 2.4 ... up 0 0 1, fovy 35
    f = framing(scene)
    assert np.allclose(f.up, (0, 0, 1)) and f.fovy == 35.0
    cams = Orbit(8).cameras(scene, 4 / 3)
    centre = scene.bounds().mean(axis=0)
    for cam in cams:
        assert np.allclose(cam.up, (0, 0, 1)) and cam.fovy == 35.0
        d = cam.eye - centre
        assert d[2] > 0  # above: the fitted elevation is between 15 and 35 degrees
        assert 15.0 <= math.degrees(math.asin(d[2] / np.linalg.norm(d))) <= 35.0
    d0 = cams[0].eye - centre  # frame 0 sits on the scene camera's side (-y)
    assert d0[0] == pytest.approx(0.0, abs=1e-9) and d0[1] < 0


def test_fitted_elevation_is_higher_for_flat_scenes():
    flat, tall = Scene(), Scene()
    flat.add(shapes.cube(1.0), matrix=transforms.scale(10, 0.1, 10))
    tall.add(shapes.cube(1.0), matrix=transforms.scale(0.2, 10, 0.2))
    e_flat = Orbit(1).resolved(flat)["elevation"]
    e_cube = Orbit(1).resolved(cube_scene())["elevation"]
    e_tall = Orbit(1).resolved(tall)["elevation"]
    assert 15 < e_tall < e_cube < e_flat < 35
    assert e_cube == pytest.approx(25.0)


def test_keyframes_pass_through_every_key_with_a_continuous_velocity():
    keys = [{"eye": [0, 0, 5], "center": [0, 0, 0]}, {"eye": [5, 1, 0], "center": [0, 0.5, 0]},
            {"eye": [0, 2, -5], "center": [0, 0, 0]}, {"eye": [-4, 0, 0], "center": [0, 0, 0], "fovy": 30}]
    frames = 31  # keys at frames 0, 10, 20, 30
    cams = KeyframePath(keys, frames=frames, fovy=50).cameras()
    for k, i in enumerate((0, 10, 20, 30)):
        assert np.allclose(cams[i].eye, keys[k]["eye"])
        assert np.allclose(cams[i].center, keys[k]["center"])
    assert cams[0].fovy == pytest.approx(50) and cams[30].fovy == pytest.approx(30)
    # Catmull-Rom is C1: the velocity just before a key equals the velocity just after it
    path = KeyframePath(keys, frames=frames)
    eyes = np.array([k["eye"] for k in keys], dtype=float)
    eps = 1e-5
    for t in (1.0, 2.0):
        before = (path.sample(eyes, t) - path.sample(eyes, t - eps)) / eps
        after = (path.sample(eyes, t + eps) - path.sample(eyes, t)) / eps
        assert np.allclose(before, after, atol=1e-3)
    # linear has corners there
    lin = KeyframePath(keys, frames=frames, interpolation="linear")
    before = (lin.sample(eyes, 1.0) - lin.sample(eyes, 1.0 - eps)) / eps
    after = (lin.sample(eyes, 1.0 + eps) - lin.sample(eyes, 1.0)) / eps
    assert not np.allclose(before, after, atol=1e-1)


def test_a_closed_keyframe_path_loops_smoothly():
    keys = [{"eye": [4 * math.cos(a), 0, 4 * math.sin(a)], "center": [0, 0, 0]} for a in np.linspace(0, 2 * math.pi, 4,
                                                                                                    endpoint=False)]
    path = KeyframePath(keys, frames=40, closed=True)
    cams = path.cameras()
    assert np.allclose(cams[0].eye, keys[0]["eye"]) and np.allclose(cams[10].eye, keys[1]["eye"])
    eyes = np.array([k["eye"] for k in keys], dtype=float)
    eps = 1e-5
    before = (path.sample(eyes, 4.0) - path.sample(eyes, 4.0 - eps)) / eps
    after = (path.sample(eyes, eps) - path.sample(eyes, 0.0)) / eps
    assert np.allclose(before, after, atol=1e-3)  # through the seam


def test_random_views_are_seeded_reproducible_and_cover_the_sphere():
    scene = cube_scene()
    a = RandomViews(500, seed=7).cameras(scene)
    b = RandomViews(500, seed=7).cameras(scene)
    c = RandomViews(500, seed=8).cameras(scene)
    assert all(np.array_equal(x.view, y.view) for x, y in zip(a, b))
    assert not np.allclose(a[0].eye, c[0].eye)
    # view i does not depend on how many views there are
    few = RandomViews(10, seed=7).cameras(scene)
    assert all(np.array_equal(x.view, y.view) for x, y in zip(few, a))
    dirs = np.array([cam.eye / np.linalg.norm(cam.eye) for cam in a])
    radii = [np.linalg.norm(cam.eye) for cam in a]
    assert np.allclose(radii, radii[0])
    # uniform on the sphere: each coordinate has mean 0 and variance 1/3
    assert np.all(np.abs(dirs.mean(axis=0)) < 0.1)
    assert np.allclose(dirs.var(axis=0), 1 / 3, atol=0.05)
    for cam in a:
        assert np.allclose(forward(cam), -cam.eye / np.linalg.norm(cam.eye))


def test_hemisphere_views_stay_above_the_plane_across_up():
    cams = RandomViews(300, seed=1, hemisphere=True, up=(0, 0, 1)).cameras(cube_scene())
    z = np.array([cam.eye[2] / np.linalg.norm(cam.eye) for cam in cams])
    assert z.min() >= 0 and z.mean() == pytest.approx(0.5, abs=0.06)  # uniform in area: z uniform in [0, 1]
    band = RandomViews(100, seed=1, min_elevation=20, max_elevation=40).angles()[:, 1]
    assert band.min() >= 20 and band.max() <= 40


def test_a_view_straight_down_the_up_axis_is_still_a_camera():
    cam = RandomViews(1, min_elevation=89.99999, max_elevation=90, radius=3).cameras(cube_scene())[0]
    assert np.all(np.isfinite(cam.view)) and np.allclose(forward(cam), (0, -1, 0), atol=1e-3)


def test_paths_round_trip_through_plain_data():
    for path in (Orbit(7, elevation=10, radius=3, turns=2, up=(0, 0, 1)),
                 KeyframePath([{"eye": [0, 0, 3], "center": [0, 0, 0]}, {"eye": [3, 0, 0], "center": [0, 0, 0]}],
                              frames=5, closed=True),
                 RandomViews(9, seed=3, hemisphere=True)):
        again = path_from_dict(path.to_dict())
        assert type(again) is type(path) and len(again) == len(path)
        for x, y in zip(path.cameras(cube_scene()), again.cameras(cube_scene())):
            assert np.array_equal(x.view, y.view)


@pytest.mark.parametrize("spec, message", [
    ({"kind": "spiral"}, "path kind must be one of orbit, keyframes, random"),
    ({"kind": "orbit", "frames": 0}, "frames must be a whole number >= 1"),
    ({"kind": "orbit", "elevation": 90}, "elevation must be a number of degrees in (-90, 90)"),
    ({"kind": "orbit", "radious": 3}, "unknown field 'radious'"),
    ({"kind": "keyframes", "keys": []}, "at least one keyframe"),
    ({"kind": "keyframes", "keys": [{"eye": [0, 0, 1]}]}, "keys[0] needs an eye and a center"),
    ({"kind": "random", "views": 3, "seed": -1}, "seed must be a whole number >= 0"),
    ({"kind": "random", "min_elevation": 50, "max_elevation": 10}, "min_elevation must be below max_elevation"),
    ("orbit", "a camera path must be an object"),
])
def test_bad_paths_are_argument_errors_naming_the_field(spec, message):
    with pytest.raises(ArgumentError) as err:
        path_from_dict(spec)
    assert message in str(err.value)


def test_cameras_as_plain_data():
    cam = camera_from_dict({"eye": [0, 1, 5], "center": [0, 0, 0], "up": [0, 1, 0], "fovy": 30})
    ref = Camera.perspective(30, near=None, far=None).look_at((0, 1, 5), (0, 0, 0), (0, 1, 0))
    assert np.array_equal(cam.view, ref.view) and cam.near is None and cam.far is None
    again = camera_from_dict(camera_to_dict(cam))
    assert np.array_equal(again.view, cam.view) and again.fovy == 30
    by_view = camera_from_dict({"view": cam.view.tolist(), "fovy": 30})
    assert np.allclose(by_view.view, cam.view)
    cv = camera_from_dict({"fx": 100, "fy": 100, "cx": 31.5, "cy": 23.5, "eye": [0, 0, 5], "center": [0, 0, 0]},
                          64, 48)
    ref = Camera.from_intrinsics(100, 100, 31.5, 23.5, 64, 48)
    assert np.allclose(cv.projection_matrix(64 / 48, 0.1, 50), ref.projection_matrix(64 / 48, 0.1, 50))
    for spec, message in (({"eye": [0, 0, 1]}, "eye and center go together"),
                          ({"fovy": 30}, "place it with eye and center"),
                          ({"eye": [0, 0, 1], "center": [0, 0, 0], "zoom": 2}, "unknown field 'zoom'"),
                          ({"fx": 1, "eye": [0, 0, 1], "center": [0, 0, 0]}, "all of fx, fy, cx and cy")):
        with pytest.raises(ArgumentError) as err:
            camera_from_dict(spec, 64, 48)
        assert message in str(err.value)


def test_direction_is_a_unit_vector_at_the_asked_angles():
    d = direction(90.0, 0.0, (0, 1, 0))
    assert np.allclose(d, (1, 0, 0))
    d = direction(0.0, 90.0, (0, 0, 1))
    assert np.allclose(d, (0, 0, 1))


@pytest.mark.parametrize("path", [Orbit(frames=12), RandomViews(views=12, seed=4), RandomViews(views=9, hemisphere=True),
                                  KeyframePath.from_dict({"kind": "keyframes", "frames": 12, "keys": [
                                      {"eye": [4, 1, 0], "center": [0, 0, 0]}, {"eye": [0, 2, 4], "center": [0, 0, 0]},
                                      {"eye": [-4, 1, 0], "center": [0, 0, 0]}]})])
def test_every_frames_camera_at_once_is_each_frames_camera(path):
    """A batch worker makes a job's cameras together (render/batch.py's
    _WorkerState.camera): they must be the ones made one frame at a time."""
    scene = Scene()
    scene.add(shapes.cube(1.0), matrix=transforms.translate(0.3, 0.1, -0.2))
    together = path.cameras(scene, 4 / 3)
    assert len(together) == len(path)
    for i in (0, 1, len(path) // 2, len(path) - 1):
        alone = path.camera(i, scene, 4 / 3)
        np.testing.assert_array_equal(together[i].view, alone.view)
        assert together[i].fovy == alone.fovy and (together[i].near, together[i].far) == (alone.near, alone.far)
