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


# --------------------------------------------------------------------------------------
# Point-light shadows through the cube's -y face


def test_a_light_above_a_ball_shadows_the_floor_below(make_renderer):
    """A point light above a ball casts its shadow through the cube's -y face (all
    of it within 40 degrees of straight down, so no other face sees it). A floor
    point is dark exactly where its segment to the light passes through the ball
    (numpy, from the geometry), away from the outline, where the maps' filtering
    may go either way. Rules out the +y and -y faces swapped, in the layout of
    renderer/render/shadows.py or in the face choice of shadows.glsl: the floor
    below is then looked up in the map that looks up, which holds nothing, and
    nothing is dark (agreement 95.9 %; the right maps: 100 %, asked: 99.5 %)."""
    light = np.array([0.1, 3.0, -0.1])
    centre, radius = np.array([0.6, 1.5, 0.2]), 0.4
    scene = Scene()
    floor = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.8))
    scene.add(Mesh([(-4, 0, -4), (4, 0, -4), (4, 0, 4), (-4, 0, 4)], indices=[0, 2, 1, 0, 3, 2]), material=floor)
    scene.add(shapes.sphere(radius, 96, 48), matrix=T.translate(*centre),
              material=Material(ambient=(0, 0, 0), emission=(0, 0, 1)))
    scene.add(PointLight(position=tuple(light), color=(1, 1, 1)))
    # the whole shadow is seen from the light within 40 degrees of -y: the -y face alone
    to_centre = centre - light
    assert math.degrees(math.acos(-to_centre[1] / np.linalg.norm(to_centre))
                        + math.asin(radius / np.linalg.norm(to_centre))) < 40
    eye = np.array([-1.5, 5.0, 4.0])
    fovy = 50
    camera = Camera.perspective(fovy).look_at(eye, (0.4, 0, 0), (0, 1, 0))
    w, h = 160, 120
    image = make_renderer(w, h).render(scene, camera, shadows=True)[:, :, :3].astype(int)
    # each pixel centre's ray, and the floor point it meets
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    view = camera.view
    t = math.tan(math.radians(fovy / 2))
    d = ((t * w / h * (2 * jj / w - 1))[..., None] * view[0, :3] + (t * (1 - 2 * ii / h))[..., None] * view[1, :3]
         - view[2, :3])
    s = -eye[1] / d[..., 1]
    x = eye + s[..., None] * d
    dn = d / np.linalg.norm(d, axis=-1, keepdims=True)
    oc = eye - centre
    b = (dn * oc).sum(-1)
    sees_ball = b * b - ((oc * oc).sum() - radius ** 2) > -0.01
    seg = light - x
    k = np.clip(((centre - x) * seg).sum(-1) / (seg * seg).sum(-1), 0, 1)
    gap = np.linalg.norm(x + k[..., None] * seg - centre, axis=-1)
    region = (s > 0) & (np.abs(x[..., [0, 2]]) < 3.9).all(-1) & ~sees_ball & (np.abs(gap - radius) > 0.03)
    in_shadow = gap < radius
    dark = image[:, :, 0] <= int(0.1 * 255) + 2  # the ambient term alone: 26 of 255; lit ones: 127 and more
    assert in_shadow[region].sum() > 300 and (~in_shadow[region]).sum() > 3000
    agree = (dark == in_shadow)[region]
    print(f"-y face: {agree.mean():.4%} of {region.sum()} floor pixels agree, {in_shadow[region].sum()} shadowed; "
          f"lit ones from {image[:, :, 0][region & ~in_shadow].min()}")
    assert agree.mean() >= 0.995, (agree.mean(), (dark & region).sum(), (in_shadow & region).sum())


# --------------------------------------------------------------------------------------
# Batch resume: a finished file of another size is not finished


def test_a_rerun_at_another_size_renders_the_frames_again(gl_available, tmp_path):
    """``renderer batch`` skips a frame whose files are complete, and of the job's
    size: a job rerun at 64x48 over the 80x60 files of an earlier run renders them
    again (PNG and .npy), then skips them at 64x48. Rules out the resume check
    ignoring the size (in the plan, or in png_complete or npy_complete): the 80x60
    files would stay."""
    from PIL import Image

    from renderer.render.batch import render_many
    from conftest import REPO

    def job(size):
        return {"scene": str(REPO / "scenes" / "teapot_room.txt"), "size": list(size), "samples": 1,
                "outputs": ["color", "normals"], "output": str(tmp_path / "frame.png")}

    def sizes():
        with Image.open(tmp_path / "frame.png") as im:
            png = im.size
        npy = np.load(tmp_path / "frame.normals.npy").shape[:2]
        return png, (npy[1], npy[0])

    assert [x.status for x in render_many([job((80, 60))], workers=1)] == ["done"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame.normals.npy", "frame.png"]
    assert sizes() == ((80, 60), (80, 60))
    assert [x.status for x in render_many([job((80, 60))], workers=1)] == ["skipped"]
    assert [x.status for x in render_many([job((64, 48))], workers=1)] == ["done"]
    assert sizes() == ((64, 48), (64, 48))
    assert [x.status for x in render_many([job((64, 48))], workers=1)] == ["skipped"]


def test_a_finished_frame_of_another_size_is_redone_for_each_output(tmp_path):
    """The same, one output at a time (no rendering: the plan alone): an 80x60 PNG
    or .npy where the job asks for 64x48 is to do, whatever the other file is."""
    from PIL import Image

    from renderer.render.batch import plan
    from conftest import REPO

    job = {"scene": str(REPO / "scenes" / "spheres.txt"), "size": [64, 48], "outputs": ["color", "normals"],
           "output": str(tmp_path / "f.png")}
    for png, npy, todo in (((64, 48), (64, 48), []), ((80, 60), (64, 48), ["color"]),
                           ((64, 48), (80, 60), ["normals"]), ((80, 60), (80, 60), ["color", "normals"])):
        Image.new("RGB", png).save(tmp_path / "f.png")
        np.save(tmp_path / "f.normals.npy", np.zeros((npy[1], npy[0], 3), np.float32))
        p = plan([job])
        assert [t["todo"] for t in p.tasks] == ([todo] if todo else []), (png, npy)
        assert [r.status for r in p.finished] == ([] if todo else ["skipped"])


# --------------------------------------------------------------------------------------
# The sandbox: a folder's tree, not every name that starts like it


def test_the_sandbox_does_not_take_a_sibling_folder_with_a_longer_name(tmp_path):
    """A scene in ``X/scenes`` may read ``X/scenes/...`` but not
    ``X/scenes-private/secret.png`` (nor ``X/scenesX``): the roots are folders,
    compared up to a separator. Rules out a prefix check of the strings."""
    from PIL import Image

    from renderer.errors import FileAccessError, SceneError
    from renderer.io.files import ReadPolicy, read_bytes
    from renderer.loaders.scene_file import parse_scene

    for folder in ("scenes", "scenes-private", "scenesX"):
        (tmp_path / folder).mkdir()
        Image.fromarray(np.full((4, 4, 3), 200, np.uint8)).save(tmp_path / folder / "secret.png")
    policy = ReadPolicy.confined([tmp_path / "scenes"])
    assert read_bytes(tmp_path / "scenes" / "secret.png", policy=policy)[:4] == b"\x89PNG"
    for outside in ("scenes-private", "scenesX"):
        with pytest.raises(FileAccessError, match="outside the folders"):
            read_bytes(tmp_path / outside / "secret.png", policy=policy)
        with pytest.raises(FileAccessError, match="outside the folders"):  # also given with a trailing separator
            ReadPolicy.confined([str(tmp_path / "scenes") + "/"]).check(tmp_path / outside / "secret.png")
    # and a scene file's texture, by a relative and by an absolute path
    cam = "camera 0 0 5 0 0 0 0 1 0 45\n"
    scene = str(tmp_path / "scenes" / "s.txt")
    assert parse_scene(cam + "texture secret.png\nsphere 0 0 0 1\n", path=scene, policy=policy).nodes[0].material.texture
    for name in ("../scenes-private/secret.png", str(tmp_path / "scenes-private" / "secret.png")):
        with pytest.raises(SceneError, match="outside the folders"):
            parse_scene(cam + f"texture {name}\nsphere 0 0 0 1\n", path=scene, policy=policy)
