"""Stereo: off-axis eyes, the parallax they give, and side-by-side / anaglyph output.

The parallax test renders a small self-lit square facing the camera at a known
depth z and measures where its centre lands in each eye's image. For eyes at
x = -+I/2 with parallel axes and frusta shifted to meet at the convergence
distance C, a point at lateral position X and depth z projects (in pixels from the
image centre) to

    x_eye = f * ((X - o) / z + o / C),   o = -+I/2,   f = (W/2) / (a tan(fovy/2))

so the parallax right - left is d = f * I * (1/C - 1/z): zero at z = C, positive
(uncrossed) behind it, negative in front, and no vertical parallax at all. A
square parallel to the image plane projects to a square, so the centroid of its
pixels is the projection of its centre.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from renderer import Camera, Material, Mesh, Scene, shapes, transforms
from renderer.render.stereo import (EyeCamera, StereoCamera, anaglyph, default_convergence, make_stereo, render_stereo,
                             side_by_side)

W, H = 240, 160
FOVY = 40.0
IOD, CONV = 0.4, 5.0


def square_at(depth: float, x: float = 0.3, size: float | None = None) -> Scene:
    """A white self-lit square facing +z, centred at (x, 0, -depth), turned 30 degrees
    in its plane (so that its edges cross the pixel grid at every offset and the
    centroid does not snap to it); ``size`` defaults to about 18 pixels on screen."""
    s = (0.08 * depth if size is None else size) / 2
    mesh = Mesh([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], indices=[0, 1, 2, 0, 2, 3])
    scene = Scene(background=(0, 0, 0))
    place = transforms.translate(x, 0, -depth) @ transforms.rotate((0, 0, 1), 30)
    scene.add(mesh, matrix=place, material=Material(ambient=(0, 0, 0), emission=(1, 1, 1)))
    return scene


def base_camera() -> Camera:
    return Camera.perspective(FOVY, near=0.1, far=100.0).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))


def centre_px(image) -> np.ndarray:
    """Coverage-weighted centroid (x, y) in pixels, x right, y down, from the top-left corner."""
    weight = image[..., 0].astype(np.float64)
    assert weight.sum() > 0, "nothing drawn"
    ys, xs = np.mgrid[0:image.shape[0], 0:image.shape[1]]
    return np.array([(weight * (xs + 0.5)).sum(), (weight * (ys + 0.5)).sum()]) / weight.sum()


# --------------------------------------------------------------------------------------
def test_eyes_are_parallel_and_offset_along_the_camera_x_axis():
    cam = Camera.perspective(50, near=0.5, far=40).look_at((1, 2, 6), (0, 0.5, 0), (0, 1, 0))
    st = StereoCamera(cam, 0.3, 4.0)
    right_axis = cam.view[0, :3]
    np.testing.assert_allclose(st.left.eye, cam.eye - 0.15 * right_axis, atol=1e-12)
    np.testing.assert_allclose(st.right.eye, cam.eye + 0.15 * right_axis, atol=1e-12)
    for eye in st.eyes:  # not toed in: the same orientation as the base camera
        assert isinstance(eye, EyeCamera) and eye.kind == "frustum"
        np.testing.assert_allclose(eye.view[:3, :3], cam.view[:3, :3], atol=1e-12)
    # asymmetric frusta, mirror images of each other, meeting at the convergence plane
    l0, r0, b0, t0 = st.left.frustum_bounds(1.5, 0.5)
    l1, r1, b1, t1 = st.right.frustum_bounds(1.5, 0.5)
    assert l0 + r0 > 0 and l1 + r1 < 0
    assert (l0, r0) == pytest.approx((-r1, -l1))
    assert (b0, t0) == (b1, t1) == pytest.approx((-0.5 * math.tan(math.radians(25)), 0.5 * math.tan(math.radians(25))))
    k = 4.0 / 0.5  # the frusta scaled to the convergence plane, in each eye's own coordinates
    assert (l0 * k - 0.15, r0 * k - 0.15) == pytest.approx((l1 * k + 0.15, r1 * k + 0.15))


def test_projected_parallax_matches_the_formula():
    cam = Camera.perspective(FOVY, near=0.2, far=80).look_at((2, 1, 9), (0, 0, 0), (0, 1, 0))
    st = StereoCamera(cam, IOD, CONV)
    inv = np.linalg.inv(cam.view)
    for depth in (1.5, 3.0, CONV, 8.0, 30.0):
        for lateral in (-1.0, 0.0, 0.7):
            p = inv @ np.array([lateral, 0.4, -depth, 1.0])
            wins = [transforms.project(p, np.eye(4), e.view, e.projection_matrix(W / H, 0.2, 80), (0, 0, W, H)).window
                    for e in st.eyes]
            assert wins[1][1] == pytest.approx(wins[0][1], abs=1e-9)  # no vertical parallax
            assert wins[1][0] - wins[0][0] == pytest.approx(float(st.disparity(depth, W, H)), abs=1e-9)
    f = (H / 2) / math.tan(math.radians(FOVY) / 2)
    assert st.focal_px(W, H) == pytest.approx(f)
    assert float(st.disparity(CONV, W, H)) == 0.0
    assert float(st.disparity(2 * CONV, W, H)) == pytest.approx(f * IOD / (2 * CONV))


@pytest.mark.parametrize("depth", [CONV, 2.5, 3.5, 10.0, 25.0])
def test_rendered_parallax_is_what_the_geometry_predicts(make_renderer, depth):
    r = make_renderer(W, H, samples=4)
    st = StereoCamera(base_camera(), IOD, CONV)
    scene = square_at(depth)
    left, right = r.render(scene, st.left), r.render(scene, st.right)
    (xl, yl), (xr, yr) = centre_px(left), centre_px(right)
    predicted = float(st.disparity(depth, W, H))
    assert xr - xl == pytest.approx(predicted, abs=0.1)
    assert yr == pytest.approx(yl, abs=0.02)
    # and each eye where its own projection puts the centre
    f = st.focal_px(W, H)
    for x, o in ((xl, -IOD / 2), (xr, IOD / 2)):
        assert x == pytest.approx(W / 2 + f * ((0.3 - o) / depth + o / CONV), abs=0.1)
    if depth == CONV:
        assert abs(xr - xl) < 0.02
        assert np.abs(left.astype(int) - right.astype(int)).max() <= 2


def test_measured_parallax_table_for_a_turned_camera(make_renderer):
    """Prints measured vs predicted parallax (``pytest -s``); asserts the fit. Unlike
    the test above, the camera stands away from the origin, turned and tilted, and
    the square sits off the axis in both directions, with another interocular
    distance and convergence: the eyes must move along the camera's own x axis (not
    the world's) and the parallax stays horizontal in the image."""
    iod, conv = 0.25, 7.0
    r = make_renderer(W, H, samples=4)
    cam = Camera.perspective(FOVY, near=0.1, far=100.0).look_at((3, 2, 6), (0.5, 0.2, -1), (0.1, 1, 0))
    st = StereoCamera(cam, iod, conv)
    to_world = np.linalg.inv(cam.view)
    f = (H / 2) / math.tan(math.radians(FOVY) / 2)
    rows = []
    for depth in (2.0, 3.0, 4.0, 7.0, 10.0, 20.0):
        lateral, height = 0.05 * depth, -0.03 * depth
        scene = square_at(depth, x=lateral)  # in the camera's frame: x right, y up, -z ahead
        scene.nodes[0].matrix = to_world @ transforms.translate(0, height, 0) @ scene.nodes[0].matrix
        left, right = centre_px(r.render(scene, st.left)), centre_px(r.render(scene, st.right))
        predicted = f * iod * (1 / conv - 1 / depth)
        rows.append((depth, right[0] - left[0], predicted))
        assert right[1] == pytest.approx(left[1], abs=0.02)  # no vertical parallax
        assert left[1] == pytest.approx(H / 2 - f * height / depth, abs=0.1)
        for x, o in ((left[0], -iod / 2), (right[0], iod / 2)):
            assert x == pytest.approx(W / 2 + f * ((lateral - o) / depth + o / conv), abs=0.1)
    print(f"\nparallax at {W}x{H}, fovy {FOVY}, interocular {iod}, convergence {conv}, turned camera (px, right - left):")
    for depth, measured, predicted in rows:
        print(f"  z = {depth:5.1f}: measured {measured:+8.3f}, predicted {predicted:+8.3f}")
    assert max(abs(m - p) for _, m, p in rows) < 0.06


def test_side_by_side_and_anaglyph(make_renderer):
    r = make_renderer(50, 40, samples=1)
    scene = square_at(3.0, x=0.0, size=0.6)
    cam = base_camera()
    st = make_stereo(scene, cam, interocular=0.5, convergence=2.0)
    left, right = r.render(scene, st.left), r.render(scene, st.right)
    assert not np.array_equal(left, right)
    sbs = render_stereo(r, scene, cam, "side-by-side", interocular=0.5, convergence=2.0)
    assert sbs.shape == (40, 100, 4)
    np.testing.assert_array_equal(sbs[:, :50], left)
    np.testing.assert_array_equal(sbs[:, 50:], right)
    np.testing.assert_array_equal(sbs, side_by_side(left, right))
    ana = render_stereo(r, scene, cam, "anaglyph", interocular=0.5, convergence=2.0)
    assert ana.shape == (40, 50, 4)
    np.testing.assert_array_equal(ana[..., 0], left[..., 0])
    np.testing.assert_array_equal(ana[..., 1:3], right[..., 1:3])
    np.testing.assert_array_equal(ana, anaglyph(left, right))
    with pytest.raises(ValueError):
        render_stereo(r, scene, cam, "top-bottom")
    with pytest.raises(ValueError):
        side_by_side(left, right[:, :10])


def test_defaults_converge_on_the_scene_centre():
    scene = Scene()
    scene.add(shapes.cube(1.0), matrix=transforms.translate(1, 2, -2))
    cam = Camera.perspective(45).look_at((0, 0, 10), (0, 0, 0), (0, 1, 0))
    assert default_convergence(scene, cam) == pytest.approx(10.0)  # the look-at centre, where known
    placed = Camera.perspective(45).set_view(cam.view)  # no look-at centre: the bounds' centre
    assert default_convergence(scene, placed) == pytest.approx(12.0)  # its depth, not its distance
    st = make_stereo(scene, placed)
    assert st.convergence == pytest.approx(12.0) and st.interocular == pytest.approx(12.0 / 30)
    assert default_convergence(Scene(), placed) == 1.0


def test_invalid_stereo_parameters():
    cam = base_camera()
    with pytest.raises(ValueError):
        StereoCamera(cam, -0.1, 5.0)
    with pytest.raises(ValueError):
        StereoCamera(cam, 0.1, 0.0)
    with pytest.raises(ValueError):
        StereoCamera(Camera.orthographic(), 0.1, 5.0)


def test_frustum_camera_from_intrinsics_keeps_its_principal_point():
    cam = Camera.from_intrinsics(200, 200, 100, 70, W, H, near=0.1, far=50)
    cam.set_view(np.eye(4))
    st = StereoCamera(cam, IOD, CONV)
    p = np.array([0.2, -0.1, -7.0])
    wins = [transforms.project(p, np.eye(4), e.view, e.projection_matrix(W / H), (0, 0, W, H)).window for e in st.eyes]
    assert wins[1][0] - wins[0][0] == pytest.approx(float(st.disparity(7.0, W, H)), abs=1e-9)
    assert st.focal_px(W, H) == pytest.approx(200.0)


def square_scene_file(path, depth, x, size=0.4, look_at_depth=1.0):
    """A HW3 scene: the camera at the origin looking down -z (its look-at centre at
    ``look_at_depth``), fovy FOVY, W x H, and a self-lit white square of side
    ``size`` centred at (x, 0, -depth), turned 30 degrees in its plane."""
    s = size / 2
    c, n = math.cos(math.radians(30)), math.sin(math.radians(30))
    corners = [(x + c * u - n * v, n * u + c * v, -depth) for u, v in ((-s, -s), (s, -s), (s, s), (-s, s))]
    path.write_text(f"size {W} {H}\ncamera 0 0 0 0 0 {-look_at_depth} 0 1 0 {FOVY}\n"
                    "ambient 0 0 0\nemission 1 1 1\nmaxverts 4\n"
                    + "".join(f"vertex {a} {b} {z}\n" for a, b, z in corners) + "tri 0 1 2\ntri 0 2 3\n")


def expected_eye_x(depth, x, iod, conv):
    """Where each eye's image shows the point (x, 0, -depth), by the formula in this
    module's docstring (pixels from the left edge): (left, right)."""
    f = (H / 2) / math.tan(math.radians(FOVY) / 2)
    return tuple(W / 2 + f * ((x - o) / depth + o / conv) for o in (-iod / 2, iod / 2))


def test_cli_render_stereo(tmp_path, gl_available):
    """The command line's stereo images, measured against the parallax formula for
    the flags given: rules out a CLI that ignores --interocular or --convergence
    (its defaults here are convergence 1, interocular 1/30, far from the values
    given), one that pastes the mono image twice (no parallax), and one whose
    anaglyph takes red from the wrong eye."""
    from renderer.cli import main

    scene_file = tmp_path / "s.txt"
    depth, x = 3.0, 0.3
    square_scene_file(scene_file, depth, x)
    out = tmp_path / "sbs.png"
    assert main(["render", str(scene_file), "-o", str(out), "--stereo", "side-by-side", "--interocular", "0.4",
                 "--convergence", "5"]) == 0
    sbs = np.asarray(Image.open(out).convert("RGB"))
    assert sbs.shape == (H, 2 * W, 3)
    left, right = centre_px(sbs[:, :W]), centre_px(sbs[:, W:])
    want = expected_eye_x(depth, x, 0.4, 5.0)
    assert (left[0], right[0]) == pytest.approx(want, abs=0.1)
    assert right[0] - left[0] == pytest.approx(want[1] - want[0], abs=0.1)  # -11.7 px: in front of the screen
    assert left[1] == pytest.approx(H / 2, abs=0.1) and right[1] == pytest.approx(H / 2, abs=0.1)

    ana = tmp_path / "ana.png"
    assert main(["render", str(scene_file), "-o", str(ana), "--stereo", "anaglyph", "--interocular", "0.3",
                 "--convergence", "2"]) == 0
    image = np.asarray(Image.open(ana).convert("RGB"))
    assert image.shape == (H, W, 3)
    red, cyan = centre_px(image[..., [0, 0, 0]]), centre_px(image[..., [1, 1, 1]])  # left eye, right eye
    want = expected_eye_x(depth, x, 0.3, 2.0)
    assert (red[0], cyan[0]) == pytest.approx(want, abs=0.1)  # +11.0 px: behind the screen
    np.testing.assert_array_equal(image[..., 1], image[..., 2])  # green and blue both from the right eye

    # without the flags: convergence at the look-at centre's depth, interocular a 30th of it
    square_scene_file(scene_file, depth, x, look_at_depth=6.0)
    assert main(["render", str(scene_file), "-o", str(out), "--stereo", "side-by-side"]) == 0
    sbs = np.asarray(Image.open(out).convert("RGB"))
    left, right = centre_px(sbs[:, :W]), centre_px(sbs[:, W:])
    assert (left[0], right[0]) == pytest.approx(expected_eye_x(depth, x, 6.0 / 30, 6.0), abs=0.1)  # -7.3 px

    assert main(["render", str(scene_file), "-o", str(tmp_path / "x.png"), "--stereo", "anaglyph",
                 "--depth", str(tmp_path / "d.png")]) == 2
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(SystemExit):
        main(["render", str(scene_file), "--stereo", "anaglyph", "--interocular", "-1"])
