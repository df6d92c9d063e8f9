"""Shadow maps in the rasterizer: against the ray tracer's shadow rays (which
test_raytrace.py holds to analytic outlines and the course's images), against
the analytic outline of a sphere's shadow from a point light (the cube map),
that nothing changes where nothing casts a shadow, and the per-light cache."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from renderer import Camera, DirectionalLight, Material, Mesh, PointLight, Scene, SpotLight, shapes
from renderer import transforms as T
from renderer.errors import ArgumentError, SceneError
from renderer.loaders.scene_file import load_scene, parse_scene

FLOOR = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.8))
BALL = Material(ambient=(0.05, 0.05, 0.1), diffuse=(0.2, 0.3, 0.9))
BOX = Material(ambient=(0.1, 0.05, 0.05), diffuse=(0.9, 0.4, 0.2))


def stage(light) -> Scene:
    """A floor, a sphere and a box on it, one light: shadows on the floor and on
    each other, no specular colour (so no mirror term in the ray tracer)."""
    scene = Scene()
    scene.add(Mesh([(-4, 0, -4), (4, 0, -4), (4, 0, 4), (-4, 0, 4)], indices=[0, 2, 1, 0, 3, 2]), material=FLOOR)
    scene.add(shapes.sphere(0.6, 64, 32), matrix=T.translate(-0.6, 0.9, 0.2), material=BALL)
    scene.add(shapes.cube(0.8), matrix=T.translate(0.9, 0.4, -0.3) @ T.rotate((0, 1, 0), 30), material=BOX)
    scene.add(light)
    return scene


CAMERA = Camera.perspective(45).look_at((1.0, 2.6, 3.2), (0, 0.3, -0.3), (0, 1, 0))


@pytest.mark.parametrize("light", [
    DirectionalLight(direction=(-1.0, 0.6, 0.6), color=(1, 1, 1)),
    SpotLight(position=(-3.0, 2.2, 2.0), direction=(3.0, -2.2, -2.0), cutoff=40, exponent=2, color=(1, 1, 1)),
], ids=["directional", "spot"])
def test_shadow_maps_agree_with_the_ray_traced_shadows(make_renderer, light):
    scene = stage(light)
    r = make_renderer(200, 150)
    traced = r.render(scene, CAMERA, method="raytrace").astype(int)
    mapped = r.render(scene, CAMERA, shadows=True).astype(int)
    plain = r.render(scene, CAMERA, shadows=False).astype(int)

    def agree(image):
        return (np.abs(image - traced)[:, :, :3].max(axis=2) <= 3).mean()

    print(f"{type(light).__name__}: shadow maps agree with the ray tracer on {agree(mapped):.4%} of pixels, "
          f"no shadows on {agree(plain):.4%}")
    assert agree(mapped) >= 0.97
    assert agree(plain) < 0.95, "the shadows should be in view: this comparison must be able to fail"


def test_spheres_shadows_from_a_point_light_have_the_analytic_outlines(make_renderer):
    """The cube map: a point light low over the floor with spheres around it, so
    that their shadows fall through four of the cube's faces (+x, -x, +z, -z) and
    the floor below it is seen through a fifth (-y). A floor point is dark exactly
    where the segment to the light passes through a sphere (numpy, from the
    geometry); the maps' filtered edge is a few texels wide."""
    light = np.array([0.1, 1.0, -0.1])
    spheres = [np.array(c) for c in ((1.3, 0.6, 0.2), (-1.2, 0.5, -0.3), (0.3, 0.55, 1.3), (-0.2, 0.6, -1.25))]
    radius = 0.35
    scene = Scene()
    scene.add(Mesh([(-4, 0, -4), (4, 0, -4), (4, 0, 4), (-4, 0, 4)], indices=[0, 2, 1, 0, 3, 2]), material=FLOOR)
    for c in spheres:
        scene.add(shapes.sphere(radius, 96, 48), matrix=T.translate(*c),
                  material=Material(ambient=(0, 0, 0), emission=(0, 0, 1)))
    scene.add(PointLight(position=tuple(light), color=(1, 1, 1)))
    eye = np.array([0.0, 7.0, 0.5])
    camera = Camera.perspective(60).look_at(eye, (0, 0, 0), (0, 1, 0))
    w, h = 200, 150
    image = make_renderer(w, h).render(scene, camera, shadows=True)[:, :, :3].astype(int)
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    view = camera.view
    t = math.tan(math.radians(30))
    d = ((t * w / h * (2 * jj / w - 1))[..., None] * view[0, :3] + (t * (1 - 2 * ii / h))[..., None] * view[1, :3]
         - view[2, :3])
    s = -eye[1] / d[..., 1]
    x = eye + s[..., None] * d  # the floor point of each pixel centre
    dn = d / np.linalg.norm(d, axis=-1, keepdims=True)
    region = (s > 0) & (np.abs(x[..., [0, 2]]) < 3.9).all(-1)
    in_shadow = np.zeros(region.shape, bool)
    seg = light - x
    for centre in spheres:
        oc = eye - centre
        bq = (dn * oc).sum(-1)
        region &= ~(bq * bq - ((oc * oc).sum() - radius ** 2) > -0.01)  # not where the camera sees the sphere
        k = np.clip(((centre - x) * seg).sum(-1) / (seg * seg).sum(-1), 0, 1)
        gap = np.linalg.norm(x + k[..., None] * seg - centre, axis=-1)
        in_shadow |= gap < radius
        region &= np.abs(gap - radius) > 0.03  # off the outline, where filtering may go either way
    dark = image[:, :, 0] <= int(0.1 * 255) + 2
    agree = (dark == in_shadow)[region]
    print(f"point-light shadow outlines: {agree.mean():.4%} of {region.sum()} pixels, "
          f"{in_shadow[region].sum()} shadowed")
    assert in_shadow[region].sum() > 1000
    assert agree.mean() >= 0.995
    # each sphere's own shadow, through its own face
    for centre in spheres:
        beyond = light + (centre - light) * light[1] / (light[1] - centre[1])  # the centre's shadow on y = 0
        assert dark[region & (np.linalg.norm(x - beyond, axis=-1) < 0.1)].all()


def test_nothing_changes_where_nothing_casts_a_shadow(make_renderer):
    """One convex object and lights from every kind: shadow maps on or off, the
    same image (no acne on lit faces, nothing dark that was lit)."""
    scene = Scene()
    scene.add(shapes.sphere(1.0, 64, 32), material=Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.6, 0.5)))
    scene.add(shapes.cube(0.5), matrix=T.translate(3, 0, 0) @ T.rotate((1, 1, 0), 30), material=BOX)
    scene.add(DirectionalLight(direction=(0.3, 1, 0.6), color=(0.5, 0.5, 0.5)))
    scene.add(PointLight(position=(0, 2.5, 2.5), color=(0.5, 0.5, 0.5)))
    scene.add(SpotLight(position=(1.5, 3, 0), direction=(0, -1, 0), cutoff=60, color=(0.3, 0.3, 0.3)))
    camera = Camera.perspective(40).look_at((1.5, 1.5, 6), (1.5, 0, 0), (0, 1, 0))
    r = make_renderer(160, 120)
    off = r.render(scene, camera).astype(int)
    on = r.render(scene, camera, shadows=True).astype(int)
    lit = off[:, :, :3].max(axis=2) > 0
    diff = np.abs(on - off)[:, :, :3].max(axis=2)
    print(f"shadows on vs off: {(diff <= 1)[lit].mean():.4%} of drawn pixels within 1 level, max {diff.max()}")
    assert (diff <= 1)[lit].mean() >= 0.999


def test_shadow_maps_are_drawn_again_only_for_the_light_that_moved(make_renderer):
    from renderer.render.frame import setup_frame

    scene = stage(DirectionalLight(direction=(-0.6, 1.0, 0.4)))
    scene.add(PointLight(position=(1, 3, 1)))  # a cube: six maps
    r = make_renderer(64, 48)
    frames = r._frames
    with r.ctx:
        first = frames.shadow_maps(setup_frame(scene, CAMERA, 4 / 3), 256)
        again = frames.shadow_maps(setup_frame(scene, CAMERA, 4 / 3), 256)
        scene.nodes[-1].light.position = (1, 3, 1.5)  # the point light moves
        moved = frames.shadow_maps(setup_frame(scene, CAMERA, 4 / 3), 256)
        other_view = frames.shadow_maps(setup_frame(scene, Camera.perspective(30).look_at((5, 5, 5), (0, 0, 0), (0, 1, 0)), 1), 256)
        scene.nodes[1].matrix = T.translate(-0.5, 0.9, 0.2)  # geometry moves: every map
        geometry = frames.shadow_maps(setup_frame(scene, CAMERA, 4 / 3), 256)
    assert (first.drawn, again.drawn, moved.drawn, other_view.drawn, geometry.drawn) == (7, 0, 6, 0, 7)
    assert first.layout.atlas_size == (3 * 256, 3 * 256)


def test_an_hw3_file_rasterized_has_shadows_and_the_command_turns_them_off(shared_dir, gl_available):
    """scene4-diffuse rasterized: with its default shadow maps it matches the
    grader's image on 99.6 % of pixels (without them 93.8 %); `shadows off` in the
    file gives the rasterizer's old image."""
    from renderer.render.offscreen import OffscreenRenderer

    path = shared_dir / "hw3" / "hw3-submissionscenes" / "scene4-diffuse.test"
    folder = shared_dir / "hw3" / "reference_watermarked"
    mask = np.asarray(Image.open(folder / "watermark_mask_DERIVED.png").convert("L")) > 0
    ref = np.asarray(Image.open(folder / "diff_scene4-diffuse.png").convert("RGB")).astype(int)
    scene = load_scene(path)
    off = parse_scene(path.read_text() + "\nshadows off\n")
    assert scene.shadows and not off.shadows
    with OffscreenRenderer(640, 480, samples=1) as r:
        shadowed = r.render(scene)
        plain = r.render(off)
    ok = (np.abs(shadowed[:, :, :3].astype(int) - ref).max(axis=2) <= 2)[~mask].mean()
    ok_plain = (np.abs(plain[:, :, :3].astype(int) - ref).max(axis=2) <= 2)[~mask].mean()
    print(f"scene4-diffuse rasterized: {ok:.4%} with shadow maps, {ok_plain:.4%} without")
    assert ok >= 0.99 and ok_plain < 0.95


def test_the_shadows_command_and_arguments():
    hw2 = parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nsphere 1\n")
    hw3 = parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nsphere 0 0 0 1\n")
    assert (hw2.shadows, hw3.shadows) == (False, True)
    assert parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nshadows on\nsphere 1\n").shadows
    assert not parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nshadows off\nsphere 0 0 0 1\n").shadows
    with pytest.raises(SceneError, match="shadows: expects one of on, off"):
        parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nshadows maybe\n")
    assert Scene(shadows=True).shadows and not Scene().shadows
    with pytest.raises(TypeError, match="shadows"):
        Scene(shadows="yes")
    from renderer.render.offscreen import OffscreenRenderer

    with pytest.raises(ArgumentError, match="shadow_resolution"):
        OffscreenRenderer(8, 8, shadow_resolution=4)


def test_render_cli_shadow_flags(gl_available, tmp_path, capsys):
    from renderer.cli import main

    path = tmp_path / "s.txt"
    path.write_text("size 48 36\ncamera 0 4 4 0 0 0 0 1 0 45\nlight 0.3 1 0.2 0 1 1 1 1\ndiffuse 0.8 0.8 0.8 1\n"
                    "pushTransform\nscale 4 0.1 4\ncube 1\npopTransform\n"
                    "pushTransform\ntranslate 0 1 0\nsphere 0.5\npopTransform\n")  # HW2: no shadows unless asked
    images = {}
    for flags in ([], ["--no-shadows"], ["--shadows"], ["--shadows", "--shadow-resolution", "64"]):
        out = tmp_path / f"o{len(flags)}{flags[-1] if flags else ''}.png"
        assert main(["render", str(path), "-o", str(out), "--samples", "1", "--method", "auto", *flags]) == 0
        images[" ".join(flags)] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert np.array_equal(images[""], images["--no-shadows"])
    for flags in ("--shadows", "--shadows --shadow-resolution 64"):
        darker = images[flags].max(axis=2) < images[""].max(axis=2) - 60
        assert darker.sum() > 15, flags  # the sphere's shadow on the floor
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--shadow-resolution", "4"]) == 2
    assert "shadow_resolution" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_objects_outside_the_view_still_cast_shadows_into_it(make_renderer):
    """The camera's frustum culls what it cannot see, but not from the shadow maps:
    a box out of view (above and behind the camera) shades the floor in view, as
    the ray tracer (which traces every object) shows it."""
    scene = Scene()
    scene.add(Mesh([(-4, 0, -4), (4, 0, -4), (4, 0, 4), (-4, 0, 4)], indices=[0, 2, 1, 0, 3, 2]), material=FLOOR)
    scene.add(shapes.cube(1.0), matrix=T.translate(0, 3.0, 3.0), material=BOX)
    scene.add(DirectionalLight(direction=(0, 1, 0.9), color=(1, 1, 1)))
    camera = Camera.perspective(40, near=0.1, far=20).look_at((0, 2.5, 2.0), (0, 0, -0.5), (0, 1, 0))
    r = make_renderer(120, 90)
    assert r._frames.frame(scene, camera, 120 / 90).skipped == 1, "the box should be out of view"
    traced = r.render(scene, camera, method="raytrace").astype(int)
    mapped = r.render(scene, camera, shadows=True).astype(int)
    plain = r.render(scene, camera, shadows=False).astype(int)
    shadow = traced[:, :, 0] < plain[:, :, 0] - 60
    assert shadow.sum() > 200, "the box's shadow should be in view"
    assert (np.abs(mapped - traced)[:, :, :3].max(axis=2) <= 3).mean() >= 0.97


def test_gltf_materials_are_shadowed_and_ray_traced_like_the_course_s(make_renderer):
    """A PbrMaterial floor under a sphere: the shadow maps darken it where the ray
    tracer's shadow rays do (both evaluate glTF's BRDF, brdf.glsl's pbr_brdf;
    test_raytrace.py compares their colours, this test the shadow's place)."""
    from renderer import PbrMaterial

    scene = stage(DirectionalLight(direction=(-1.0, 0.6, 0.6), color=(1, 1, 1)))
    scene.nodes[0].material = PbrMaterial(base_color=(0.8, 0.8, 0.8), metallic=0.0, roughness=1.0)
    r = make_renderer(200, 150)
    traced = r.render(scene, CAMERA, method="raytrace").astype(int)
    mapped = r.render(scene, CAMERA, shadows=True).astype(int)
    plain = r.render(scene, CAMERA, shadows=False).astype(int)
    floor_lit = plain[:, :, 0] > 60
    shadow_traced = floor_lit & (traced[:, :, 0] < 0.3 * plain[:, :, 0])
    shadow_mapped = floor_lit & (mapped[:, :, 0] < 0.3 * plain[:, :, 0])
    assert shadow_traced.sum() > 500
    assert (shadow_traced == shadow_mapped)[floor_lit].mean() >= 0.97
