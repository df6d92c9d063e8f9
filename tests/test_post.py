"""Passes over images (renderer.render.post) and render to texture, against the
same operations done in numpy (blur, tone curves, a user pass, a chain), the
depth discontinuities of render_depth (outlines), the analytic coverage of an
edge (FXAA) and the second camera's own image (render to texture)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer import Camera, Material, RenderTexture, Scene, shapes, transforms
from renderer.errors import ArgumentError, ArgumentTypeError, ShaderError
from renderer.render.post import FXAA, Blur, Outline, ToneMap, UserPass

POST = Path(__file__).resolve().parent / "fixtures" / "post"
W, H = 40, 30


def _random_image(seed=0, scale=1.0):
    return (np.random.default_rng(seed).random((H, W, 4)) * scale).astype(np.float32)


def _numpy_blur(image, radius, sigma):
    k = np.arange(-radius, radius + 1)
    w = np.exp(-k * k / (2.0 * sigma * sigma))
    w /= w.sum()
    out = image.astype(np.float64)
    for axis in (1, 0):  # horizontal, then vertical; borders clamped
        n = out.shape[axis]
        acc = np.zeros_like(out)
        for weight, offset in zip(w, k):
            idx = np.clip(np.arange(n) + offset, 0, n - 1)
            acc += weight * np.take(out, idx, axis=axis)
        out = acc
    return out


@pytest.mark.parametrize("radius, sigma", [(1, None), (3, None), (5, 1.2)])
def test_a_blur_pass_equals_the_same_blur_in_numpy(make_renderer, radius, sigma):
    image = _random_image()
    r = make_renderer(W, H)
    got = r.post_process(image, [Blur(radius, sigma)])
    expected = _numpy_blur(image, radius, sigma if sigma is not None else radius / 2.0)
    np.testing.assert_allclose(got, expected, atol=2e-6)


@pytest.mark.parametrize("curve, formula", [
    ("clamp", lambda c: np.minimum(c, 1.0)),
    ("reinhard", lambda c: c / (1.0 + c)),
    ("aces", lambda c: np.clip(c * (2.51 * c + 0.03) / (c * (2.43 * c + 0.59) + 0.14), 0, 1)),
])
def test_tone_mapping_and_exposure_follow_their_curves(make_renderer, curve, formula):
    image = _random_image(1, scale=8.0)  # HDR: up to 8
    got = make_renderer(W, H).post_process(image, [ToneMap(exposure=0.7, curve=curve)])
    np.testing.assert_allclose(got[..., :3], formula(0.7 * image[..., :3].astype(np.float64)), atol=2e-6)
    np.testing.assert_array_equal(got[..., 3], image[..., 3])


def test_a_user_pass_and_a_chain_equal_numpy(make_renderer):
    image = _random_image(2, scale=3.0)
    r = make_renderer(W, H)
    chain = [UserPass(POST / "invert.frag", {"strength": 0.25}), Blur(2), ToneMap(1.0, "reinhard")]
    got = r.post_process(image, chain)
    step = image.astype(np.float64).copy()
    step[..., :3] = 0.75 * step[..., :3] + 0.25 * (1.0 - step[..., :3])
    step = _numpy_blur(step, 2, 1.0)
    step[..., :3] = step[..., :3] / (1.0 + step[..., :3])
    np.testing.assert_allclose(got, step, atol=5e-6)


def test_a_user_pass_with_an_error_is_reported_by_its_file_and_line(make_renderer):
    with pytest.raises(ShaderError, match=r"(?s)fragment stage, .*broken_pass\.frag:4:.*missing_gain"):
        make_renderer(W, H).post_process(_random_image(), [UserPass(POST / "broken_pass.frag")])


def _steps_scene():
    """A unit square at z = 0 in front of a 2 x 1.4 plane at z = -3, offset to the
    right, on nothing: depth jumps at both outlines and where the far plane ends."""
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.plane(1.0, 1.0), material=Material(ambient=(0, 0, 0), emission=(0.2, 0.8, 0.2)))
    scene.add(shapes.plane(2.0, 1.4), material=Material(ambient=(0, 0, 0), emission=(0.2, 0.2, 0.8)),
              matrix=transforms.translate(0.6, 0.1, -3.0))
    return scene


def test_outlines_appear_exactly_on_depth_discontinuities(make_renderer):
    camera = Camera.orthographic(1.6, 1.2, near=1.0, far=20.0).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    r = make_renderer(80, 60)
    magenta = (1.0, 0.0, 1.0)
    image = r.render(_steps_scene(), camera, post=[Outline(color=magenta, depth_threshold=0.05)])
    outline = np.all(image[..., :3] == (255, 0, 255), axis=2)
    depth = r.render_depth(_steps_scene(), camera).astype(np.float64)
    depth[~np.isfinite(depth)] = 1e30
    padded = np.pad(depth, 1, mode="edge")
    expected = np.zeros_like(outline)
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        other = padded[1 + dy: 1 + dy + depth.shape[0], 1 + dx: 1 + dx + depth.shape[1]]
        expected |= np.abs(depth - other) > 0.05 * np.minimum(depth, other)
    np.testing.assert_array_equal(outline, expected)
    # ... and those are where the projected rectangles' borders are (within a pixel).
    ys, xs = np.nonzero(outline)
    wx, wy = xs + 0.5, 60 - (ys + 0.5)
    view, proj = camera.view, camera.projection_matrix(80 / 60)

    def near_border(corners, matrix):
        w = transforms.project(corners, matrix, view, proj, (0, 0, 80, 60)).window
        x0, x1, y0, y1 = w[:, 0].min(), w[:, 0].max(), w[:, 1].min(), w[:, 1].max()
        inside = (wx >= x0 - 1) & (wx <= x1 + 1) & (wy >= y0 - 1) & (wy <= y1 + 1)
        on = (np.minimum(np.abs(wx - x0), np.abs(wx - x1)) <= 1) | (np.minimum(np.abs(wy - y0), np.abs(wy - y1)) <= 1)
        return inside & on

    square = np.array([[-0.5, -0.5, 0], [0.5, 0.5, 0]])
    far = np.array([[-1.0, -0.7, 0], [1.0, 0.7, 0]])
    assert outline.sum() > 100
    ok = near_border(square, np.eye(4)) | near_border(far, transforms.translate(0.6, 0.1, -3.0))
    assert ok.all(), np.c_[wx, wy][~ok]


def test_fxaa_smooths_a_stair_stepped_edge_and_leaves_flat_regions_alone(make_renderer):
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    line = lambda x, y: y - (0.3 * x + 8.0)  # noqa: E731  a shallow edge: long stairs
    hard = (line(xx, yy) > 0).astype(np.float32)
    sub = (np.arange(8) + 0.5) / 8
    coverage = np.zeros((H, W))
    for sy in sub:
        for sx in sub:
            coverage += line(np.floor(xx) + sx, np.floor(yy) + sy) > 0
    coverage /= 64
    image = np.repeat(hard[..., None], 4, axis=2)
    got = make_renderer(W, H).post_process(image, [FXAA()])[..., 0]
    far = np.abs(line(xx, yy)) / np.hypot(0.3, 1.0) > 3
    np.testing.assert_array_equal(got[far], hard[far])
    # Each column's area under the edge follows the line: a staircase before, much
    # closer to the exact coverage after (borders, where FXAA clamps, left out).
    staircase = np.abs(hard.sum(0) - coverage.sum(0))[2:-2].mean()
    smoothed = np.abs(got.sum(0) - coverage.sum(0))[2:-2].mean()
    assert smoothed < 0.5 * staircase, (smoothed, staircase)


def test_render_to_texture_shows_the_second_cameras_view_where_the_texture_is(make_renderer):
    content = Scene(background=(0.1, 0.2, 0.3))
    content.add(shapes.teapot(1.0), material=Material(diffuse=(0.8, 0.4, 0.1), ambient=(0.2, 0.2, 0.2)))
    content.add(shapes.cube(0.6), material=Material(emission=(0.1, 0.7, 0.2)), matrix=transforms.translate(1, 0.5, -1))
    from renderer import PointLight

    content.add(PointLight(position=(3, 4, 5), color=(1, 1, 1)))
    second = Camera.perspective(40, near=0.5, far=20).look_at((2, 1.5, 4), (0, 0, 0), (0, 1, 0))
    w, h = 64, 48
    r = make_renderer(w, h)
    direct = r.render(content, second)
    monitor = RenderTexture(second, w, h, scene=content, filter="nearest")
    room = Scene(background=(1, 1, 1))
    # A screen exactly filling an orthographic view, so each pixel centre is a texel centre.
    room.add(shapes.plane(2.0, 1.5), material=Material(ambient=(0, 0, 0), emission=(1, 1, 1), texture=monitor))
    camera = Camera.orthographic(1.0, 0.75, near=1.0, far=10.0).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    shown = r.render(room, camera)
    assert np.abs(shown.astype(int) - direct.astype(int)).max() <= 1
    assert len(np.unique(direct.reshape(-1, 4), axis=0)) > 20  # a real picture, not a flat colour


def test_a_render_texture_leaves_out_the_objects_that_show_it(make_renderer):
    scene = Scene(background=(0.0, 0.5, 0.0))
    camera = Camera.orthographic(1.0, 1.0, near=1.0, far=10.0).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    monitor = RenderTexture(camera, 16, 16, filter="nearest")  # of this scene, looking at the monitor itself
    scene.add(shapes.plane(2.0, 2.0), material=Material(ambient=(0, 0, 0), emission=(1, 1, 1), texture=monitor))
    image = make_renderer(16, 16).render(scene, camera)
    assert np.all(np.abs(image[..., :3].astype(int) - (0, 128, 0)) <= 1)  # the background, not itself


@pytest.mark.parametrize("call, error, words", [
    (lambda: Blur(0), ArgumentError, "radius must be a whole number"),
    (lambda: Blur(2, sigma=-1), ArgumentError, "sigma must be a positive"),
    (lambda: ToneMap(exposure=0), ArgumentError, "exposure must be a positive"),
    (lambda: ToneMap(curve="filmic"), ArgumentError, "curve must be one of"),
    (lambda: Outline(width=0), ArgumentError, "width must be a whole number"),
    (lambda: UserPass("/nonexistent.frag"), ArgumentError, "file not found"),
    (lambda: RenderTexture("camera"), ArgumentTypeError, "camera must be a renderer.Camera"),
])
def test_bad_effects_are_refused_naming_the_argument(call, error, words):
    with pytest.raises(error, match=words):
        call()


def test_bad_chains_and_images_are_refused(make_renderer):
    r = make_renderer(W, H)
    with pytest.raises(ArgumentTypeError, match=r"post\[1\] must be an effect"):
        r.post_process(_random_image(), [Blur(1), "fxaa"])
    with pytest.raises(ArgumentError, match=r"image must be \(30, 40, 3 or 4\)"):
        r.post_process(np.zeros((10, 10, 3)), [Blur(1)])
