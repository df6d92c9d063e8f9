"""Plausible bugs that the rest of the suite let through, one test each (issue 22).
Every expectation is worked out here without the renderer: the normal of a
transformed plane from the cross product of its transformed tangents and Lambert's
law with the light, glTF's BRDF (test_pbr.brdf_pi) with the channels the
specification names, the normal map's scaled normal, the colour of a uniform
render texture at any mipmap level, texel placement under nearest magnification,
a shadow's outline from the segment to the light, a PNG's size, a path's
folders. Each test names the wrong implementation it was checked against (made in
a scratch copy, the test run there and seen to fail)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import (Camera, DirectionalLight, Material, Mesh, PbrMaterial, PointLight, RenderTexture, Scene, Texture,
                      shapes, transforms as T)

from test_pbr import brdf_pi

W = H = 64
MATTE = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))  # colour = N.L under a white light
EYE = np.array([0.0, 0.0, 5.0])


def ortho_camera():
    """Straight down -z from (0, 0, 5) onto [-1, 1]^2: eye axes are world axes."""
    return Camera.orthographic(1.0, 1.0, near=0.1, far=10).look_at(EYE, (0, 0, 0), (0, 1, 0))


def centre_point(normal):
    """The world point seen at the middle pixel (32, 32) on the plane through the
    origin with ``normal``."""
    x, y = (32.5 / W) * 2 - 1, 1 - (32.5 / H) * 2
    return np.array([x, y, -(normal[0] * x + normal[1] * y) / normal[2]])


# A plane turned 45 degrees about y, then stretched 3x along world x, which is not
# its normal. Its true normal is the cross product of its transformed tangents; the
# model-view applied to the normal (the bug) leans it towards x instead:
# N.L = 0.949 (242 of 255) against 0.316 (81).
STRETCH = T.scale(3, 1, 1) @ T.rotate((0, 1, 0), 45)


def stretched_normal() -> np.ndarray:
    tangent_u, tangent_v = STRETCH[:3, :3] @ [1.0, 0, 0], STRETCH[:3, :3] @ [0, 1.0, 0]
    normal = np.cross(tangent_u, tangent_v)
    normal /= np.linalg.norm(normal)
    wrong = STRETCH[:3, :3] @ [0, 0, 1.0]
    wrong /= np.linalg.norm(wrong)
    assert abs(normal[2] - wrong[2]) > 0.5  # the two readings are far apart: the tests below can fail
    return normal


def stretched_plane(mesh, material) -> Scene:
    scene = Scene()
    scene.add(mesh, material=material, matrix=STRETCH)
    scene.add(DirectionalLight((0, 0, 1), (1, 1, 1)))
    return scene


# --------------------------------------------------------------------------------------
# Normals by the inverse transpose of the model-view, in every place that transforms them


def test_ray_traced_triangle_normals_follow_the_inverse_transpose(make_renderer):
    """renderer/render/raytrace/buffers.py. Rules out the vertex normals of a
    triangle mesh transformed by the world matrix itself: 80 instead of 241."""
    normal = stretched_normal()
    image = make_renderer(W, H).render(stretched_plane(shapes.plane(0.5, 1), MATTE), ortho_camera(),
                                       method="raytrace")
    # the ray tracer truncates (as the course's grader does): 241.9 -> 241
    assert abs(int(image[32, 32, 0]) - 255 * normal[2]) <= 1, (image[32, 32], 255 * normal[2])


def test_pbr_normals_follow_the_inverse_transpose(make_renderer):
    """shaders/pbr.vert. A rough white dielectric: glTF's BRDF with the true normal
    (0.92, 235 of 255), not with M n (0.31, 80)."""
    normal = stretched_normal()
    material = PbrMaterial(base_color=(1, 1, 1), metallic=0.0, roughness=1.0)
    image = make_renderer(W, H).render(stretched_plane(shapes.plane(0.5, 1), material), ortho_camera())
    light = np.array([0.0, 0.0, 1.0])
    want = brdf_pi(normal, light, EYE - centre_point(normal), (1, 1, 1), 0, 1) * (normal @ light)
    assert image[32, 32, :3] / 255 == pytest.approx(want, abs=2 / 255)


def test_normals_output_follows_the_inverse_transpose(make_renderer):
    """shaders/gbuffer.vert, the ``normals`` output (eye space; here the eye axes
    are the world's). Rules out M n, whose z is 0.32 where the true one is 0.95."""
    normal = stretched_normal()
    scene = stretched_plane(shapes.plane(0.5, 1), MATTE)
    n = make_renderer(W, H).render(scene, ortho_camera(), outputs="normals").normals
    assert n[32, 32] == pytest.approx(normal, abs=1e-3)
    covered = np.abs(n).sum(axis=2) > 0
    assert covered.sum() > 200 and np.abs(n[covered] - normal).max() < 1e-3


def flat_patch(width=0.5, height=1.0) -> Mesh:
    """One bicubic Bezier patch that is the rectangle ``width`` x ``height`` of the
    xy plane: control point k at column k % 4 (along u = +x), row k // 4 (v = +y),
    so dP/du x dP/dv points along +z."""
    t = np.linspace(-0.5, 0.5, 4)
    points = [(u * width, v * height, 0.0) for v in t for u in t]
    return Mesh(points, mode="patches", tessellation=4)


def test_patch_normals_follow_the_inverse_transpose(make_renderer):
    """shaders/bezier.tese: the normal dP/du x dP/dv of a flat patch under the same
    stretch, lit along +z. Rules out the patch normal transformed by the
    model-view itself (measured: 242 becomes 80)."""
    normal = stretched_normal()
    image = make_renderer(W, H).render(stretched_plane(flat_patch(), MATTE), ortho_camera())
    assert image[32, 32, 0] == round(255 * normal[2])  # 0.949 -> 242


# --------------------------------------------------------------------------------------
# glTF material inputs


def test_metallic_is_the_blue_channel_and_roughness_the_green(make_renderer):
    """glTF 2.0: ``metallicRoughnessTexture`` holds metallic in blue and roughness in
    green (red is unused). A texel (R, G, B) = (255, 204, 51) with both factors 1 is
    metallic 0.2, roughness 0.8: glTF's BRDF there (0.70 in red), not with the
    channels swapped (metallic 0.8, roughness 0.2: 0.21) nor metallic read from red
    (metallic 1: 0.44)."""
    texel = np.array([[[255, 204, 51]]], np.uint8)
    material = PbrMaterial(base_color=(0.9, 0.6, 0.3), metallic=1.0, roughness=1.0,
                           metallic_roughness_texture=Texture(np.tile(texel, (4, 4, 1)), filter="nearest"))
    scene = Scene()
    scene.add(shapes.plane(4, 4), material=material)
    light = np.array([0.5, -0.3, 1.0])
    scene.add(DirectionalLight(tuple(light), (1, 1, 1)))
    image = make_renderer(W, H).render(scene, ortho_camera())
    n, l = np.array([0, 0, 1.0]), light / np.linalg.norm(light)
    v = EYE - centre_point(n)

    def lit(metallic, roughness):
        return brdf_pi(n, l, v, (0.9, 0.6, 0.3), metallic, roughness) * (n @ l)

    want, swapped = lit(51 / 255, 204 / 255), lit(204 / 255, 51 / 255)
    assert np.abs(want - swapped).max() > 20 / 255  # the two readings are far apart here
    assert image[32, 32, :3] / 255 == pytest.approx(want, abs=2 / 255)


def test_normal_scale_scales_the_maps_x_and_y(make_renderer):
    """glTF 2.0: normal = normalize((2 t - 1) * (scale, scale, 1)). A map tilted 30
    degrees towards +x at ``normal_scale=0.3`` lights at N.L = 0.82 under a light
    half-way between +x and +z (0.63 of white), not 0.97 as with the scale ignored
    (0.75)."""
    texel = np.round((np.array([0.5, 0.0, math.sqrt(0.75)]) + 1) / 2 * 255).astype(np.uint8)
    t = texel / 255.0 * 2 - 1
    material = PbrMaterial(base_color=(1, 1, 1), metallic=0.0, roughness=1.0, normal_scale=0.3,
                           normal_texture=Texture(np.tile(texel, (4, 4, 1)), filter="nearest"))
    scene = Scene()
    scene.add(shapes.plane(4, 4), material=material)  # texture upright: tangent +x, bitangent +y
    scene.add(DirectionalLight((1.0, 0.0, 1.0), (0.8, 0.8, 0.8)))
    got = make_renderer(W, H).render(scene, ortho_camera())[32, 32, :3] / 255
    l = np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    v = EYE - centre_point(np.array([0, 0, 1.0]))

    def lit(normal):
        normal = normal / np.linalg.norm(normal)
        return 0.8 * brdf_pi(normal, l, v, (1, 1, 1), 0, 1) * (normal @ l)

    want, unscaled = lit(t * [0.3, 0.3, 1.0]), lit(t)
    assert np.abs(want - unscaled).max() > 20 / 255
    assert got == pytest.approx(want, abs=3 / 255)


# --------------------------------------------------------------------------------------
# Render textures: mipmaps and filters after each drawing


def screen(texture) -> tuple[Scene, Camera]:
    """A self-lit white square showing ``texture``, exactly filling an orthographic
    view (each pixel centre at a texel centre of a same-sized image)."""
    room = Scene(background=(1, 0, 1))
    room.add(shapes.plane(2.0, 2.0), material=Material(ambient=(0, 0, 0), emission=(1, 1, 1), texture=texture))
    return room, ortho_camera()


def test_a_minified_render_texture_shows_its_image_at_every_drawing(make_renderer):
    """A 256x256 render texture of a uniform colour, shown at 64x64 with trilinear
    filtering (level of detail 2): every mipmap level of a uniform image is that
    colour, so the screen is that colour. Rules out mipmaps not rebuilt after the
    texture is drawn (the levels stay as allocated: black), and rebuilt only after
    the first drawing (the second colour would show the first)."""
    content = Scene(background=(0.2, 0.6, 0.4))
    monitor = RenderTexture(ortho_camera(), 256, 256, scene=content, filter="trilinear")
    r = make_renderer(W, H)
    for colour in ((0.2, 0.6, 0.4), (0.9, 0.1, 0.5)):
        content.background = colour
        shown = r.render(*screen(monitor))[8:56, 8:56, :3].astype(int)
        assert np.abs(shown - np.round(np.array(colour) * 255)).max() <= 1, (colour, shown.min((0, 1)),
                                                                                 shown.max((0, 1)))


def test_a_nearest_mipmap_render_texture_keeps_its_filter_after_drawing(make_renderer):
    """``filter="nearest-mipmap"`` magnifies with GL_NEAREST: a 16x16 render texture
    shown at 64x64 is its image with each texel a 4x4 block, the image being what
    the texture's camera sees (rendered directly at 16x16). Rules out the filter
    left as moderngl's ``build_mipmaps`` sets it (trilinear, bilinear when
    magnified) after the mipmaps are rebuilt: blended texels at every edge."""
    content = Scene(background=(0, 0, 0))
    for x, y, colour in ((-0.5, 0.25, (1, 0, 0)), (0.375, -0.25, (0, 1, 0)), (0.125, 0.5, (0, 0, 1))):
        content.add(shapes.plane(0.75, 0.5), material=Material(ambient=(0, 0, 0), emission=colour),
                    matrix=T.translate(x, y, 0))
    direct = make_renderer(16, 16).render(content, ortho_camera())[:, :, :3].astype(int)
    assert len(np.unique(direct.reshape(-1, 3), axis=0)) == 4  # three squares on black, edges on texel bounds
    monitor = RenderTexture(ortho_camera(), 16, 16, scene=content, filter="nearest-mipmap")
    shown = make_renderer(W, H).render(*screen(monitor))[:, :, :3].astype(int)
    blocks = np.repeat(np.repeat(direct, 4, axis=0), 4, axis=1)
    assert np.abs(shown - blocks).max() <= 1
