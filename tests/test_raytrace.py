"""The ray tracer (``method="raytrace"``, ``renderer render --method``): the
course's grader images, and scenes whose shadows and reflections follow from
the geometry in a few lines of numpy (analytic outlines, mirror images by
unfolding), plus the BVH and buffers it is built on."""

from __future__ import annotations

import io
import math
from dataclasses import replace
import re

import numpy as np
import pytest
from PIL import Image, JpegImagePlugin

from renderer import Camera, DirectionalLight, Material, Mesh, PointLight, Scene, Texture, checkerboard, shapes
from renderer.errors import ArgumentError
from renderer.loaders.scene_file import parse_scene
from renderer.scene.analytic import Sphere
from renderer.scene.bvh import build_bvh

from conftest import course_scene


def within(a, b, levels):
    return np.abs(a[:, :, :3].astype(int) - b[:, :, :3].astype(int)).max(axis=2) <= levels


def trace_file(path, method="raytrace"):
    """The course's file at ``path`` (loaded once for the session), traced."""
    from renderer.render.offscreen import OffscreenRenderer

    scene = course_scene(path)
    w, h = scene.size or (640, 480)
    with OffscreenRenderer(w, h, samples=1) as r:
        return r.render(scene, method=method)


# The grader's images, outside the watermark: share of pixels within 2 levels,
# measured on llvmpipe (the issue asks for >= 99.9 % each; rasterized they are
# 93.8-99.96 %, scene6 74.7 %).
GRADED = [
    ("scene4-ambient", 0.999),   # 100 % (exactly equal: 100 %)
    ("scene4-diffuse", 0.999),   # 100 %
    ("scene4-emission", 0.999),  # 100 %
    ("scene4-specular", 0.999),  # 99.9996 %
    ("scene5", 0.999),           # 99.9974 % (1000 ellipsoids, two lights)
    ("scene6", 0.999),           # 99.978 % (mirrors, attenuation, a scaled sphere)
    ("scene7", 0.999),           # 99.9956 % (the dragon, 100,000 triangles)
]


@pytest.mark.parametrize("name,share", GRADED)
def test_ray_traced_hw3_scenes_match_the_grader_images(shared_dir, gl_available, name, share):
    folder = shared_dir / "hw3" / "reference_watermarked"
    mask = np.asarray(Image.open(folder / "watermark_mask_DERIVED.png").convert("L")) > 0
    ref = np.asarray(Image.open(folder / f"diff_{name}.png").convert("RGB"))
    image = trace_file(shared_dir / "hw3" / "hw3-submissionscenes" / f"{name}.test")
    ok = within(image, ref, 2)[~mask]
    exact = within(image, ref, 0)[~mask]
    print(f"{name}: {ok.mean():.4%} within 2 levels, {exact.mean():.4%} exact, outside the watermark")
    assert ok.mean() >= share
    # exact on 99.96-99.999 %: the grader truncates to 8 bits; rounding instead
    # leaves scene4-ambient 78 % exact (COURSE-NOTES 2.3)
    assert exact.mean() >= 0.999


# The official JPEGs of scenes 1-3: our image compressed with each file's own
# quantization tables and chroma subsampling, against the file. Measured on llvmpipe
# (within 2 / within 4 levels): scene1 98.2 / 99.2 %, scene2 80.3 / 96.7 %, scene3
# 93.3 / 96.4 %. The JPEGs were made from rounded colours and we truncate, as the
# grader does: that one level, requantized, is most of scene2's and scene3's
# difference (they are flat ambient colours). Uncompressed, within 8 levels: 98.7,
# 94.9, 94.3 %.
JPEGS = [("scene1", "scene1-camera4.jpg", 0.98), ("scene2", "scene2-camera1.jpg", 0.96),
         ("scene3", "scene3.jpg", 0.96)]


@pytest.mark.parametrize("name,reference,share", JPEGS)
def test_ray_traced_testscenes_match_the_official_jpegs(shared_dir, gl_available, name, reference, share):
    jpeg = Image.open(shared_dir / "hw3" / "testscenes" / reference)
    ref = np.asarray(jpeg.convert("RGB"))
    image = trace_file(shared_dir / "hw3" / "testscenes" / f"{name}.test")[:, :, :3]
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, "JPEG", qtables=jpeg.quantization, subsampling=JpegImagePlugin.get_sampling(jpeg))
    ours = np.asarray(Image.open(buf).convert("RGB"))
    ok2, ok4 = within(ours, ref, 2).mean(), within(ours, ref, 4).mean()
    print(f"{name}: {ok2:.4%} within 2, {ok4:.4%} within 4 levels of {reference} (ours JPEG-compressed alike)")
    assert ok4 >= share


# --------------------------------------------------------------------------------------
# A sphere's shadow on a plane, from a point light: a plane point is dark exactly where
# the segment to the light passes through the sphere.

def test_a_spheres_shadow_on_a_plane_has_the_analytic_outline(make_renderer):
    w, h = 160, 120
    centre, radius, light = np.array([0.3, 0.2, 1.0]), 0.5, np.array([-1.0, 0.5, 3.0])
    floor = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.8))
    scene = Scene()
    scene.add(Mesh([(-6, -6, 0), (6, -6, 0), (6, 6, 0), (-6, 6, 0)], indices=[0, 1, 2, 0, 2, 3]), material=floor)
    scene.add(shapes.sphere(radius), matrix=np.array([[1, 0, 0, centre[0]], [0, 1, 0, centre[1]], [0, 0, 1, centre[2]],
                                                       [0, 0, 0, 1]], float),
              material=Material(ambient=(0, 0, 0), emission=(0, 0, 1)))
    scene.add(PointLight(position=tuple(light), color=(1, 1, 1)))
    eye = np.array([2.5, -3.0, 4.0])
    camera = Camera.perspective(50).look_at(eye, (0.5, 0.5, 0.0), (0, 0, 1))
    image = make_renderer(w, h).render(scene, camera, method="raytrace")[:, :, :3].astype(int)

    # the camera rays of the pixel centres, in numpy, and where they meet the plane z = 0
    view = camera.view
    u, v, back = view[0, :3], view[1, :3], view[2, :3]
    t = math.tan(math.radians(50) / 2)
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    d = (t * w / h * (jj - w / 2) / (w / 2))[..., None] * u + (t * (h / 2 - ii) / (h / 2))[..., None] * v - back
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    s = -eye[2] / d[..., 2]
    x = eye + s[..., None] * d
    # ... which the sphere hides from the camera
    oc = eye - centre
    bq = (d * oc).sum(-1)
    sees_sphere = bq * bq - ((oc * oc).sum() - radius ** 2) > 0
    # ... and from the light: distance from the centre to the segment x -> light
    seg = light - x
    k = np.clip(((centre - x) * seg).sum(-1) / (seg * seg).sum(-1), 0, 1)
    gap = np.linalg.norm(x + k[..., None] * seg - centre, axis=-1)
    in_shadow = gap < radius
    margin = np.abs(gap - radius) > 0.01  # a hair from the outline, either way is right
    on_floor = (s > 0) & (np.abs(x[..., :2]) < 5.95).all(axis=-1)
    region = on_floor & ~sees_sphere & margin
    dark = image.max(axis=2) <= int(0.1 * 255) + 1  # ambient only
    agree = (dark == in_shadow)[region]
    print(f"shadow outline: {agree.mean():.4%} of {region.sum()} pixels, {in_shadow[region].sum()} in shadow")
    assert in_shadow[region].sum() > 500, "the shadow should be in view"
    assert agree.mean() >= 0.999
    # and the lit floor is the diffuse equation: 0.1 + 0.8 max(N.L, 0) / 1
    lit = region & ~in_shadow
    to_light = light - x[lit]
    n_l = to_light[:, 2] / np.linalg.norm(to_light, axis=1)
    expected = np.floor(255 * np.clip(0.1 + 0.8 * n_l, 0, 1))
    assert np.abs(image[lit][:, 0] - expected).max() <= 1


# --------------------------------------------------------------------------------------
# Two facing mirrors: unfolded, the images of a sphere between them lie on a line at
# x = 2m, each seen after |m| reflections. With maxdepth d, exactly images 1..d show.

def _mirror_scene(maxdepth):
    mirror = Material(ambient=(0, 0, 0), specular=(0.8, 0.8, 0.8))
    scene = Scene(maxdepth=maxdepth)
    for x, order in ((1.0, [0, 1, 2, 0, 2, 3]), (-1.0, [0, 2, 1, 0, 3, 2])):
        quad = [(x, -50, -50), (x, 50, -50), (x, 50, 50), (x, -50, 50)]
        scene.add(Mesh(quad, indices=order), material=mirror)
    scene.add(shapes.sphere(0.1), material=Material(ambient=(0, 0, 0), emission=(1, 0, 0)))
    return scene


@pytest.mark.parametrize("maxdepth", [0, 1, 2])
def test_two_facing_mirrors_show_as_many_reflections_as_maxdepth(make_renderer, maxdepth):
    w, h = 120, 240
    eye = np.array([0.0, 0.0, 1.0])
    camera = Camera.perspective(70).look_at(eye, (1.0, 0.0, 1.0), (0, 0, 1))
    image = make_renderer(w, h).render(_mirror_scene(maxdepth), camera, method="raytrace")[:, :, :3].astype(int)
    red = image[:, :, 0] > 0
    assert not image[:, :, 1:].any()
    proj = camera.projection_matrix(w / h, 0.1, 100)
    found = []
    for m in range(1, 5):
        centre = np.array([2.0 * m, 0.0, 0.0, 1.0])  # the unfolded image of the sphere
        clip = proj @ camera.view @ centre
        col = int((clip[0] / clip[3] + 1) / 2 * w)
        row = int((1 - clip[1] / clip[3]) / 2 * h)
        if red[row, col]:
            found.append(m)
            assert abs(image[row, col, 0] - math.floor(255 * 0.8 ** m)) <= 1, "each reflection weighted by 0.8"
        # its apparent size bounds its red pixels: seen at angle theta below the axis,
        # with angular radius alpha, it reaches tan(theta + alpha) on the image plane
        theta, alpha = math.atan2(1.0, 2.0 * m), math.asin(0.1 / np.linalg.norm(centre[:3] - eye))
        apparent = (math.tan(theta + alpha) - math.tan(theta)) * h / (2 * math.tan(math.radians(35))) + 2
        ys, xs = np.mgrid[0:h, 0:w]
        red[np.hypot(ys - row, xs - col) < apparent] = False
    print(f"maxdepth {maxdepth}: reflections seen {found}")
    assert found == list(range(1, maxdepth + 1))
    assert not red.any(), "red pixels away from every expected image"


# --------------------------------------------------------------------------------------
# Without shadows or mirrors the ray tracer draws what the rasterizer draws.

def test_without_shadows_or_mirrors_ray_tracing_draws_what_the_rasterizer_draws(make_renderer):
    scene = Scene()
    scene.add(shapes.cube(1.0), material=Material(ambient=(0.1, 0.05, 0.0), diffuse=(0.7, 0.5, 0.3)),
              matrix=np.array([[0.8, -0.6, 0, 0], [0.6, 0.8, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    scene.add(PointLight(position=(2, 3, 4), color=(1, 1, 1), attenuation=(1, 0.1, 0)))
    scene.add(DirectionalLight(direction=(-1, 0.5, 1), color=(0.3, 0.3, 0.3)))
    camera = Camera.perspective(40).look_at((2, 2.5, 3), (0, 0, 0), (0, 1, 0))
    r = make_renderer(128, 96)
    raster = r.render(scene, camera).astype(int)
    traced = r.render(scene, camera, method="raytrace").astype(int)
    drawn = raster[:, :, :3].max(axis=2) > 0
    inner = drawn.copy()  # away from the silhouette, where pixel centres may fall either side
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inner &= np.roll(np.roll(drawn, dy, 0), dx, 1)
    # the rasterizer rounds and the ray tracer truncates (as the course's grader): 1 level
    assert np.abs(raster - traced)[inner].max() <= 1
    assert ((traced[:, :, :3].max(axis=2) > 0) == drawn).mean() > 0.99


# --------------------------------------------------------------------------------------

def test_hw3_spheres_carry_the_analytic_sphere_for_the_ray_tracer():
    scene = parse_scene("size 8 8\ncamera 0 0 5 0 0 0 0 1 0 45\npushTransform\nscale 2 1 1\n"
                        "sphere 1 0 0 0.5\npopTransform\n")
    (d,), _, _ = scene.collect()
    assert d.mesh.analytic == Sphere((0, 0, 0), 0.5)
    assert len(d.mesh.triangles()) > 100  # the rasterizer still draws the mesh
    assert np.allclose(d.world @ [0, 0, 0, 1], [2, 0, 0, 1])  # centre under the transform
    with pytest.raises(ArgumentError, match="radius"):
        Sphere((0, 0, 0), -1)
    with pytest.raises(TypeError, match="analytic"):
        Mesh([(0, 0, 0)] * 3, analytic="sphere")


def test_the_buffers_hold_ellipsoids_and_world_space_triangles():
    from renderer.render.raytrace.buffers import ELLIPSOID, TRIANGLE, scene_buffers

    scene = parse_scene("size 8 8\ncamera 0 0 5 0 0 0 0 1 0 45\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                        "translate 0 0 -1\ntri 0 1 2\nscale 2 1 1\nsphere 1 0 0 0.5\n")
    b = scene_buffers(scene.collect()[0])
    kinds = b.primitives[:, 3, 0].view(np.int32)
    assert sorted(kinds.tolist()) == [TRIANGLE, ELLIPSOID]
    tri = b.primitives[kinds == TRIANGLE][0]
    assert np.allclose(tri[0, :3], [0, 0, -1]) and np.allclose(tri[1, :3], [1, 0, 0]) and np.allclose(tri[2, :3], [0, 1, 0])
    ell = b.primitives[kinds == ELLIPSOID][0]
    a, centre = ell[:3, :3].astype(float), ell[:3, 3].astype(float)
    assert np.allclose(centre, [2, 0, -1])  # translate, then scale x2 of the point (1, 0, 0)
    for p in ([3, 0, -1], [2, 0.5, -1], [2, 0, -0.5]):  # the ellipsoid's ends: semi-axes 1, 0.5, 0.5
        assert np.isclose(np.linalg.norm(a @ (np.array(p) - centre)), 1.0)


def test_the_bvh_bounds_every_primitive_once():
    rng = np.random.default_rng(7)
    c = rng.normal(size=(5000, 3)) * [10, 1, 3]
    lo, hi = c - rng.random((5000, 3)), c + rng.random((5000, 3))
    b = build_bvh(lo, hi, leaf_size=4)
    assert sorted(b.order.tolist()) == list(range(5000))
    leaf = b.left < 0
    assert b.count[leaf].min() >= 1 and b.count[leaf].max() <= 4 and (b.count[~leaf] == 0).all()
    for node in np.nonzero(leaf)[0]:
        p = b.order[b.first[node]:b.first[node] + b.count[node]]
        assert (lo[p] >= b.lo[node]).all() and (hi[p] <= b.hi[node]).all()
    inner = np.nonzero(~leaf)[0]
    for child in (b.left[inner], b.left[inner] + 1):
        assert (b.lo[child] >= b.lo[inner]).all() and (b.hi[child] <= b.hi[inner]).all()
    assert b.count[leaf].sum() == 5000
    again = build_bvh(lo, hi, leaf_size=4)
    assert np.array_equal(again.order, b.order)  # the same tree every time
    with pytest.raises(ArgumentError):
        build_bvh(np.zeros((0, 3)), np.zeros((0, 3)))


def test_illumination_codes_are_the_shaders():
    from renderer.gl.programs import shader_root
    from renderer.scene.material import ILLUMINATIONS

    text = (shader_root() / "include" / "material.glsl").read_text()
    for k, name in enumerate(ILLUMINATIONS):
        symbol = "ILLUMINATION_" + name.upper().replace("-", "_")
        assert re.search(rf"#define {symbol} {k}\b", text), symbol


def test_method_is_checked_and_auto_follows_the_dialect(make_renderer):
    from renderer.render.raytrace.tracer import resolve_method

    hw3 = parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nsphere 0 0 0 1\n")
    hw2 = parse_scene("camera 0 0 5 0 0 0 0 1 0 45\nsphere 1\n")
    assert (hw3.dialect, hw2.dialect) == ("hw3", "hw2")
    assert resolve_method("auto", hw3) == "raytrace" and resolve_method("auto", hw2) == "raster"
    assert resolve_method("auto", Scene()) == "raster"
    # a GL without compute shaders (before 4.3) rasterizes what auto would ray-trace
    assert resolve_method("auto", hw3, gl_version=410) == "raster"
    assert resolve_method("raytrace", hw3, gl_version=410) == "raytrace"  # and says so when asked
    # the ray tracer draws no face normals: auto rasterizes an HW3 scene that has them, and keeps
    # it; asked for by name, the ray tracer refuses it, naming the feature and the node
    ball = hw3.collect()[0][0]
    ball.node.material = replace(ball.material, face_normals=True)
    assert resolve_method("auto", hw3) == "raster"
    with pytest.raises(ArgumentError, match=r"material face_normals \(node #0\)"):
        resolve_method("raytrace", hw3)
    with pytest.raises(ArgumentError, match="method"):
        make_renderer(8, 8).render(hw3, method="pathtrace")


def test_a_trace_goes_tile_by_tile_stops_between_tiles_and_repeats_exactly(make_renderer):
    scene = _mirror_scene(2)
    camera = Camera.perspective(70).look_at((0, 0, 1), (1, 0, 1), (0, 0, 1))
    r = make_renderer(200, 150)
    seen = []
    first = r.render(scene, camera, method="raytrace", progress=lambda done, total: seen.append((done, total)))
    assert seen == [(k, 12) for k in range(1, 13)]  # 64-pixel tiles: 4 x 3

    def interrupt(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        r.render(scene, camera, method="raytrace", progress=interrupt)
    assert np.array_equal(r.render(scene, camera, method="raytrace"), first)  # and the renderer goes on


def test_render_cli_ray_traces_hw3_files_by_default(gl_available, tmp_path, capsys):
    from renderer.cli import main

    path = tmp_path / "s.test"
    path.write_text("size 40 30\ncamera 0 0 5 0 0 0 0 1 0 45\npoint 3 0 3 1 1 1\ndiffuse 1 0 0\n"
                    "vertex -3 -3 -1\nvertex 3 -3 -1\nvertex 3 3 -1\nvertex -3 3 -1\ntri 0 1 2\ntri 0 2 3\n"
                    "ambient 0 0 0\ndiffuse 0 0 0\nemission 0 1 0\nsphere 0 0 0 0.5\n")
    images = {}
    for method, extra in (("auto", []), ("raytrace", []), ("raster", ["--no-shadows"]), ("raster", [])):
        out = tmp_path / f"{method}{len(extra)}.png"
        assert main(["render", str(path), "-o", str(out), "--method", method, "--samples", "1", *extra]) == 0
        images[method, len(extra)] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert "ray traced" in capsys.readouterr().out
    assert np.array_equal(images["auto", 0], images["raytrace", 0])
    # the sphere's shadow darkens part of the lit plane: ray traced, and rasterized with the
    # shadow maps an HW3 file gets by default, not rasterized without them
    unshadowed = images["raster", 1][:, :, 0]
    for key in (("raytrace", 0), ("raster", 0)):
        assert (images[key][:, :, 0] < unshadowed - 50).sum() > 20, key
    with pytest.raises(SystemExit):
        main(["render", str(path), "--method", "photon"])


def test_a_scene_with_nothing_to_hit_is_its_background(make_renderer):
    scene = Scene(background=(0.2, 0.4, 0.6))
    scene.add(PointLight(position=(0, 0, 3)))
    camera = Camera.perspective(45, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    r = make_renderer(16, 12)
    image = r.render(scene, camera, method="raytrace")
    assert (image[:, :, :3] == [51, 102, 153]).all()  # int(255 c), as the grader truncates
    # lines are not traced: refused by name, never dropped
    scene.add(Mesh([(0, 0, 0), (1, 0, 0)], mode="lines"), name="axis")
    with pytest.raises(ArgumentError, match="line meshes \\(node 'axis'\\)"):
        r.render(scene, camera, method="raytrace")


def test_vertex_colours_replace_the_diffuse_colour_as_rasterized(make_renderer):
    """A quad with a colour per corner under a directional light: the ray tracer
    interpolates them across each triangle as the rasterizer does."""
    quad = Mesh([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], indices=[0, 1, 2, 0, 2, 3],
                colors=[(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0)])
    scene = Scene()
    scene.add(quad, material=Material(ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5)))
    scene.add(DirectionalLight(direction=(0.2, 0.3, 1.0)))
    camera = Camera.perspective(45).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))
    r = make_renderer(64, 64)
    raster = r.render(scene, camera).astype(int)
    traced = r.render(scene, camera, method="raytrace").astype(int)
    inner = np.zeros(raster.shape[:2], bool)
    inner[20:44, 20:44] = True  # well inside the quad
    assert np.abs(raster - traced)[inner].max() <= 1
    # and not the material's grey (r = g = b): the corners' colours
    rgb = traced[:, :, :3][inner]
    assert ((rgb.max(axis=1) - rgb.min(axis=1)) > 30).mean() > 0.5


def test_the_rasterizer_s_options_rasterize_under_auto_and_refuse_raytrace(make_renderer):
    hw3 = parse_scene("size 16 12\ncamera 0 0 5 0 0 0 0 1 0 45\npoint 0 0 5 1 1 1\ndiffuse 1 0 0\nsphere 0 0 0 1\n")
    r = make_renderer(16, 12)
    with pytest.raises(ArgumentError, match="wireframe"):
        r.render(hw3, method="raytrace", wireframe=True)
    with pytest.raises(ArgumentError, match="outputs"):
        r.render(hw3, method="raytrace", outputs="depth")
    result = r.render(hw3, method="auto", outputs="color,depth")  # rasterized, with its outputs
    assert np.isfinite(result.depth[6, 8]) and result.color[6, 8, 0] > 0


# --------------------------------------------------------------------------------------
# glTF materials: the rasterizer's BRDF, evaluated at the ray's hit.

def pixel_rays(camera, width, height):
    """World-space rays through every pixel centre (top row first), from the
    camera's matrices by hand: the inverse of projection x view at the near and
    far planes."""
    inverse = np.linalg.inv(camera.projection_matrix(width / height) @ camera.view)
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    ndc = np.stack([2.0 * cols / width - 1.0, 1.0 - 2.0 * rows / height], axis=-1)
    ends = []
    for z in (-1.0, 1.0):
        p = np.concatenate([ndc, np.full(ndc.shape[:2] + (1,), z), np.ones(ndc.shape[:2] + (1,))], axis=-1) @ inverse.T
        ends.append(p[..., :3] / p[..., 3:])
    d = ends[1] - ends[0]
    return ends[0], d / np.linalg.norm(d, axis=-1, keepdims=True)


def unit_sphere_hits(origins, directions):
    """The nearer hit of each ray on the unit sphere at the origin: points and a
    mask of the rays that hit."""
    b = np.sum(origins * directions, axis=-1)
    c = np.sum(origins * origins, axis=-1) - 1.0
    disc = b * b - c
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return origins + t[..., None] * directions, disc > 0


def gltf_color(p, n, eye, light, base, metallic, roughness, ambient, emissive):
    """pbr_material.py's equation by hand, for one point light of colour 1 without
    falloff: ambient b + emissive + pi f max(N.L, 0), f glTF's BRDF (appendix B)."""
    v = eye - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    l = light - p
    l /= np.linalg.norm(l, axis=-1, keepdims=True)
    h = (v + l) / np.linalg.norm(v + l, axis=-1, keepdims=True)
    nl = np.sum(n * l, axis=-1, keepdims=True)
    nv = np.maximum(np.sum(n * v, axis=-1, keepdims=True), 1e-4)
    nh = np.maximum(np.sum(n * h, axis=-1, keepdims=True), 0.0)
    x = np.clip(1.0 - np.sum(v * h, axis=-1, keepdims=True), 0.0, 1.0) ** 5
    a2 = max(roughness ** 2, 1e-3) ** 2
    d = a2 / (np.pi * (nh * nh * (a2 - 1.0) + 1.0) ** 2)
    nl0 = np.maximum(nl, 0.0)
    g = nl0 * np.sqrt(nv * nv * (1 - a2) + a2) + nv * np.sqrt(nl0 * nl0 * (1 - a2) + a2)
    vis = np.where(g > 0, 0.5 / np.where(g > 0, g, 1.0), 0.0)
    f_d = 0.04 + 0.96 * x
    f_m = base + (1.0 - base) * x
    f = (1 - metallic) * ((1 - f_d) * base / np.pi + f_d * d * vis) + metallic * f_m * d * vis
    return ambient * base + emissive + np.pi * f * nl0


PBR_EYE = np.array([0.6, 0.8, 3.2])
PBR_LIGHT = np.array([2.0, 3.0, 2.5])


@pytest.mark.parametrize("case", ["dielectric", "metal", "vertex colours"])
def test_a_pbr_sphere_is_ray_traced_with_the_rasterizer_s_brdf(make_renderer, case):
    """A glTF sphere under one point light: at every pixel inside its outline the
    ray tracer gives pbr_material.py's equation at the exact sphere (in numpy:
    glTF's BRDF, ambient times the base colour, emissive; vertex colours
    multiply the base colour) and so does the rasterizer. Rules out the old
    approximation (torrance-sparrow with the base colour's non-metal share as the
    diffuse colour: 26 levels off on the dielectric, more with its mirror ray), vertex
    colours replacing the base colour instead of multiplying it, a missing
    ambient or emissive term, and a mirror ray weighted by F0 (the floor below
    reflected in the sphere)."""
    from renderer import PbrMaterial

    base = np.array([0.8, 0.45, 0.2])
    kwargs = dict(dielectric=dict(metallic=0.0, roughness=0.5), metal=dict(metallic=1.0, roughness=0.4),
                  **{"vertex colours": dict(metallic=0.2, roughness=0.7)})[case]
    material = PbrMaterial(base_color=(*base, 1.0), ambient=(0.1, 0.1, 0.1), emissive=(0.05, 0.0, 0.02), **kwargs)
    ball = shapes.sphere(1.0, 160, 80)
    if case == "vertex colours":  # a colour per vertex from its normal: (0.5 + 0.5 n) on r and b, g = 1
        colors = np.column_stack([0.5 + 0.5 * ball.normals[:, 0], np.ones(len(ball.normals)),
                                  0.5 + 0.5 * ball.normals[:, 2]])
        ball = Mesh(ball.positions, ball.normals, colors=colors, indices=ball.indices, closed=True,
                    analytic=ball.analytic)
    scene = Scene(background=(0, 0, 0))
    scene.add(ball, material=material)
    # a bright floor below, out of the light's way: a mirror ray off the sphere would see it
    floor = Mesh([(-4, -1.5, -4), (-4, -1.5, 4), (4, -1.5, 4), (4, -1.5, -4)], indices=[0, 1, 2, 0, 2, 3])
    scene.add(floor, material=Material(ambient=(0, 0, 0), emission=(0.0, 0.9, 0.0)))
    scene.add(PointLight(position=tuple(PBR_LIGHT), color=(1, 1, 1)))
    camera = Camera.perspective(40, near=0.5, far=20).look_at(tuple(PBR_EYE), (0, 0, 0), (0, 1, 0))
    size = 96
    r = make_renderer(size, size)
    raster = r.render(scene, camera).astype(int)
    traced = r.render(scene, camera, method="raytrace").astype(int)
    assert r.last_method == "raytrace"
    origins, directions = pixel_rays(camera, size, size)
    p, hit = unit_sphere_hits(origins, directions)
    inner = hit.copy()  # away from the outline, where pixel centres may fall either side of the triangles
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inner &= np.roll(np.roll(hit, dy, 0), dx, 1)
    n = p  # the unit sphere's normal
    b = base * (np.stack([0.5 + 0.5 * n[..., 0], np.ones(n.shape[:2]), 0.5 + 0.5 * n[..., 2]], -1)
                if case == "vertex colours" else 1.0)
    expected = np.clip(gltf_color(p, n, PBR_EYE, PBR_LIGHT, b, kwargs["metallic"], kwargs["roughness"],
                                  0.1, np.array([0.05, 0.0, 0.02])), 0.0, 1.0) * 255.0
    # the ray tracer truncates (as the grader), the rasterizer rounds; float32 and the
    # rasterizer's interpolated normals on 160 x 80 quads: within 2 levels
    assert inner.sum() > 2000
    assert np.abs(traced[inner, :3] - np.floor(expected[inner])).max() <= 2, case
    assert np.abs(raster[inner, :3] - np.round(expected[inner])).max() <= 2, case
    assert np.abs(traced - raster)[inner, :3].max() <= 2, case


# --------------------------------------------------------------------------------------
# glTF's alpha modes: cut-outs that no ray hits, blended surfaces that rays go through.

def plane_crossing(origins, directions, z):
    """Where each ray crosses the plane at height z (x, y), and whether ahead of it."""
    t = (z - origins[..., 2]) / directions[..., 2]
    return origins[..., :2] + t[..., None] * directions[..., :2], t > 0


ALPHA_CAMERA = Camera.perspective(60, near=0.5, far=20).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))
TOWARD_LIGHT = np.array([-0.6, 0.0, 1.0])  # the directional light: shadows fall 0.6 to +x per unit of depth


def _alpha_quad(material, colors=None):
    return Mesh([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], indices=[0, 1, 2, 0, 2, 3], colors=colors), material


def _wall(scene, material):
    wall = np.eye(4)
    wall[2, 3] = -1.0
    scene.add(shapes.plane(8.0, 8.0), material=material, matrix=wall, name="wall")


def _labels(size, classify):
    """classify(quad-plane point, wall point) at the pixel centre and at 0.7 px off
    it on either axis: the label, and where all five agree (away from every edge)."""
    from renderer import transforms  # noqa: F401 (the camera's matrices are transforms')

    labels = []
    for dx, dy in ((0, 0), (0.7, 0), (-0.7, 0), (0, 0.7), (0, -0.7)):
        inverse = np.linalg.inv(ALPHA_CAMERA.projection_matrix(1.0) @ ALPHA_CAMERA.view)
        cols, rows = np.meshgrid(np.arange(size) + 0.5 + dx, np.arange(size) + 0.5 + dy)
        ndc = np.stack([2.0 * cols / size - 1.0, 1.0 - 2.0 * rows / size, np.ones((size, size)),
                        np.ones((size, size))], -1)
        far = ndc @ inverse.T
        d = far[..., :3] / far[..., 3:] - np.array([0.0, 0.0, 3.0])
        o = np.broadcast_to(np.array([0.0, 0.0, 3.0]), d.shape)
        (q, _), (w, _) = plane_crossing(o, d, 0.0), plane_crossing(o, d, -1.0)
        labels.append(classify(q, w))
    same = np.all([l == labels[0] for l in labels], axis=0)
    return labels[0], same


def test_an_alpha_mask_cut_out_is_not_there_for_any_ray(make_renderer):
    """A glTF MASK quad at z = 0 whose alpha (vertex alpha, 1 at x = -1, 0 at
    x = 1: (1 - x) / 2) falls below its cutoff 0.3 for x > 0.4, in front of a
    red wall lit by a directional light from the front left. Where the camera
    ray crosses the quad at x <= 0.4 the quad (emissive green) is seen; through
    the cut-out the wall; and the wall is dark exactly where its shadow ray toward
    the light crosses the quad's opaque part (a cut-out lets the light through).
    Expected per pixel from the two plane crossings in numpy. Rules out a mask
    that is ignored (the whole quad seen and casting its shadow) and a cut-out
    that primary rays pass but shadow rays do not."""
    from renderer import PbrMaterial

    alpha = [(1, 1, 1, 1), (1, 1, 1, 0), (1, 1, 1, 0), (1, 1, 1, 1)]
    leaf = PbrMaterial(base_color=(0, 0, 0, 1), emissive=(0, 1, 0), metallic=0.0, roughness=1.0,
                       alpha_mode="mask", alpha_cutoff=0.3)
    scene = Scene(background=(0, 0, 0))
    mesh, material = _alpha_quad(leaf, alpha)
    scene.add(mesh, material=material, name="leaf")
    _wall(scene, Material(diffuse=(1, 0, 0), ambient=(0, 0, 0)))
    scene.add(DirectionalLight(direction=tuple(TOWARD_LIGHT), color=(1, 1, 1)))
    size = 96
    r = make_renderer(size, size)
    traced = r.render(scene, ALPHA_CAMERA, method="raytrace").astype(int)

    def solid(p):  # the quad is there: inside it, and alpha (1 - x) / 2 >= 0.3
        return (np.abs(p[..., 0]) <= 1) & (np.abs(p[..., 1]) <= 1) & ((1 - p[..., 0]) / 2 >= 0.3)

    def classify(q, w):  # 0: the quad, 1: the lit wall, 2: the wall in the quad's shadow
        toward = w + TOWARD_LIGHT[:2] / TOWARD_LIGHT[2]  # the shadow ray's crossing of z = 0
        return np.where(solid(q), 0, np.where(solid(toward), 2, 1))

    label, clear = _labels(size, classify)
    assert all(((label == k) & clear).sum() > 100 for k in (0, 1, 2))
    lit = int(255 * 1 / np.linalg.norm(TOWARD_LIGHT))  # diffuse red, N.L, truncated
    red, green = traced[:, :, 0], traced[:, :, 1]
    quad = (label == 0) & clear
    assert (green[quad] == 255).all() and (red[quad] <= 4).all()  # emissive, plus a 2-level Fresnel lobe
    wall = (label == 1) & clear
    assert (np.abs(red[wall] - lit) <= 1).all() and (green[wall] == 0).all()
    shadow = (label == 2) & clear
    assert (red[shadow] == 0).all() and (green[shadow] == 0).all()
    # through the cut-out the light falls on the wall behind (lit, seen beside the quad's opaque part)
    behind_cut = wall & (np.abs(_labels(size, lambda q, w: q)[0][..., 0] - 0.7) < 0.25)
    assert behind_cut.sum() > 20


def test_a_blended_surface_mixes_its_colour_with_what_is_behind(make_renderer):
    """A glTF BLEND quad of alpha 0.5 (emissive E, base black) before a wall of
    diffuse red under a directional light, and the background: a pixel is
    0.5 E + 0.5 (what is behind), and the wall gets 0.5 of the light where the
    shadow ray passes the quad. Expected per pixel in numpy; the rasterizer
    (no shadows) agrees where no shadow is seen. Over a transparent background
    the colour is E with alpha 0.5. Rules out a blended surface drawn opaque,
    one that shadows fully or not at all, and alpha ignored by the coverage."""
    from renderer import PbrMaterial

    a, emissive = 0.5, np.array([0.2, 0.9, 0.4])
    glass = PbrMaterial(base_color=(0, 0, 0, a), emissive=tuple(emissive), metallic=1.0, roughness=1.0,
                        alpha_mode="blend")
    background = np.array([0.1, 0.2, 0.6])
    diffuse = 0.8
    for transparent in (False, True):
        scene = Scene(background=(*background, 0.0) if transparent else tuple(background))
        mesh, material = _alpha_quad(glass)
        scene.add(mesh, material=material, name="glass", matrix=np.diag([0.45, 0.45, 1.0, 1.0]))
        wall = np.diag([0.9, 0.9, 1.0, 1.0])  # a wall smaller than the view: background around it
        wall[2, 3] = -1.0
        scene.add(shapes.plane(2.0, 2.0), material=Material(diffuse=(diffuse, 0, 0), ambient=(0, 0, 0)), matrix=wall)
        scene.add(DirectionalLight(direction=tuple(TOWARD_LIGHT), color=(1, 1, 1)))
        size = 96
        r = make_renderer(size, size)
        traced = r.render(scene, ALPHA_CAMERA, method="raytrace").astype(int)
        raster = r.render(scene, ALPHA_CAMERA).astype(int)

        def inside(p, half):
            return (np.abs(p[..., 0]) <= half) & (np.abs(p[..., 1]) <= half)

        def classify(q, w):  # bit 0: through the glass; bit 1: the wall is behind; bit 2: in the glass's shadow
            toward = w + TOWARD_LIGHT[:2] / TOWARD_LIGHT[2]
            return inside(q, 0.45) * 1 + inside(w, 0.9) * 2 + (inside(w, 0.9) & inside(toward, 0.45)) * 4

        label, clear = _labels(size, classify)
        n_dot_l = 1 / np.linalg.norm(TOWARD_LIGHT)
        checked = 0
        for k in np.unique(label):
            mask = (label == k) & clear
            if mask.sum() < 30:
                continue
            glass_seen, wall_seen, shaded = bool(k & 1), bool(k & 2), bool(k & 4)
            if wall_seen:
                behind, behind_alpha = np.array([diffuse * n_dot_l * (1 - a if shaded else 1.0), 0, 0]), 1.0
            else:
                behind, behind_alpha = background, 0.0 if transparent else 1.0
            if glass_seen:
                premultiplied = a * emissive + (1 - a) * behind_alpha * behind
                coverage = a + (1 - a) * behind_alpha
            else:
                premultiplied, coverage = behind_alpha * behind, behind_alpha
            colour = premultiplied / coverage if coverage > 0 else background
            expected = np.floor(colour * 255.0)
            assert np.abs(traced[mask, :3] - expected).max() <= 1, (transparent, k, traced[mask, :3][0], expected)
            assert np.abs(traced[mask, 3] - round(coverage * 255)).max() <= 1, (transparent, k)
            if not shaded:  # the rasterizer draws no shadows here
                assert np.abs(raster[mask, :3] - np.round(colour * 255.0)).max() <= 2, (transparent, k)
            checked += 1
        assert checked >= 5


# --------------------------------------------------------------------------------------
# Bezier patches: the triangles the GPU tessellates them into.

DOME_CORNERS = (-1.5, -0.5, 0.5, 1.5)


def _dome_heights():
    """A bump: the four inner control points high, the corners at 0, the rest half way."""
    z = np.full((4, 4), 0.5)
    z[1:3, 1:3] = 1.6
    z[0, 0] = z[0, 3] = z[3, 0] = z[3, 3] = 0.0
    return z


def _dome_file(tessellation="16"):
    lines = ["size 160 120", "camera 0 -3.5 3.5 0 0 0.3 0 0 1 45", "point 1 -1 5 1 1 1", "ambient 0.1 0.1 0.1",
             "diffuse 0.8 0.6 0.3", "specular 0.3 0.3 0.3", "shininess 20"]
    z = _dome_heights()
    lines += [f"vertex {x} {y} {z[j, i]}" for j, y in enumerate(DOME_CORNERS) for i, x in enumerate(DOME_CORNERS)]
    lines += [f"tessellation {tessellation}", "patch " + " ".join(str(k) for k in range(16))]
    return "\n".join(lines) + "\n"


def test_a_bezier_patch_is_ray_traced_as_the_gpu_tessellates_it(make_renderer):
    """A scene file's ``vertex`` lines, ``tessellation 16`` and a ``patch``: the ray
    tracer covers the pixels the rasterizer covers (>= 99 %; measured 100 %) and
    lights them alike (within 2 levels inside; the rasterizer rounds, the ray
    tracer truncates), and at the patch's centre S(1/2, 1/2), evaluated here with
    the Bernstein weights (1, 3, 3, 1) / 8, both give the lighting equation with
    the normal dS/du x dS/dv. Rules out patches traced at another level than the
    rasterizer's (level 4: coverage 99.35 % alike, 18 levels off inside), the
    control net traced as if it were the surface (92.9 %, 87 levels) and averaged
    facet normals instead of bezier.tese's derivatives (7 levels)."""
    from renderer import transforms

    scene = parse_scene(_dome_file())
    r = make_renderer(160, 120)
    raster = r.render(scene, shadows=False).astype(int)
    traced = r.render(scene, method="raytrace").astype(int)
    assert r.last_method == "raytrace"
    covered_r, covered_t = raster[..., :3].max(-1) > 0, traced[..., :3].max(-1) > 0  # ambient: never black
    assert covered_r.sum() > 3000
    assert (covered_r == covered_t).mean() >= 0.99
    inner = covered_r & covered_t
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inner &= np.roll(np.roll(covered_r & covered_t, dy, 0), dx, 1)
    assert np.abs(raster - traced)[inner, :3].max() <= 2
    # the centre of the patch, by hand
    xs = np.array(DOME_CORNERS)
    control = np.stack(np.broadcast_arrays(xs[None, :], xs[:, None], _dome_heights()), -1)  # [v-row, u-col]
    w, dw = np.array([1, 3, 3, 1]) / 8.0, np.array([-3, -3, 3, 3]) / 4.0  # B(1/2) and B'(1/2)
    centre = np.einsum("i,j,ijc->c", w, w, control)
    normal = np.cross(np.einsum("i,j,ijc->c", w, dw, control), np.einsum("i,j,ijc->c", dw, w, control))
    normal /= np.linalg.norm(normal)
    eye, light = np.array([0.0, -3.5, 3.5]), np.array([1.0, -1.0, 5.0])
    to_light = (light - centre) / np.linalg.norm(light - centre)
    to_eye = (eye - centre) / np.linalg.norm(eye - centre)
    half = (to_light + to_eye) / np.linalg.norm(to_light + to_eye)
    colour = (0.1 + np.array([0.8, 0.6, 0.3]) * max(normal @ to_light, 0.0)
              + 0.3 * max(normal @ half, 0.0) ** 20)
    window = transforms.project(centre, np.eye(4), scene.camera.view, scene.camera.projection_matrix(160 / 120, 0.1, 100.0),
                                (0, 0, 160, 120)).window
    col, row = int(window[0]), 120 - 1 - int(window[1])
    assert inner[row, col]
    assert np.abs(traced[row, col, :3] - np.floor(np.clip(colour, 0, 1) * 255)).max() <= 2, (traced[row, col], colour)
    assert np.abs(raster[row, col, :3] - np.round(np.clip(colour, 0, 1) * 255)).max() <= 2, (raster[row, col], colour)


def test_auto_patches_are_traced_at_the_finest_level():
    from renderer.render.raytrace.buffers import scene_buffers
    from renderer.scene.mesh import MAX_TESSELLATION

    for level, expected in (("16", 16), ("auto", MAX_TESSELLATION)):
        b = scene_buffers(parse_scene(_dome_file(level)).collect()[0])
        assert b.triangle_count == 2 * expected * expected


def test_collapsed_patch_edges_get_their_limit_normal_as_on_the_gpu():
    """The teapot's lid knob and bottom close on the z axis (Newell's frame) with
    patch edges collapsed to a point, where dS/du x dS/dv vanishes: there the
    normal is taken a little inside the patch (bezier.tese), which on the axis of
    a surface of revolution is the axis itself. Rules out leaving the zero (or NaN)
    cross product there."""
    from renderer.scene.teapot import teapot_patches, tessellate_as_gpu

    positions, normals, texcoords, triangles = tessellate_as_gpu(teapot_patches(), 8)
    assert np.isfinite(normals).all() and np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    on_axis = np.linalg.norm(positions[:, :2], axis=1) < 1e-9
    top, bottom = on_axis & (positions[:, 2] > 3.1), on_axis & (positions[:, 2] < 1e-9)
    assert top.sum() >= 4 and bottom.sum() >= 4
    assert np.allclose(np.abs(normals[top | bottom, 2]), 1.0, atol=1e-3)
    assert texcoords.shape == (len(positions), 2) and triangles.max() < len(positions)


# --------------------------------------------------------------------------------------
# Unlit course materials: their colour, whatever the lights, shadows and mirrors.

def test_unlit_materials_are_their_colour_under_lights_shadows_and_mirrors(make_renderer):
    """Two unlit quads at z = 0, one with vertex colours linear in x and y (so the
    interpolation over any triangulation is that linear function), one with a
    diffuse colour above 1 (clamped, as mesh.vert does), both with ambient,
    emission and specular that an unlit material ignores, under a directional
    light that a wall off to the side keeps from them, and an emissive ceiling
    behind the camera that a mirror ray would see. Each pixel is its colour,
    worked out from the camera ray's crossing of z = 0 in numpy. Rules out unlit
    materials lit (the lighting equation, or ambient and emission added), shadowed,
    or reflecting, and vertex colours ignored."""
    unlit = dict(unlit=True, ambient=(0.3, 0.3, 0.3), emission=(0.2, 0.2, 0.2), specular=(0.5, 0.5, 0.5),
                 shininess=10)

    def quad(x0, x1, colors=None):
        return Mesh([(x0, -0.8, 0), (x1, -0.8, 0), (x1, 0.8, 0), (x0, 0.8, 0)], indices=[0, 1, 2, 0, 2, 3],
                    colors=colors)

    def ramp(x, y):  # the vertex colours' linear function
        return np.stack([0.5 + 0.25 * x, 0.5 + 0.5 * y, np.full(np.shape(x), 0.3)], -1)

    corners = np.array([(-1.8, -0.8), (-0.2, -0.8), (-0.2, 0.8), (-1.8, 0.8)])
    scene = Scene(background=(0, 0, 0))
    scene.add(quad(-1.8, -0.2, ramp(corners[:, 0], corners[:, 1])), material=Material(diffuse=(1, 1, 1), **unlit))
    scene.add(quad(0.2, 1.8), material=Material(diffuse=(1.5, 0.3, 0.6), **unlit))
    wall = Mesh([(2.5, -3, 0), (2.5, 3, 0), (2.5, 3, 2.5), (2.5, -3, 2.5)], indices=[0, 1, 2, 0, 2, 3])
    scene.add(wall, material=Material(diffuse=(1, 1, 1)))
    ceiling = Mesh([(-9, -9, 5), (9, -9, 5), (9, 9, 5), (-9, 9, 5)], indices=[0, 1, 2, 0, 2, 3])
    scene.add(ceiling, material=Material(ambient=(0, 0, 0), emission=(0.5, 0.5, 0.5)))
    scene.add(DirectionalLight(direction=(1.0, 0.0, 0.3), color=(1, 1, 1)))
    scene.add(PointLight(position=(0, 0, 2), color=(1, 1, 1)))  # unshadowed, and still no effect
    size = 96
    r = make_renderer(size, size)
    traced = r.render(scene, ALPHA_CAMERA, method="raytrace").astype(int)
    raster = r.render(scene, ALPHA_CAMERA).astype(int)

    def classify(q, w):
        x, y = q[..., 0], q[..., 1]
        return np.where(np.abs(y) <= 0.8, np.where((x >= -1.8) & (x <= -0.2), 1, np.where((x >= 0.2) & (x <= 1.8), 2, 0)), 0)

    label, clear = _labels(size, classify)
    origins, directions = pixel_rays(ALPHA_CAMERA, size, size)
    (q, _) = plane_crossing(origins, directions, 0.0)
    expected = np.where((label == 1)[..., None], ramp(q[..., 0], q[..., 1]), np.array([1.0, 0.3, 0.6]))
    for k in (1, 2):
        mask = (label == k) & clear
        assert mask.sum() > 300
        assert np.abs(traced[mask, :3] - np.floor(expected[mask] * 255)).max() <= 1, k
        assert np.abs(raster[mask, :3] - np.round(expected[mask] * 255)).max() <= 1, k


# --------------------------------------------------------------------------------------
# The scene buffers' cache.

def test_a_mesh_replaced_by_one_at_the_same_address_is_traced_anew(make_renderer):
    """Eight frames in a row, each replacing the node's mesh by a new one (on
    alternate sides of the view) made after the old one is gone, so that CPython
    may give it the old one's address: each frame shows the new quad where its
    corners project, and nothing where the old one was. Rules out scene buffers
    keyed by id(mesh) alone (the old mesh freed, the new one took its address
    in every frame and the old geometry was traced again: 8 stale frames of 8)."""
    from renderer import transforms

    scene = Scene(background=(0, 0, 0))
    positions, indices = _quad_arrays(-1.0)
    node = scene.add(Mesh(positions, indices=indices), material=Material(ambient=(0, 0, 0), emission=(1, 1, 1)),
                     name="quad")
    camera = ALPHA_CAMERA
    size = 64
    r = make_renderer(size, size)
    r.render(scene, camera, method="raytrace")

    def pixel(x):  # the image pixel of the world point (x, 0, 0)
        w = transforms.project(np.array([x, 0.0, 0.0]), np.eye(4), camera.view, camera.projection_matrix(1.0),
                               (0, 0, size, size)).window
        return size - 1 - int(w[1]), int(w[0])

    for frame in range(8):
        side = 1.0 if frame % 2 == 0 else -1.0
        positions, indices = _quad_arrays(side)  # made first: the Mesh is the next object of its size
        node.mesh = None  # the old mesh is freed here (nothing else holds it) ...
        node.mesh = Mesh(positions, indices=indices)  # ... and its memory is free for this one
        image = r.render(scene, camera, method="raytrace")
        assert tuple(image[pixel(side)][:3]) == (255, 255, 255), frame
        assert tuple(image[pixel(-side)][:3]) == (0, 0, 0), frame


def _quad_arrays(x):
    """A 0.8-wide quad centred on (x, 0, 0), facing +z: positions and indices."""
    return (np.array([(x - 0.4, -0.4, 0), (x + 0.4, -0.4, 0), (x + 0.4, 0.4, 0), (x - 0.4, 0.4, 0)], np.float32),
            np.array([0, 1, 2, 0, 2, 3]))


# --------------------------------------------------------------------------------------
# The scene's environment: what escaping rays see, and glTF's image-based light.

def _sky(d):
    """The environment's radiance in direction d: smooth, so that sampling it
    anywhere between texels gives the function (0.1 of a level at 64 x 32)."""
    return np.stack([0.5 + 0.4 * d[..., 0], 0.5 + 0.4 * d[..., 1], 0.5 + 0.4 * d[..., 2]], -1)


def test_escaping_rays_see_the_environment_and_gltf_surfaces_its_light(make_renderer):
    """An environment made from a known function of direction (intensity 0.9),
    a glTF sphere and a mirror sphere (course specular 1, nothing else), no
    lights. Background pixels are 0.9 f(d) of their ray (scene/environment.py's
    direction convention, in numpy), ray-traced and rasterized; the mirror
    sphere shows 0.9 f(r) of the reflected ray r (numpy: the hit on the exact
    sphere); the glTF sphere, lit by the environment alone, is the rasterizer's
    (pbr.glsl's environment_light, shared). Rules out escaping rays that see the
    background colour (or black) and a mirrored or transposed direction
    convention, and glTF surfaces without the image-based term. An environment
    that is not the background is seen in the mirror only."""
    from renderer import Environment, PbrMaterial
    from renderer.scene.environment import directions

    d, _ = directions(32, 64)
    scene = Scene(background=(0.0, 0.0, 0.0))
    scene.environment = Environment(_sky(d).astype(np.float32), intensity=0.9)
    glossy = PbrMaterial(base_color=(0.8, 0.6, 0.4), metallic=0.5, roughness=0.5)
    scene.add(shapes.sphere(0.6, 160, 80), material=glossy, matrix=_translate(-0.8, 0, 0))
    mirror = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1))
    scene.add(shapes.sphere(0.6, 24, 12), material=mirror, matrix=_translate(0.8, 0, 0))
    camera = Camera.perspective(70, near=0.5, far=20).look_at((0.3, 0.6, 2.5), (0, 0, 0), (0, 1, 0))
    size = 96
    r = make_renderer(size, size)
    traced = r.render(scene, camera, method="raytrace").astype(int)
    raster = r.render(scene, camera).astype(int)
    origins, rays = pixel_rays(camera, size, size)
    centres = {"glossy": np.array([-0.8, 0, 0]), "mirror": np.array([0.8, 0, 0])}
    hits = {}
    for name, c in centres.items():
        p, hit = unit_sphere_hits((origins - c) / 0.6, rays)
        hits[name] = (p * 0.6 + c, p, hit)

    def inner(mask):
        out = mask.copy()
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                out &= np.roll(np.roll(mask, dy, 0), dx, 1)
        return out

    sky = inner(~hits["glossy"][2] & ~hits["mirror"][2])
    assert sky.sum() > 3000
    expected = np.clip(0.9 * _sky(rays), 0, 1) * 255
    assert np.abs(traced[sky, :3] - np.floor(expected[sky])).max() <= 2
    assert np.abs(raster[sky, :3] - np.round(expected[sky])).max() <= 2
    point, n, on_mirror = hits["mirror"]
    reflected = rays - 2 * np.sum(rays * n, axis=-1, keepdims=True) * n
    # leave out the reflected rays that hit the glossy sphere
    _, sees_glossy = unit_sphere_hits((point - centres["glossy"]) / 0.6, reflected)
    ahead = np.sum((centres["glossy"] - point) * reflected, axis=-1) > 0
    seen = inner(on_mirror & ~(sees_glossy & ahead))
    assert seen.sum() > 300
    expected = np.clip(0.9 * _sky(reflected), 0, 1) * 255
    assert np.abs(traced[seen, :3] - np.floor(expected[seen])).max() <= 3
    glossy_inner = inner(hits["glossy"][2])
    assert glossy_inner.sum() > 300
    assert np.abs(traced[glossy_inner, :3] - raster[glossy_inner, :3]).max() <= 2
    assert traced[glossy_inner, :3].min() > 20, "lit by the environment alone (black without it)"
    # an environment that is not the background: the background colour behind, the image in the mirror
    scene.environment = Environment(_sky(d).astype(np.float32), intensity=0.9, background=False)
    again = r.render(scene, camera, method="raytrace").astype(int)
    assert (again[sky, :3] == 0).all()
    assert np.array_equal(again[seen], traced[seen])


def _translate(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


# --------------------------------------------------------------------------------------
# Course materials' textures.

def _bilinear_clamped(image, s, t):
    """GL's bilinear filter of an image (top row first) at (s, t) in [0, 1] with
    clamp-to-edge addressing; v = 0 is the image's bottom row."""
    h, w = image.shape[:2]
    rows = image[::-1].astype(np.float64) / 255.0
    x, y = s * w - 0.5, t * h - 0.5
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    a, b = (x - i0)[..., None], (y - j0)[..., None]
    i0c, i1c = np.clip(i0, 0, w - 1), np.clip(i0 + 1, 0, w - 1)
    j0c, j1c = np.clip(j0, 0, h - 1), np.clip(j0 + 1, 0, h - 1)
    return ((1 - a) * (1 - b) * rows[j0c, i0c] + a * (1 - b) * rows[j0c, i1c]
            + (1 - a) * b * rows[j1c, i0c] + a * b * rows[j1c, i1c])


def test_course_textures_are_sampled_at_the_hit_s_coordinates(make_renderer):
    """Two textured quads: a lit one (nearest filter, repeat, uv_scale (2, 1.5);
    the texture modulates ambient + emission + diffuse and not the specular) and
    an unlit one (bilinear, mirrored repeat, uv_scale (1.5, 2)). Each pixel's
    texel comes from the camera ray's crossing of the quad, its texture
    coordinates and the wrap and filter formulas in numpy (v = 0 the image's
    bottom row); the rasterizer, which magnifies here (level 0 too), agrees.
    Rules out textures ignored, uv_scale ignored, the image upside down, the
    specular modulated, and mirrored repeat taken as repeat."""
    rng = np.random.default_rng(5)
    image = rng.integers(0, 256, (4, 4, 3), dtype=np.uint8)
    lit = Material(ambient=(0.1, 0.1, 0.1), emission=(0.05, 0.0, 0.0), diffuse=(0.8, 0.8, 0.8),
                   specular=(0.3, 0.3, 0.3), shininess=8, texture=Texture(image, filter="nearest"), uv_scale=(2, 1.5))
    unlit = Material(unlit=True, diffuse=(0.9, 0.8, 0.7), uv_scale=(1.5, 2),
                     texture=Texture(image, filter="linear", wrap="mirrored-repeat"))

    def quad(x0, x1):
        return Mesh([(x0, -0.7, 0), (x1, -0.7, 0), (x1, 0.7, 0), (x0, 0.7, 0)], indices=[0, 1, 2, 0, 2, 3],
                    texcoords=[(0, 0), (1, 0), (1, 1), (0, 1)])

    scene = Scene(background=(0, 0, 0))
    scene.add(quad(-1.7, -0.3), material=lit)
    scene.add(quad(0.3, 1.7), material=unlit)
    toward_light = np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    scene.add(DirectionalLight(direction=tuple(toward_light), color=(1, 1, 1)))
    size = 96
    r = make_renderer(size, size)
    traced = r.render(scene, ALPHA_CAMERA, method="raytrace").astype(int)
    raster = r.render(scene, ALPHA_CAMERA).astype(int)
    eye = np.array([0.0, 0.0, 3.0])

    def texel_of(q):  # (quad, texel column, texel row) of the nearest-filtered quad; -1 elsewhere
        u, v = (q[..., 0] + 1.7) / 1.4, (q[..., 1] + 0.7) / 1.4
        inside = (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
        s, t = np.mod(u * 2, 1.0), np.mod(v * 1.5, 1.0)
        return np.where(inside, np.floor(s * 4) + 4 * np.floor(t * 4), -1)

    label, clear = _labels(size, lambda q, w: texel_of(q))
    origins, rays = pixel_rays(ALPHA_CAMERA, size, size)
    q, _ = plane_crossing(origins, rays, 0.0)
    # the lit quad, nearest, repeat
    mask = (label >= 0) & clear
    assert mask.sum() > 500
    index = np.maximum(label, 0).astype(int)
    col, row_up = index % 4, index // 4
    texel = image[3 - row_up, col] / 255.0  # v = 0: the bottom row
    point = np.concatenate([q, np.zeros(q.shape[:2] + (1,))], -1)
    view = eye - point
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    half = view + toward_light
    half /= np.linalg.norm(half, axis=-1, keepdims=True)
    specular = 0.3 * np.maximum(half[..., 2], 0.0)[..., None] ** 8
    expected = (np.array([0.15, 0.1, 0.1]) + 0.8 * toward_light[2]) * texel + specular
    expected = np.clip(expected, 0, 1) * 255
    assert np.abs(traced[mask, :3] - np.floor(expected[mask])).max() <= 1
    assert np.abs(raster[mask, :3] - np.round(expected[mask])).max() <= 1
    # the unlit quad, bilinear, mirrored repeat
    u, v = (q[..., 0] - 0.3) / 1.4, (q[..., 1] + 0.7) / 1.4
    inside = (u > 0.01) & (u < 0.99) & (v > 0.01) & (v < 0.99)
    fold = lambda x: 1.0 - np.abs(np.mod(x, 2.0) - 1.0)  # noqa: E731
    expected = np.clip(np.array([0.9, 0.8, 0.7]) * _bilinear_clamped(image, fold(u * 1.5), fold(v * 2)), 0, 1) * 255
    assert inside.sum() > 500
    # GL's bilinear weights have 8 bits: within 2 levels
    assert np.abs(traced[inside, :3] - np.floor(expected[inside])).max() <= 2
    assert np.abs(raster[inside, :3] - np.round(expected[inside])).max() <= 2


def test_what_the_ray_tracer_cannot_texture_is_refused_by_name(make_renderer):
    """More distinct material textures than a trace binds, and a render texture
    (drawn before the frames that show it, by the rasterizer only), are refused
    naming the feature and where: never drawn untextured."""
    from renderer import RenderTexture
    from renderer.gl.compute import MAX_TRACED_TEXTURES

    scene = Scene(background=(0, 0, 0))
    for k in range(MAX_TRACED_TEXTURES + 1):
        scene.add(shapes.plane(0.2, 0.2), material=Material(texture=Texture(checkerboard(4, 2))),
                  matrix=_translate(0.25 * k - 1.0, 0, 0))
    r = make_renderer(16, 16)
    with pytest.raises(ArgumentError, match=rf"more than {MAX_TRACED_TEXTURES} material textures \(9\) \(the scene\)"):
        r.render(scene, ALPHA_CAMERA, method="raytrace")
    scene = Scene(background=(0, 0, 0))
    monitor = RenderTexture(ALPHA_CAMERA, 8, 8, scene=Scene(background=(1, 0, 0)))
    scene.add(shapes.plane(1.0, 1.0), material=Material(texture=monitor), name="monitor")
    with pytest.raises(ArgumentError, match=r"render texture.*\(node 'monitor'\)"):
        r.render(scene, ALPHA_CAMERA, method="raytrace")


def test_programs_specialised_to_the_scene_draw_what_the_general_one_draws(make_renderer, monkeypatch):
    """The ray tracer compiles out what a scene lacks (gl/compute.py trace_features:
    primitive kinds, alpha, vertex colours, textures, material kinds, one illumination
    model, spot lights); the same scenes traced by the program with every feature on
    are the same images, bit for bit. Scenes: one of each feature together (a
    mirror-like HW3 sphere, a quad with vertex colours, a textured quad, a BLEND glTF
    quad, an unlit quad, a spot light), and each of its objects alone."""
    from renderer import PbrMaterial, SpotLight
    from renderer.gl import compute

    def quad(x0, x1, y0, y1, z, **extra):
        return Mesh([(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)], indices=[0, 1, 2, 0, 2, 3], **extra)

    image = np.random.default_rng(3).integers(0, 256, (4, 4, 3), dtype=np.uint8)
    objects = [
        (shapes.sphere(0.5), Material(diffuse=(0.5, 0.2, 0.1), specular=(0.5, 0.5, 0.5), shininess=30),
         np.diag([1.0, 1.0, 1.0, 1.0])),
        (quad(-1.5, -0.2, -1.2, 0.0, -0.8, colors=[(1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1), (1, 1, 0, 1)]),
         Material(diffuse=(0.7, 0.7, 0.7), specular=(0.2, 0.2, 0.2), illumination="phong"), np.eye(4)),
        (quad(0.2, 1.5, -1.2, 0.0, -0.8, texcoords=[(0, 0), (1, 0), (1, 1), (0, 1)]),
         Material(diffuse=(0.8, 0.8, 0.8), texture=Texture(image, filter="nearest")), np.eye(4)),
        (quad(-0.6, 0.6, 0.2, 1.2, 0.6),
         PbrMaterial(base_color=(0.2, 0.6, 0.9, 0.5), metallic=0.0, roughness=0.5, alpha_mode="blend"), np.eye(4)),
        (quad(-1.5, 1.5, 1.3, 1.6, -0.5), Material(unlit=True, diffuse=(0.9, 0.5, 0.2)), np.eye(4)),
    ]
    camera = Camera.perspective(50).look_at((0.3, 0.4, 3.5), (0, 0, 0), (0, 1, 0))

    def scene_of(chosen, spot):
        scene = Scene(background=(0.1, 0.1, 0.2))
        for mesh, material, matrix in chosen:
            scene.add(mesh, material=material, matrix=matrix)
        scene.add(PointLight(position=(2, 3, 4), color=(0.8, 0.8, 0.8)))
        if spot:
            scene.add(SpotLight(position=(-2, 2, 3), direction=(0.5, -0.4, -0.8), cutoff=25, color=(0.6, 0.6, 0.6)))
        return scene

    scenes = [scene_of(objects, True)] + [scene_of([o], False) for o in objects]
    r = make_renderer(64, 48)
    specialised = [r.render(s, camera, method="raytrace") for s in scenes]
    monkeypatch.setattr(compute, "trace_features", lambda buffers: {})
    r.close()
    r = make_renderer(64, 48)
    general = [r.render(s, camera, method="raytrace") for s in scenes]
    for a, b in zip(specialised, general):
        assert (a[:, :, :3].max(axis=2) > 30).mean() > 0.05  # something is drawn
        assert np.array_equal(a, b)


def test_trace_features_name_what_the_scene_has():
    from renderer.gl.compute import trace_features
    from renderer.render.frame import setup_frame
    from renderer.render.raytrace.buffers import scene_buffers

    scene = Scene()
    scene.add(shapes.cube(1.0), material=Material(diffuse=(0.5, 0.5, 0.5)))
    f = trace_features(scene_buffers(setup_frame(scene, None, 1.0).drawables))
    assert f == {"TRACE_TRIANGLES": 1, "TRACE_ELLIPSOIDS": 0, "TRACE_ALPHA": 0, "TRACE_COLORS": 0,
                 "TRACE_TEXTURES": 0, "TRACE_COURSE": 1, "TRACE_UNLIT": 0, "TRACE_PBR": 0, "TRACE_MODEL": 1}


@pytest.mark.parametrize("n", [2, 7, 32, 33, 200])
def test_a_nodes_split_is_the_cheapest_by_the_surface_area_heuristic(n):
    """renderer/scene/bvh.py's _best_split against a brute force over the same
    candidates: every position between sorted primitives up to SPLIT_BINS of them,
    the bounds of SPLIT_BINS equal-count bins beyond."""
    from renderer.scene import bvh

    rng = np.random.default_rng(n)
    lo = rng.uniform(-1, 1, (n, 3))
    hi = lo + rng.uniform(0, 0.5, (n, 3))
    lo, hi = lo[np.argsort(lo[:, 0])], hi[np.argsort(lo[:, 0])]
    boxes = np.hstack([lo, -hi]).astype(np.float32)
    split, cost = bvh._best_split(boxes, np.array([10]), np.array([n]))

    def area(a, b):
        e = b.max(axis=0) - a.min(axis=0)
        return e[0] * e[1] + e[1] * e[2] + e[2] * e[0]

    f_lo, f_hi = boxes[:, :3].astype(np.float64), -boxes[:, 3:].astype(np.float64)
    bins = min(n, bvh.SPLIT_BINS)
    candidates = sorted({n * i // bins for i in range(1, bins)})
    costs = {k: area(f_lo[:k], f_hi[:k]) * k + area(f_lo[k:], f_hi[k:]) * (n - k) for k in candidates}
    best = min(costs, key=lambda k: (costs[k], k))
    assert split[0] == 10 + best
    assert cost[0] == pytest.approx(costs[best], rel=1e-5)
