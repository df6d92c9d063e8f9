"""The glTF metallic-roughness material and alpha, rendered from glTF files written
here, against the specification's BRDF evaluated in numpy, Lambert's value, mirror
directions, the blend equation and coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

import renderer
from renderer import Camera, DirectionalLight, Material, PbrMaterial, Scene, shapes
from renderer import transforms as T

from gltf_files import Gltf, quad
from test_shading import EYE, H, W, camera, ggx, smith_v, world_of  # the view onto z = 0, GGX, Smith


def brdf_pi(n, l, v, base, metallic, roughness):
    """pi times the BRDF of glTF 2.0's appendix B, written out from the specification."""
    n, l, v = (x / np.linalg.norm(x) for x in (n, l, v))
    h = (l + v) / np.linalg.norm(l + v)
    alpha = roughness ** 2
    n_l, n_v, n_h, v_h = max(n @ l, 0.0), max(n @ v, 1e-4), max(n @ h, 0.0), max(v @ h, 0.0)
    d, vis = ggx(n_h, alpha), smith_v(n_l, n_v, alpha)
    base = np.asarray(base, float)
    fresnel_dielectric = 0.04 + 0.96 * (1 - v_h) ** 5
    fresnel_metal = base + (1 - base) * (1 - v_h) ** 5
    dielectric = (1 - fresnel_dielectric) * base / math.pi + fresnel_dielectric * d * vis
    metal = fresnel_metal * d * vis
    return math.pi * ((1 - metallic) * dielectric + metallic * metal)


def quad_file(tmp_path, name="quad.glb", size=2.0, normal_texture=None, **material):
    g = Gltf()
    p, n, uv, idx = quad(size)
    extra = {}
    if normal_texture is not None:
        extra["normalTexture"] = {"index": g.texture(normal_texture, sampler={"magFilter": 9728, "minFilter": 9728})}
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, g.material(**material, **extra))]))
    return g.save(tmp_path / name)


def scene_of(*items, background=(0, 0, 0)):
    scene = Scene(background=background)
    for item in items:
        scene.add(item)
    return scene


def rgb(image, row, col):
    return image[row, col, :3].astype(float) / 255.0


def test_dielectric_quad_gives_lamberts_value(make_renderer, tmp_path):
    base = (0.6, 0.4, 0.2)
    quad_node = renderer.load(quad_file(tmp_path, base_color=[*base, 1.0], metallic=0.0, roughness=1.0))
    light = DirectionalLight((0, 0, 1), (0.9, 0.9, 0.9))
    image = make_renderer(W, H).render(scene_of(quad_node, light), camera())
    lambert = np.array(base) * 0.9  # albedo x irradiance, N.L = 1
    middle = rgb(image, 32, 32)
    # the glTF BRDF takes 4 % Fresnel reflection off the diffuse part and adds a faint rough specular lobe
    expected = 0.9 * brdf_pi(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), EYE - world_of(32, 32), base, 0, 1)
    assert middle == pytest.approx(expected, abs=1.5 / 255)
    assert middle == pytest.approx(lambert, rel=0.05)
    # and per pixel, under a slanted light, across the quad
    light = DirectionalLight((0.5, -0.3, 1.0), (1, 1, 1))
    image = make_renderer(W, H).render(scene_of(quad_node, light), camera())
    for row, col in [(5, 5), (20, 44), (32, 32), (58, 12)]:
        want = brdf_pi(np.array([0, 0, 1.0]), np.array([0.5, -0.3, 1.0]), EYE - world_of(row, col), base, 0, 1) \
            * (np.array([0, 0, 1.0]) @ np.array([0.5, -0.3, 1.0]) / np.linalg.norm([0.5, -0.3, 1.0]))
        assert rgb(image, row, col) == pytest.approx(want, abs=2 / 255)


def sphere_file(tmp_path, roughness, name):
    g = Gltf()
    s = shapes.sphere(1.0, 96, 48)
    mat = g.material(base_color=[0.9, 0.7, 0.4, 1], metallic=1.0, roughness=roughness)
    g.node(mesh=g.mesh([g.primitive(s.positions, s.normals, indices=s.indices, material=mat)]))
    return g.save(tmp_path / name)


def test_metallic_sphere_highlight_sits_at_the_mirror_direction_and_widens_with_roughness(make_renderer, tmp_path):
    w = h = 96
    r = make_renderer(w, h)
    eye = np.array([0.0, 0.0, 5.0])
    cam = Camera.perspective(30, near=0.1, far=20).look_at(eye, (0, 0, 0), (0, 1, 0))
    to_light = np.array([0.5, 0.6, 1.0]) / np.linalg.norm([0.5, 0.6, 1.0])
    # Where on the unit sphere the eye sees the light mirrored: N halves the angle
    # between the directions to the eye and to the (directional) light.
    theta, phi = np.meshgrid(np.linspace(0, math.pi / 2, 600), np.linspace(0, 2 * math.pi, 1200), indexing="ij")
    p = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1).reshape(-1, 3)
    v = (eye - p) / np.linalg.norm(eye - p, axis=1, keepdims=True)
    mirror = 2 * np.einsum("ij,ij->i", p, v)[:, None] * p - v  # the eye's ray reflected about N = p
    where = p[np.argmax(mirror @ to_light)]
    win = T.project(where, np.eye(4), cam.view, cam.projection_matrix(1.0), (0, 0, w, h)).window
    widths = []
    for roughness in (0.25, 0.4, 0.6):
        node = renderer.load(sphere_file(tmp_path, roughness, f"ball{roughness}.glb"))
        image = r.render(scene_of(node, DirectionalLight(tuple(to_light), (0.012, 0.012, 0.012))), cam)
        lum = image[:, :, :3].astype(float).sum(axis=2)
        assert image[:, :, :3].max() < 255  # nothing saturates, so the peak is the peak
        row, col = np.unravel_index(np.argmax(lum), lum.shape)
        assert abs(col + 0.5 - win[0]) <= 2 and abs(h - row - 0.5 - win[1]) <= 2, roughness
        widths.append(int((lum > lum.max() / 2).sum()))
    assert widths[0] < widths[1] < widths[2]


@pytest.mark.parametrize("axis", ["x", "y"])
def test_normal_map_tilt_moves_diffuse_shading_by_the_predicted_amount(make_renderer, tmp_path, axis):
    tilt = math.radians(30)
    t = np.array([math.sin(tilt), 0.0, math.cos(tilt)]) if axis == "x" else \
        np.array([0.0, math.sin(tilt), math.cos(tilt)])
    texel = np.round((t + 1) / 2 * 255).astype(np.uint8)
    decoded = texel / 255.0 * 2 - 1
    decoded /= np.linalg.norm(decoded)
    # The quad's texture is upright on it (u along +x, image-up along +y), so
    # tangent-space +x is world +x and +y is world +y.
    tilted_normal = decoded
    flat = renderer.load(quad_file(tmp_path, "flat.glb", base_color=[1, 1, 1, 1], metallic=0.0, roughness=1.0))
    mapped = renderer.load(quad_file(tmp_path, "mapped.glb", base_color=[1, 1, 1, 1], metallic=0.0, roughness=1.0,
                                     normal_texture=np.tile(texel, (4, 4, 1))))
    toward = np.array([0.6, 0.0, 1.0]) if axis == "x" else np.array([0.0, 0.6, 1.0])
    to_light = toward / np.linalg.norm(toward)
    r = make_renderer(W, H)
    for light_dir in (to_light, np.array([0.0, 0.0, 1.0])):
        light = DirectionalLight(tuple(light_dir), (0.8, 0.8, 0.8))
        v = EYE - world_of(32, 32)
        got_flat = rgb(r.render(scene_of(flat, light), camera()), 32, 32)
        got_mapped = rgb(r.render(scene_of(mapped, light), camera()), 32, 32)
        want_flat = 0.8 * brdf_pi(np.array([0, 0, 1.0]), light_dir, v, (1, 1, 1), 0, 1) * light_dir[2]
        want_mapped = 0.8 * brdf_pi(tilted_normal, light_dir, v, (1, 1, 1), 0, 1) * (tilted_normal @ light_dir)
        assert got_flat == pytest.approx(want_flat, abs=2 / 255)
        assert got_mapped == pytest.approx(want_mapped, abs=2 / 255)
    # the shift is the tilt's: toward the light it brightens, head-on it darkens by cos(30 degrees)
    assert abs(got_mapped[0] - got_flat[0] * decoded[2]) < 3 / 255


def test_file_tangents_orient_the_normal_map(make_renderer, tmp_path):
    """The file's TANGENT: bitangent = w cross(normal, tangent); w = -1 turns +y of the map over."""
    texel = np.round((np.array([0.0, 0.5, math.sqrt(0.75)]) + 1) / 2 * 255).astype(np.uint8)  # tilted toward +y
    light = DirectionalLight((0.0, 1.0, 1.0), (0.8, 0.8, 0.8))
    r = make_renderer(W, H)
    values = {}
    for w in (1.0, -1.0):
        g = Gltf()
        p, n, uv, idx = quad(2.0)
        mat = g.material(base_color=[1, 1, 1, 1], metallic=0.0, roughness=1.0, normalTexture={
            "index": g.texture(np.tile(texel, (2, 2, 1)), sampler={"magFilter": 9728, "minFilter": 9728})})
        g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, mat, tangents=[[1, 0, 0, w]] * 4)]))
        values[w] = rgb(r.render(scene_of(renderer.load(g.save(tmp_path / f"t{w}.glb")), light), camera()), 32, 32)[0]
    decoded = texel / 255.0 * 2 - 1
    decoded /= np.linalg.norm(decoded)
    l = np.array([0.0, 1.0, 1.0]) / math.sqrt(2)
    for w, normal in ((1.0, decoded), (-1.0, decoded * [1, -1, 1])):
        want = 0.8 * brdf_pi(normal, l, EYE - world_of(32, 32), (1, 1, 1), 0, 1)[0] * (normal @ l)
        assert values[w] == pytest.approx(want, abs=2 / 255), w
    assert values[1.0] > values[-1.0] + 0.2


def test_normal_map_without_tangents_uses_the_texture_coordinates_frame(make_renderer):
    """A Python-built mesh without tangents: the frame comes from screen derivatives."""
    tilt = np.array([0.5, 0.0, math.sqrt(0.75)])
    texel = np.round((tilt + 1) / 2 * 255).astype(np.uint8)
    decoded = texel / 255.0 * 2 - 1
    decoded /= np.linalg.norm(decoded)
    normal_map = renderer.Texture(np.tile(texel, (4, 4, 1)), filter="nearest")
    m = PbrMaterial(base_color=(1, 1, 1), metallic=0, roughness=1, normal_texture=normal_map)
    light = DirectionalLight((1.0, 0.0, 1.0), (0.8, 0.8, 0.8))
    scene = Scene()
    scene.add(shapes.plane(4, 4), material=m)
    scene.add(light)
    got = rgb(make_renderer(W, H).render(scene, camera()), 32, 32)
    l = np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    want = 0.8 * brdf_pi(decoded, l, EYE - world_of(32, 32), (1, 1, 1), 0, 1) * (decoded @ l)
    assert got == pytest.approx(want, abs=3 / 255)


def test_mask_cuts_exactly_at_the_cutoff(make_renderer, tmp_path):
    # texel alphas around the cutoff 0.5: 127/255 = 0.498 is cut, 128/255 = 0.502 kept
    alphas = [0, 60, 126, 127, 128, 129, 200, 255]
    pixels = np.zeros((1, 8, 4), np.uint8)
    pixels[0, :, 1] = 255
    pixels[0, :, 3] = alphas
    g = Gltf()
    p, n, uv, idx = quad(1.0)
    tex = g.texture(pixels, sampler={"magFilter": 9728, "minFilter": 9728})
    mat = g.material(base_color_texture=tex, metallic=0.0, roughness=1.0, alphaMode="MASK", alphaCutoff=0.5,
                     emissiveFactor=[1, 1, 1])
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, mat)]))
    node = renderer.load(g.save(tmp_path / "mask.glb"))
    image = make_renderer(W, H, samples=1).render(scene_of(node, background=(0, 0, 1)), camera())
    row = image[32, 4::8]  # each texel covers 8 columns; sample their middles
    drawn = [bool(px[0] > 128) for px in row]  # white where drawn, blue background
    assert drawn == [a >= 128 for a in alphas]
    assert (row[np.array(drawn)][:, 3] == 255).all()  # kept fragments are opaque
    # and a base colour alpha of exactly the cutoff is kept (alpha >= cutoff), a hair below it is not
    for alpha, kept in ((0.5, True), (0.4999, False)):
        m = PbrMaterial(base_color=(0, 1, 0, alpha), alpha_mode="mask", alpha_cutoff=0.5, emissive=(1, 1, 1))
        scene = Scene(background=(0, 0, 1))
        scene.add(shapes.plane(4, 4), material=m)
        assert (make_renderer(8, 8, samples=1).render(scene, camera())[4, 4, 0] > 128) == kept, alpha


def test_opaque_ignores_alpha(make_renderer, tmp_path):
    node = renderer.load(quad_file(tmp_path, base_color=[0, 0, 0, 0.2], emissiveFactor=[1, 1, 1]))
    image = make_renderer(W, H).render(scene_of(node, background=(0, 0, 0, 0)), camera())
    assert image[32, 32].tolist() == [255, 255, 255, 255]


def blend_quad(tmp_path, name="blend.glb", grey=0.5, alpha=0.5, z=0.0, size=2.0):
    g = Gltf()
    p, n, uv, idx = quad(size)
    mat = g.material(base_color=[0, 0, 0, alpha], metallic=0.0, roughness=1.0, alphaMode="BLEND",
                     emissiveFactor=list(np.broadcast_to(grey, 3).astype(float)))
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, mat)]), translation=(0, 0, z))
    return renderer.load(g.save(tmp_path / name))


def test_blend_over_black_and_white_gives_the_blend_equation(make_renderer, tmp_path):
    node = blend_quad(tmp_path)
    r = make_renderer(W, H)
    for background in (0.0, 1.0):
        image = r.render(scene_of(node, background=(background,) * 3), camera())
        want = 0.5 * 0.5 + background * (1 - 0.5)  # c_src a_src + c_dst (1 - a_src)
        assert rgb(image, 32, 32) == pytest.approx([want] * 3, abs=1 / 255)
        assert image[32, 32, 3] == 255


def test_blended_objects_are_sorted_back_to_front_after_opaque_ones(make_renderer, tmp_path):
    red = blend_quad(tmp_path, "red.glb", grey=(1, 0, 0), z=0.0)
    blue = blend_quad(tmp_path, "blue.glb", grey=(0, 0, 1), z=1.0)  # nearer the eye
    wall = Scene().add(shapes.plane(4, 4), material=Material(ambient=(0, 0, 0), emission=(0, 1, 0)),
                       matrix=T.translate(0, 0, -1))
    r = make_renderer(W, H)
    for order in ((red, blue, wall), (blue, wall, red), (wall, blue, red)):
        image = r.render(scene_of(*order), camera())
        # blue over (red over green): r = 0.5 * 0.5, g = 0.25, b = 0.5
        assert rgb(image, 32, 32) == pytest.approx([0.25, 0.25, 0.5], abs=1 / 255), [n.name for n in order]


def test_transparent_background_gives_coverage_as_straight_alpha(make_renderer, tmp_path):
    r = make_renderer(W, H, samples=4)
    half = blend_quad(tmp_path, grey=(0.2, 0.4, 0.8), alpha=0.5)
    image = r.render(scene_of(half, background=(1, 1, 1, 0)), camera())
    assert image[32, 32, 3] == pytest.approx(128, abs=1)
    assert rgb(image, 32, 32) == pytest.approx([0.2, 0.4, 0.8], abs=1.5 / 255)  # straight, not premultiplied
    # an opaque course-material object: alpha 255 inside, 0 outside, partial at its antialiased edge
    scene = Scene(background=(1, 1, 1, 0))
    scene.add(shapes.plane(1, 1), material=Material(ambient=(0, 0, 0), emission=(1, 0, 0)))
    image = r.render(scene, camera())
    alpha = image[:, :, 3]
    assert alpha[32, 32] == 255 and alpha[2, 2] == 0 and image[2, 2, :3].tolist() == [255, 255, 255]
    edge = alpha[32, 15:18]  # the quad's left edge at x = -0.5 falls on column 16's left boundary ...
    assert set(np.unique(alpha)) <= set(range(256)) and alpha.sum() == pytest.approx(255 * 32 * 32, rel=0.01)
    assert (image[alpha == 255][:, :3] == [255, 0, 0]).all() and edge[-1] == 255


def test_cli_writes_rgba_only_for_a_transparent_background(tmp_path, gl_available):
    from renderer.cli import main

    cam = "size 16 16\ncamera 0 0 5 0 0 0 0 1 0 45\nambient 0 0 0\nemission 1 0 0\n"
    (tmp_path / "opaque.txt").write_text(cam + "sphere 0 0 0 0.5\n")
    (tmp_path / "clear.txt").write_text(cam + "background 0 0 0 0\nsphere 0 0 0 0.5\n")
    for name, mode in (("opaque", "RGB"), ("clear", "RGBA")):
        assert main(["render", str(tmp_path / f"{name}.txt"), "-o", str(tmp_path / f"{name}.png")]) == 0
        with Image.open(tmp_path / f"{name}.png") as im:
            assert im.mode == mode
            pixels = np.asarray(im)
        if mode == "RGBA":
            assert pixels[0, 0, 3] == 0 and pixels[8, 8].tolist() == [255, 0, 0, 255]


def test_two_parts_of_one_file_render_in_their_own_colours(make_renderer, tmp_path):
    g = Gltf()
    p, n, uv, idx = quad(0.4)
    a = g.material(base_color=[0.9, 0.1, 0.1, 1], metallic=0.0, roughness=1.0)
    b = g.material(base_color=[0.1, 0.1, 0.9, 1], metallic=0.0, roughness=1.0)
    parent = g.node(name="parent", rotation=(0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)),
                    children=[g.node(root=False, mesh=g.mesh([g.primitive(p, n, uv, idx, b)]), translation=(0.5, 0, 0))])
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, a)]), translation=(-0.5, -0.5, 0))
    (tmp_path / "s.txt").write_text("camera 0 0 4 0 0 0 0 1 0 45\nambient 0 0 0\ndirectional 0 0 1 1 1 1\n"
                                    "mesh parts.glb\n")
    g.save(tmp_path / "parts.glb")
    del parent
    scene = renderer.load_scene(tmp_path / "s.txt")
    cam = camera()
    image = make_renderer(W, H).render(scene, cam)

    def at(x, y):
        win = T.project(np.array([x, y, 0.0]), np.eye(4), cam.view, cam.projection_matrix(1.0), (0, 0, W, H)).window
        return rgb(image, int(H - win[1]), int(win[0]))

    lit = lambda base: brdf_pi(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), base, 0, 1)
    # the red part where its node puts it; the blue one turned 90 degrees about z by its parent: (0.5, 0) -> (0, 0.5)
    assert at(-0.5, -0.5) == pytest.approx(lit((0.9, 0.1, 0.1)), abs=3 / 255)
    assert at(0.0, 0.5) == pytest.approx(lit((0.1, 0.1, 0.9)), abs=3 / 255)
    assert at(0.5, 0.0) == pytest.approx([0, 0, 0], abs=1 / 255)  # where the child would be without its parent


def test_vertex_colours_multiply_base_colour_and_emissive_texture(make_renderer):
    mesh = renderer.Mesh(shapes.plane(4, 4).positions, shapes.plane(4, 4).normals, shapes.plane(4, 4).texcoords,
                         colors=np.tile([0.5, 1.0, 1.0, 1.0], (len(shapes.plane(4, 4).positions), 1)),
                         indices=shapes.plane(4, 4).indices)
    emissive = renderer.Texture(np.full((2, 2, 3), 255, np.uint8), srgb=True)
    m = PbrMaterial(base_color=(0.8, 0.8, 0.8), metallic=0.0, roughness=1.0, ambient=(1, 1, 1),
                    emissive=(0.1, 0.0, 0.0), emissive_texture=emissive)
    scene = Scene()
    scene.add(mesh, material=m)
    got = rgb(make_renderer(W, H).render(scene, camera()), 32, 32)
    assert got == pytest.approx([0.8 * 0.5 + 0.1, 0.8, 0.8], abs=1.5 / 255)  # ambient x base x colour + emissive
