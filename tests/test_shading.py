"""Shading (flat, Gouraud, Phong) and illumination (Phong, Blinn-Phong,
Torrance-Sparrow), checked against the equations evaluated here by hand in numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import (MAX_LIGHTS, Camera, DirectionalLight, Material, Mesh, PointLight, Scene, SpotLight, shapes,
                      transforms as T)
from renderer.errors import RendererError

W = H = 64
EYE = np.array([0.0, 0.0, 4.0])


def camera(half=1.0):
    """Orthographic view straight down -z onto the plane z = 0, eye at (0, 0, 4)."""
    return Camera.orthographic(half, half, near=0.1, far=20).look_at(EYE, (0, 0, 0), (0, 1, 0))


def world_of(row, col, half=1.0):
    return np.array([((col + 0.5) / W * 2 - 1) * half, (1 - (row + 0.5) / H * 2) * half, 0.0])


def quad_scene(material, lights, size=4.0, segments=1):
    scene = Scene()
    scene.add(shapes.plane(size, size, segments), material=material)
    for light in lights:
        scene.add(light)
    return scene


def ggx(n_dot_h, alpha):
    a2 = alpha * alpha
    return a2 / (math.pi * (n_dot_h ** 2 * (a2 - 1) + 1) ** 2)


def smith_v(n_dot_l, n_dot_v, alpha):
    a2 = alpha * alpha
    return 0.5 / (n_dot_l * math.sqrt(n_dot_v ** 2 * (1 - a2) + a2) + n_dot_v * math.sqrt(n_dot_l ** 2 * (1 - a2) + a2))


def shade(p, n, material, lights, model="blinn-phong", eye=EYE, parts=False):
    """The issue's equation, written out independently of the shaders."""
    n = n / np.linalg.norm(n)
    v = (eye - p) / np.linalg.norm(eye - p)
    diffuse_sum = np.zeros(3)
    specular_sum = np.zeros(3)
    for light in lights:
        if isinstance(light, DirectionalLight):
            L, att = np.array(light.direction) / np.linalg.norm(light.direction), 1.0
        else:
            to = np.array(light.position) - p
            d = np.linalg.norm(to)
            L = to / d
            kc, kl, kq = light.attenuation
            att = 1 / (kc + kl * d + kq * d * d)
            if isinstance(light, SpotLight):
                c = float(np.dot(-L, np.array(light.direction) / np.linalg.norm(light.direction)))
                if c < math.cos(math.radians(light.cutoff)):
                    continue
                att *= max(c, 0) ** light.exponent if light.exponent else 1.0
        c = att * np.array(light.color)
        nl = max(float(n @ L), 0.0)
        diffuse_sum += c * np.array(material.diffuse) * nl
        S = np.array(material.specular)
        if model == "blinn-phong":
            h = (L + v) / np.linalg.norm(L + v)
            spec = S * max(float(n @ h), 0) ** material.shininess
        elif model == "phong":
            r = 2 * (n @ L) * n - L
            spec = S * max(float(r @ v), 0) ** material.shininess
        else:
            if nl <= 0:
                continue
            h = (L + v) / np.linalg.norm(L + v)
            alpha = material.roughness ** 2
            F = S + (1 - S) * (1 - max(float(v @ h), 0)) ** 5
            spec = math.pi * F * ggx(max(float(n @ h), 0), alpha) * smith_v(nl, max(float(n @ v), 1e-4), alpha) * nl
        specular_sum += c * spec
    primary = np.array(material.ambient) + material.emission + diffuse_sum
    if parts:
        return primary, specular_sum
    return np.clip(primary + specular_sum, 0, 1)


def pixels(image, row, col):
    return image[row, col, :3].astype(float) / 255


UP = np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("height,att", [(0.5, (1, 0, 0)), (1.0, (0.5, 0.5, 0)), (2.0, (1, 0.2, 0.3)), (0.8, (0, 0, 1))])
def test_point_light_attenuation_at_known_distances(make_renderer, height, att):
    r = make_renderer(W, H)
    m = Material(ambient=(0.05, 0.05, 0.05), diffuse=(0.8, 0.7, 0.6))
    light = PointLight((0, 0, height), (1, 1, 1), attenuation=att)
    image = r.render(quad_scene(m, [light]), camera())
    # Right below the light (pixel (31..32, 31..32) straddle the centre): N.L = 1, d = height.
    expected = 0.05 + np.array(m.diffuse) / (att[0] + att[1] * height + att[2] * height ** 2)
    for row, col in [(31, 31), (32, 32), (10, 50)]:
        assert pixels(image, row, col) == pytest.approx(shade(world_of(row, col), UP, m, [light]), abs=1.5 / 255)
    assert pixels(image, 31, 31) == pytest.approx(np.clip(expected, 0, 1), abs=0.03)


def test_directional_light_ignores_distance(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    sun = DirectionalLight((0.0, 0.6, 0.8), (1, 1, 1))
    values = []
    for z in (0.0, -3.0, -8.0):
        scene = Scene()
        scene.add(shapes.plane(50, 50), material=m, matrix=T.translate(0, 0, z))
        scene.add(sun)
        image = r.render(scene, camera())
        values.append(image[:, :, 0])
    for v in values:
        assert v.min() == v.max() == round(255 * 0.8)


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_highlight_centre_is_the_mirror_point(make_renderer, model):
    w = h = 128
    r = make_renderer(w, h)
    cam = Camera.perspective(60, near=0.1, far=20).look_at((0, -1.0, 2.0), (0, 0, 0), (0, 1, 0))
    eye = np.array([0.0, -1.0, 2.0])
    lx, ly, lz = 0.6, 0.5, 1.0
    m = Material(ambient=(0, 0, 0), specular=(1, 1, 1), shininess=200)
    scene = quad_scene(m, [PointLight((lx, ly, lz), (1, 1, 1))], size=10)
    image = r.render(scene, cam, illumination=model)[:, :, 0].astype(float)
    # The reflection point on z = 0: where the rays to light and eye make equal angles.
    t = eye[2] / (eye[2] + lz)
    mirror = eye + t * (np.array([lx, ly, -lz]) - eye)  # the eye's ray toward the mirrored light
    win = T.project(mirror, np.eye(4), cam.view, cam.projection_matrix(1.0), (0, 0, w, h)).window
    row, col = np.unravel_index(np.argmax(image), image.shape)
    assert abs(col + 0.5 - win[0]) <= 1.5 and abs((h - row - 0.5) - win[1]) <= 1.5
    assert image.max() >= 230  # the pixel centre nearest the peak


def test_blinn_phong_lobe_is_wider_than_phong_at_equal_shininess(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), specular=(1, 1, 1), shininess=40)
    scene = quad_scene(m, [PointLight((0.2, 0.1, 1.5), (1, 1, 1))])
    area = {model: (r.render(scene, camera(), illumination=model)[:, :, 0] > 128).sum() for model in ("phong", "blinn-phong")}
    assert area["blinn-phong"] > 2 * area["phong"] > 0


@pytest.mark.parametrize("model", ["phong", "blinn-phong", "torrance-sparrow"])
def test_every_illumination_matches_the_equation_per_pixel(make_renderer, model):
    r = make_renderer(W, H)
    m = Material(ambient=(0.02, 0.02, 0.02), diffuse=(0.3, 0.2, 0.1), specular=(0.5, 0.6, 0.7), shininess=30,
                 roughness=0.4)
    lights = [PointLight((0.3, -0.2, 1.2), (0.8, 0.8, 0.8), attenuation=(1, 0.1, 0.1)),
              DirectionalLight((-0.3, 0.2, 1.0), (0.3, 0.3, 0.3))]
    image = r.render(quad_scene(m, lights), camera(), illumination=model)
    for row, col in [(32, 32), (20, 40), (45, 15), (5, 60), (40, 38)]:
        assert pixels(image, row, col) == pytest.approx(shade(world_of(row, col), UP, m, lights, model), abs=2 / 255)


def test_torrance_sparrow_highlight_widens_and_dims_with_roughness(make_renderer):
    r = make_renderer(W, H)
    light = PointLight((0.0, 0.0, 1.5), (0.015, 0.015, 0.015))  # dim enough that no peak saturates
    widths, peaks = [], []
    for roughness in (0.2, 0.4, 0.7):
        m = Material(ambient=(0, 0, 0), specular=(0.3, 0.3, 0.3), roughness=roughness, illumination="torrance-sparrow")
        image = r.render(quad_scene(m, [light]), camera())[:, :, 0].astype(float)
        peaks.append(image.max())
        widths.append((image > image.max() / 2).sum())
    assert widths[0] < widths[1] < widths[2]
    assert peaks[0] > peaks[1] > peaks[2]


def test_a_highlight_inside_one_big_triangle_is_caught_by_phong_and_missed_by_gouraud(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(0.2, 0.2, 0.2), specular=(1, 1, 1), shininess=100)
    # The quad's corners are at +-2, far from the light's mirror point at the centre.
    scene = quad_scene(m, [PointLight((0.25, -0.25, 1.0), (1, 1, 1))], size=4)
    row, col = 32 - 4, 32 + 4  # near the mirror point (0.125, -0.125)... in pixels
    phong = r.render(scene, camera(), shading="phong")
    gouraud = r.render(scene, camera(), shading="gouraud")
    peak = np.unravel_index(np.argmax(phong[:, :, 0]), phong.shape[:2])
    assert phong[peak][0] >= 250
    assert gouraud[peak][0] < 80  # only the interpolated (dim) corner colours
    assert gouraud[:, :, 0].max() < 80


def test_gouraud_clamps_each_vertex_before_interpolating(make_renderer):
    r = make_renderer(W, H)
    # One triangle; vertex colours (per-vertex colours replace diffuse) of 3, 0, 0 under
    # an overhead directional light with N.L = 1: clamped to 1, 0, 0 then interpolated.
    mesh = Mesh([(-1, -1, 0), (1, -1, 0), (-1, 1, 0)], normals=[(0, 0, 1)] * 3,
                colors=[(3, 3, 3), (0, 0, 0), (0, 0, 0)])
    scene = Scene()
    scene.add(mesh, material=Material(ambient=(0, 0, 0), diffuse=(1, 1, 1)))
    scene.add(DirectionalLight((0, 0, 1), (1, 1, 1)))
    # The point halfway from vertex 0 to the midpoint of the opposite edge: barycentric
    # (0.5, 0.25, 0.25) -> 0.5 when clamped first (it would be 1.0 if clamped after).
    image = r.render(scene, camera(), shading="gouraud")
    p = 0.5 * np.array([-1, -1]) + 0.25 * np.array([1, -1]) + 0.25 * np.array([-1, 1])
    col, row = int((p[0] + 1) / 2 * W), int((1 - (p[1] + 1) / 2) * H)
    assert image[row, col, 0] / 255 == pytest.approx(0.5, abs=0.03)
    phong = r.render(scene, camera(), shading="phong")
    assert phong[row, col, 0] == 255


def test_flat_shading_holds_the_provoking_vertex_colour(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0.05, 0.05, 0.05), diffuse=(0.9, 0.9, 0.9), specular=(0.5, 0.5, 0.5), shininess=10,
                 shading="flat")
    light = PointLight((0.8, 0.6, 0.7), (1, 1, 1), attenuation=(1, 0.5, 0))
    mesh = shapes.plane(2, 2)  # triangles (0, 1, 3) and (0, 3, 2): provoking vertices 3 and 2
    scene = quad_scene(m, [light])
    scene.nodes[0].mesh = mesh
    image = r.render(scene, camera())
    tris = mesh.triangles()
    for tri in tris:
        corners = mesh.positions[tri].astype(float)
        inside = np.zeros((H, W), bool)
        for row in range(H):
            for col in range(W):
                p = world_of(row, col)[:2]
                bary = np.linalg.solve(np.vstack([corners[:, :2].T, np.ones(3)]), [p[0], p[1], 1])
                inside[row, col] = bary.min() > 0.02
        values = image[inside][:, :3]
        assert (values == values[0]).all(), "flat shading must be constant per face"
        provoking = corners[2]
        primary, secondary = shade(provoking, UP, m, [light], parts=True)
        expected = np.clip(np.clip(primary, 0, 1) + np.clip(secondary, 0, 1), 0, 1)
        assert values[0] / 255 == pytest.approx(expected, abs=1.5 / 255)


def test_spot_light_cone_and_exponent(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    spot = SpotLight(position=(0, 0, 1), direction=(0, 0, -1), cutoff=30, exponent=4, color=(1, 1, 1))
    image = r.render(quad_scene(m, [spot]), camera())
    for row, col in [(32, 32), (32, 45), (20, 36), (32, 60), (2, 2)]:
        assert pixels(image, row, col) == pytest.approx(shade(world_of(row, col), UP, m, [spot]), abs=1.5 / 255)
    # outside the cone (tan 30 = 0.577 from the centre) nothing; inside, light
    assert image[32, 32 + 21, 0] == 0 and image[32, 32 + 16, 0] > 0


def test_lights_on_a_node_move_with_it(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), specular=(1, 1, 1), shininess=300)
    peaks = []
    for dx in (0.0, 0.5):
        scene = quad_scene(m, [])
        scene.add(PointLight((0, 0, 1.0), (1, 1, 1)), matrix=T.translate(dx, 0, 0))
        image = r.render(scene, camera())[:, :, 0]
        peaks.append(np.unravel_index(np.argmax(image), image.shape))
    # Blinn-Phong's peak is at the mirror point between the light and the eye (4 up):
    # x = dx * 4 / (4 + 1); 0.5 -> 0.4 world units = 12.8 pixels
    assert peaks[1][1] - peaks[0][1] == pytest.approx(0.4 / 2 * W, abs=1.5)


def test_64_lights_in_one_frame_without_recompiling(make_renderer):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    rng = np.random.default_rng(7)
    lights = [PointLight((x, y, 0.5 + z), (c, c * 0.5, 0.1), attenuation=(1, 0, 4))
              for x, y, z, c in zip(rng.uniform(-1, 1, 64), rng.uniform(-1, 1, 64), rng.uniform(0, 1, 64),
                                    rng.uniform(0, 0.2, 64))]
    assert len(lights) == MAX_LIGHTS
    image = r.render(quad_scene(m, lights), camera())
    for row, col in [(10, 10), (32, 32), (50, 20)]:
        assert pixels(image, row, col) == pytest.approx(shade(world_of(row, col), UP, m, lights), abs=2 / 255)
    r.render(quad_scene(m, lights[:3]), camera())  # the first change of the lights compiles every capacity
    compiled = len(r._frames.drawer.programs)
    spot = SpotLight((0, 0, 1), (0, 0, -1), 40, 2, (0.1, 0.1, 0.1))
    for n in (0, 1, 5, 63):  # from then on, adding, removing and changing lights (spot lights too) compiles nothing
        r.render(quad_scene(m, lights[:n]), camera())
        r.render(quad_scene(m, lights[:n] + [spot]), camera())
        lights[0].color = (0.1 * n, 0, 0)
    assert len(r._frames.drawer.programs) == compiled
    with pytest.raises(RendererError, match="at most 64"):
        r.render(quad_scene(m, lights + [lights[0]]), camera())


def test_srgb_output_uses_the_exact_transfer_function(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    scene = quad_scene(Material(ambient=(0, 0, 0), emission=(0.5, 0.002, 0.2)), [])
    with OffscreenRenderer(8, 8, samples=1) as linear, OffscreenRenderer(8, 8, samples=1, srgb=True) as srgb:
        a = linear.render(scene, camera())[4, 4, :3]
        b = srgb.render(scene, camera())[4, 4, :3]

    def encode(c):
        return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055

    assert tuple(a) == (128, 1, 51)
    assert tuple(b) == tuple(round(255 * encode(c)) for c in (0.5, 0.002, 0.2))  # not a 2.2 power: 186 vs 188


def test_per_vertex_colours_replace_the_diffuse_colour(make_renderer):
    r = make_renderer(W, H)
    mesh = Mesh([(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], normals=[(0, 0, 1)] * 4,
                colors=[(1, 0, 0)] * 4, indices=[0, 1, 2, 0, 2, 3])
    scene = Scene()
    scene.add(mesh, material=Material(ambient=(0, 0, 0), diffuse=(0, 1, 0)))
    scene.add(DirectionalLight((0, 0, 1), (0.5, 0.5, 0.5)))
    for shading in ("flat", "gouraud", "phong"):
        assert tuple(r.render(scene, camera(), shading=shading)[32, 32, :3]) == (128, 0, 0)


def test_scene_file_shading_state_and_command_line_override(gl_available, tmp_path):
    from PIL import Image

    from cli_inproc import run_cli

    from renderer.loaders.scene_file import parse_scene

    text = """size 48 48
camera 0 0 4 0 0 0 0 1 0 40
point 1 1 3 1 1 1
diffuse 0.6 0.6 0.6
specular 0.5 0.5 0.5
shininess 20
shading flat
illumination phong
sphere 0 0 0 1
"""
    scene = parse_scene(text)
    mat = scene.collect()[0][0].material
    assert (mat.shading, mat.illumination) == ("flat", "phong")
    path = tmp_path / "s.txt"
    path.write_text(text)
    outs = {}
    for extra in ([], ["--shading", "phong"]):
        out = tmp_path / f"o{len(extra)}.png"
        # a HW3 file (its sphere): `--method auto` would ray-trace it, and shading is the rasterizer's
        res = run_cli("render", path, "-o", out, "--method", "raster", *extra)  # in process (tests/cli_inproc.py)
        assert res.returncode == 0, res.stderr
        outs[len(extra)] = np.asarray(Image.open(out)).astype(int)
    from renderer.render.offscreen import OffscreenRenderer

    with OffscreenRenderer(48, 48) as r:
        flat = r.render(scene)[:, :, :3].astype(int)
        smooth = r.render(scene, shading="phong")[:, :, :3].astype(int)
    assert np.array_equal(outs[0], flat)  # the file's `shading flat`
    assert np.array_equal(outs[2], smooth)  # --shading phong overrides it
    assert np.abs(flat - smooth).max() > 10


def test_scene_file_spot_light():
    from renderer.errors import SceneError
    from renderer.loaders.scene_file import parse_scene

    scene = parse_scene("camera 0 0 4 0 0 0 0 1 0 40\nattenuation 1 0.5 0\nspot 0 0 2 0 0 -1 20 8 1 0.5 0.25\nsphere 0 0 0 1\n")
    (placed,) = scene.lights
    light = placed.light
    assert isinstance(light, SpotLight)
    assert (light.cutoff, light.exponent, light.attenuation, light.color) == (20, 8, (1, 0.5, 0), (1, 0.5, 0.25))
    with pytest.raises(SceneError, match="spot expects 11 numbers"):
        parse_scene("camera 0 0 4 0 0 0 0 1 0 40\nspot 0 0 2 0 0 -1 20 8 1 0.5\n", path="x.txt")
    with pytest.raises(SceneError, match="x.txt:2: spot: cutoff"):
        parse_scene("camera 0 0 4 0 0 0 0 1 0 40\nspot 0 0 2 0 0 -1 120 8 1 0.5 1\n", path="x.txt")
