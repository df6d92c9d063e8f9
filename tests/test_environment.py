"""Image-based ambient light (renderer.Environment): the irradiance's spherical
harmonics against a numerical integral, and rendered spheres against the
environment in the mirror direction, a white furnace and a sky over dark ground."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import Camera, Environment, PbrMaterial, Scene, shapes
from renderer.errors import SceneError, TextureError
from renderer.scene.environment import directions, irradiance_sh

W = H = 96
EYE = np.array([0.0, 0.0, 4.0])
CAMERA = Camera.perspective(36.87, near=0.1, far=20).look_at(EYE, (0, 0, 0), (0, 1, 0))


def sphere_pixels(radius=1.0):
    """Per pixel of the W x H view of CAMERA: (row, col, point on the sphere at the
    origin, view direction toward the eye), for pixels whose centre ray hits it."""
    tan = math.tan(math.radians(36.87) / 2)
    out = []
    for row in range(H):
        for col in range(W):
            x = ((col + 0.5) / W * 2 - 1) * tan
            y = (1 - (row + 0.5) / H * 2) * tan
            d = np.array([x, y, -1.0]) / np.linalg.norm([x, y, -1.0])
            b = EYE @ d
            disc = b * b - (EYE @ EYE - radius * radius)
            if disc > 1e-3:
                p = EYE + (-b - math.sqrt(disc)) * d
                out.append((row, col, p / radius, -d))
    return out


def sh_eval(sh, n):
    x, y, z = n
    basis = [0.282095, 0.488603 * y, 0.488603 * z, 0.488603 * x, 1.092548 * x * y, 1.092548 * y * z,
             0.315392 * (3 * z * z - 1), 1.092548 * x * z, 0.546274 * (x * x - y * y)]
    return np.asarray(basis) @ sh


def test_irradiance_harmonics_match_a_numerical_integral():
    d, solid = directions(64, 128)
    image = np.stack([1 + 0.5 * d[..., 1], 0.4 + 0.3 * d[..., 0] * d[..., 2], 0.2 + 0.1 * d[..., 2]], axis=-1)
    sh = irradiance_sh(image)
    for n in ([0, 1, 0], [0.6, 0, -0.8], [0, -0.6, 0.8], [-1, 0, 0]):
        n = np.asarray(n, float) / np.linalg.norm(n)
        integral = np.einsum("hwc,hw->c", image, np.maximum(d @ n, 0) * solid)  # E(n) = sum L max(n.l, 0) dl
        assert sh_eval(sh, n) == pytest.approx(integral, rel=0.01)  # exact to order 2, up to the quadrature


def render(make_renderer, environment, material):
    scene = Scene(environment=environment)
    scene.add(shapes.sphere(1.0, 96, 48), material=material)
    return make_renderer(W, H).render(scene, CAMERA)[:, :, :3].astype(float) / 255


def test_a_mirror_sphere_shows_the_environment_in_the_mirror_direction(make_renderer):
    colours = np.array([[0.9, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.2, 0.9], [0.7, 0.7, 0.1]])
    d, _ = directions(64, 128)
    quadrant = ((np.arctan2(d[..., 0], -d[..., 2]) + math.pi) // (math.pi / 2)).astype(int) % 4
    image = colours[quadrant]
    image[d[..., 1] > 0.7] = (0.6, 0.6, 0.6)  # a grey cap overhead
    mirror = PbrMaterial(base_color=(1, 1, 1), metallic=1.0, roughness=0.0)
    got = render(make_renderer, Environment(image), mirror)
    checked = 0
    for row, col, n, v in sphere_pixels():
        r = 2 * (n @ v) * n - v
        azimuth = math.degrees(math.atan2(r[0], -r[2])) + 180
        if r[1] > 0.8 or (r[1] < 0.6 and min(azimuth % 90, 90 - azimuth % 90) > 12 and abs(n[2]) > 0.3):
            want = (0.6, 0.6, 0.6) if r[1] > 0.8 else colours[int(azimuth // 90) % 4]
            assert got[row, col] == pytest.approx(want, abs=2.5 / 255), (row, col, r)
            checked += 1
    assert checked > 500


def test_background_is_the_environment_along_each_ray(make_renderer):
    d, _ = directions(64, 128)
    image = np.where((d[..., 0] > 0)[..., None], [0.8, 0.2, 0.1], [0.1, 0.3, 0.7])  # +x half red, -x half blue
    got = make_renderer(W, H).render(Scene(environment=Environment(image, intensity=0.5)), CAMERA)
    assert got[H // 2, W - 5, :3] / 255 == pytest.approx([0.4, 0.1, 0.05], abs=1.5 / 255)  # right: +x
    assert got[H // 2, 4, :3] / 255 == pytest.approx([0.05, 0.15, 0.35], abs=1.5 / 255)


def test_white_furnace_and_sky_over_ground(make_renderer):
    chalk = PbrMaterial(base_color=(1, 1, 1), metallic=0.0, roughness=1.0)
    got = render(make_renderer, Environment(np.full((32, 64, 3), 0.5)), chalk)
    # Lambert in uniform light L: albedo x L; the rough specular adds at most a few per cent
    for row, col, n, v in sphere_pixels()[::37]:
        assert 0.5 <= got[row, col, 0] <= 0.5 * 1.05 + 1 / 255
    d, _ = directions(64, 128)
    sky = np.where((d[..., 1] > 0)[..., None], 1.0, 0.0) * np.ones(3)
    got = render(make_renderer, Environment(sky, intensity=0.8), chalk)
    for row, col, n, v in sphere_pixels()[::23]:
        # under a bright upper hemisphere E(n) = pi (1 + n_y) / 2: diffuse = 0.8 (1 + n_y) / 2
        assert got[row, col, 0] == pytest.approx(0.8 * (1 + n[1]) / 2, abs=0.07), n


def test_environment_errors_and_scene_file(tmp_path):
    from renderer.loaders.scene_file import parse_scene

    with pytest.raises(TextureError, match="environment image must be"):
        Environment(np.zeros((1, 4, 3)))
    with pytest.raises(TextureError, match="not found"):
        Environment(tmp_path / "nowhere.png")
    from PIL import Image

    Image.fromarray(np.full((16, 32, 3), 128, np.uint8)).save(tmp_path / "sky.png")
    scene = parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nenvironment sky.png 2\ncube 1\n", base_dir=tmp_path)
    assert scene.environment.intensity == 2.0 and scene.environment.texture.width == 64
    with pytest.raises(SceneError, match=r"<string>:2: environment: environment image not found"):
        parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nenvironment missing.png\ncube 1\n", base_dir=tmp_path)
