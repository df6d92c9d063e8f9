"""Rendering on real OpenGL, checked against where the pipeline's formulas say
pixels must land (not against snapshots of our own output)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import Camera, DirectionalLight, Material, Mesh, PointLight, Scene, shapes, transforms as T
from renderer.errors import ArgumentError, SizeError

WHITE = Material(ambient=(0, 0, 0), emission=(1, 1, 1))


def lit(image):
    """Mask of pixels that are not background (background is black here)."""
    return image[:, :, :3].max(axis=2) > 0


def ortho_camera(half=1.0):
    return Camera.orthographic(half, half, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))


def test_project_puts_a_point_on_the_pixel_gl_draws(make_renderer):
    w, h = 97, 61  # odd sizes catch off-by-one and aspect mistakes
    r = make_renderer(w, h)
    camera = Camera.perspective(50, near=0.5, far=20).look_at((0.3, 0.7, 4.0), (0.1, 0.0, 0.0), (0.0, 1.0, 0.2))
    model = T.translate(0.2, -0.1, 0.3) @ T.rotate((1, 2, 3), 40)
    for point in [(0.0, 0.0, 0.0), (0.31, 0.42, -0.13), (-0.8, 0.25, 0.5)]:
        scene = Scene()
        scene.add(Mesh([point], mode="points"), material=WHITE, matrix=model)
        image = r.render(scene, camera)
        ys, xs = np.nonzero(lit(image))
        assert len(xs) == 1, f"expected one pixel, got {len(xs)}"
        win = T.project(point, model, camera.view, camera.projection_matrix(w / h), (0, 0, w, h)).window
        # window y counts from the bottom; image rows from the top
        assert (xs[0], ys[0]) == (math.floor(win[0]), h - 1 - math.floor(win[1]))


# Four corners of a rectangle, counter-clockwise from bottom left, inside an
# orthographic view of [-1, 1]^2 on a 64x64 image. The coordinates keep the edges off
# pixel boundaries, where the rasterization rules could go either way.
SQUARE = [(-0.52, -0.47, 0), (0.53, -0.47, 0), (0.53, 0.51, 0), (-0.52, 0.51, 0)]
SQUARE_AREA = 1.05 * 0.98


def pixel(x, y, size=64):
    """Image (row, col) of the world point (x, y) in the orthographic [-1, 1] view."""
    return int((1 - (y + 1) / 2) * size), int((x + 1) / 2 * size)


def on_segment(a, b, t=0.5):
    return pixel(a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)


@pytest.mark.parametrize("mode,segments,triangles", [
    ("points", [], []),
    ("lines", [(0, 1), (2, 3)], []),
    ("line_strip", [(0, 1), (1, 2), (2, 3)], []),
    ("line_loop", [(0, 1), (1, 2), (2, 3), (3, 0)], []),
    ("triangles", [], [(0, 1, 2)]),
    ("triangle_strip", [], [(0, 1, 3), (1, 3, 2)]),
    ("triangle_fan", [], [(0, 1, 2), (0, 2, 3)]),
])
def test_every_primitive_mode_draws_what_it_should(make_renderer, mode, segments, triangles):
    r = make_renderer(64, 64)
    # triangle_strip wants the zig-zag order 0,1,3,2 to cover the square
    order = [0, 1, 3, 2] if mode == "triangle_strip" else [0, 1, 2, 3]
    scene = Scene()
    scene.add(Mesh([SQUARE[i] for i in order], mode=mode), material=WHITE)
    image = lit(r.render(scene, ortho_camera()))
    all_edges = [(0, 1), (1, 2), (2, 3), (3, 0)]
    if mode == "points":
        assert image.sum() == 4
        for x, y, _ in SQUARE:
            row, col = pixel(x, y)
            assert image[row - 1:row + 1, col - 1:col + 1].any()
        return
    if segments:
        for a, b in all_edges:
            drawn = image[on_segment(SQUARE[a], SQUARE[b])] or image[on_segment(SQUARE[a], SQUARE[b], 0.49)]
            assert drawn == ((a, b) in segments), f"edge {a}-{b}"
        assert not image[pixel(0.0, 0.0)], "lines must not fill"
        return
    covered_centre = image[pixel(0.25, -0.25)], image[pixel(-0.25, 0.25)]
    expected = [any(_inside((0.25, -0.25), t) for t in triangles), any(_inside((-0.25, 0.25), t) for t in triangles)]
    assert list(covered_centre) == expected
    area = image.sum() / 64 / 64 * 4  # the view is 2x2 world units
    assert area == pytest.approx(SQUARE_AREA / 2 * len(triangles), rel=0.08)


def _inside(p, tri):
    a, b, c = (np.array(SQUARE[i][:2]) for i in tri)
    p = np.array(p)

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    d = [cross(b - a, p - a), cross(c - b, p - b), cross(a - c, p - c)]
    return all(x > 0 for x in d) or all(x < 0 for x in d)


def test_depth_readback_matches_the_analytic_depth_of_a_plane(make_renderer):
    w, h = 80, 60
    r = make_renderer(w, h)
    camera = Camera.perspective(60, near=0.5, far=50).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))
    # The plane z = -4 - 0.5 x (eye space = world space here), tilted in x.
    normal = np.array([0.5, 0.0, 1.0])
    big = shapes.plane(40, 40)
    tilt = T.translate(0, 0, -4) @ T.rotate((0, 1, 0), math.degrees(math.atan2(normal[0], normal[2])))
    scene = Scene()
    scene.add(big, material=WHITE, matrix=tilt)
    depth = r.render_depth(scene, camera)
    assert depth.dtype == np.float32 and depth.shape == (h, w)
    inv = np.linalg.inv(camera.projection_matrix(w / h))
    for row, col in [(0, 0), (h - 1, w - 1), (h // 2, w // 2), (10, 70), (45, 5)]:
        ndc = np.array([(col + 0.5) / w * 2 - 1, 1 - (row + 0.5) / h * 2, 0.0, 1.0])
        ray = inv @ ndc
        ray = ray[:3] / ray[3]
        # ray t*ray hits the plane n.(p - p0) = 0 with p0 = (0, 0, -4)
        t = np.dot(normal, [0, 0, -4]) / np.dot(normal, ray)
        expected = -(t * ray)[2]
        assert depth[row, col] == pytest.approx(expected, rel=1e-4)


def test_depth_is_inf_where_nothing_is_drawn(make_renderer):
    r = make_renderer(32, 32)
    scene = Scene()
    scene.add(shapes.cube(0.5), material=WHITE)
    depth = r.render_depth(scene, ortho_camera())
    assert np.isinf(depth[0, 0]) and depth[16, 16] == pytest.approx(5 - 0.25, rel=1e-6)


def test_z_buffer_keeps_the_nearest_surface_whatever_the_order(make_renderer):
    r = make_renderer(32, 32)
    near = Material(ambient=(0, 0, 0), emission=(1, 0, 0))
    far = Material(ambient=(0, 0, 0), emission=(0, 1, 0))
    for order in ((near, far), (far, near)):
        scene = Scene()
        for m in order:
            z = 0.5 if m is near else -0.5
            scene.add(shapes.plane(1, 1), material=m, matrix=T.translate(0, 0, z))
        image = r.render(scene, ortho_camera())
        assert tuple(image[16, 16, :3]) == (255, 0, 0)


def test_blinn_phong_on_a_quad_matches_the_equation(make_renderer):
    """A large quad at z = 0 facing the eye, one point light with attenuation and
    one directional light; pixel values computed by hand from the course's equation."""
    w = h = 64
    r = make_renderer(w, h)
    mat = Material(ambient=(0.1, 0.05, 0.0), diffuse=(0.5, 0.4, 0.3), specular=(0.3, 0.3, 0.3),
                   emission=(0.0, 0.02, 0.0), shininess=20)
    point = PointLight((0.3, -0.2, 1.0), (0.9, 0.8, 0.7), attenuation=(0.5, 0.2, 0.3))
    sun = DirectionalLight((0.0, 1.0, 1.0), (0.2, 0.2, 0.4))
    scene = Scene()
    scene.add(shapes.plane(4, 4), material=mat)
    scene.add(point)
    scene.add(sun)
    camera = Camera.orthographic(1, 1, near=0.1, far=10).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))
    image = r.render(scene, camera).astype(float) / 255
    for row, col in [(32, 32), (10, 50), (55, 12), (40, 40)]:
        p = np.array([(col + 0.5) / w * 2 - 1, 1 - (row + 0.5) / h * 2, 0.0])
        eye = np.array([0.0, 0.0, 3.0])
        n = np.array([0.0, 0.0, 1.0])
        v = (eye - p) / np.linalg.norm(eye - p)
        color = np.array(mat.ambient) + mat.emission
        for L, c, att in [
            (np.array(point.position) - p, point.color, None),
            (np.array(sun.direction), sun.color, 1.0),
        ]:
            d = np.linalg.norm(L)
            L = L / d
            if att is None:
                kc, kl, kq = point.attenuation
                att = 1 / (kc + kl * d + kq * d * d)
            hv = (L + v) / np.linalg.norm(L + v)
            color += att * np.array(c) * (np.array(mat.diffuse) * max(n @ L, 0)
                                          + np.array(mat.specular) * max(n @ hv, 0) ** mat.shininess)
        assert image[row, col, :3] == pytest.approx(np.clip(color, 0, 1), abs=1.5 / 255)


def test_lights_are_transformed_by_their_node(make_renderer):
    r = make_renderer(32, 32)
    mat = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    camera = ortho_camera()
    values = []
    for angle in (0, 180):
        scene = Scene()
        scene.add(shapes.plane(4, 4), material=mat)
        # a directional light tilted 60 degrees from the normal; rotating its node by
        # 180 degrees about z must not change N.L, rotating about y by 180 flips it away
        scene.add(DirectionalLight((math.sin(math.radians(60)), 0, 0.5), (1, 1, 1)), matrix=T.rotate((0, 1, 0), angle))
        values.append(r.render(scene, camera)[16, 16, 0])
    assert values[0] == round(255 * 0.5) and values[1] == 0


def test_multisampling_smooths_edges_and_samples_1_does_not(make_renderer):
    scene = Scene()
    scene.add(shapes.plane(1, 1), material=WHITE, matrix=T.rotate((0, 0, 1), 17))
    hard = make_renderer(64, 64, samples=1).render(scene, ortho_camera())[:, :, 0]
    soft = make_renderer(64, 64, samples=4).render(scene, ortho_camera())[:, :, 0]
    assert set(np.unique(hard)) <= {0, 255}
    partial = (soft > 0) & (soft < 255)
    assert partial.sum() > 40


def test_a_mesh_is_uploaded_once_and_shared_by_nodes(make_renderer):
    r = make_renderer(32, 32)
    sphere = shapes.sphere(0.2)
    scene = Scene()
    for x in (-0.5, 0.0, 0.5):
        scene.add(sphere, material=WHITE, matrix=T.translate(x, 0, 0))
    for _ in range(3):
        r.render(scene, ortho_camera())
    assert r._frames.drawer.meshes.uploads == 1
    # a mesh that is dropped has its GL objects released on the next frame
    scene.add(shapes.cube(0.1), material=WHITE)
    r.render(scene, ortho_camera())
    assert len(r._frames.drawer.meshes) == 2
    scene.nodes.pop()
    import gc

    gc.collect()
    r.render(scene, ortho_camera())
    assert len(r._frames.drawer.meshes) == 1


def test_non_uniform_scale_lights_correctly(make_renderer):
    """Normals go through the inverse transpose of the model-view, so a plane keeps
    its true normal under any scale. Rules out transforming normals by the
    model-view itself: that passes where the scale is along the normal (the first
    case) and fails the second, where N.L is 0.949 (242) and M n gives 0.316 (81)."""
    r = make_renderer(64, 64)
    mat = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    scene = Scene()
    scene.add(shapes.plane(1, 1), material=mat, matrix=T.rotate((0, 1, 0), 45) @ T.scale(1, 1, 3))
    scene.add(DirectionalLight((0, 0, 1), (1, 1, 1)))
    image = r.render(scene, ortho_camera())
    # A plane scaled along its own normal keeps its normal: rotate by 45 degrees -> N.L = cos 45
    assert image[32, 32, 0] == round(255 * math.cos(math.radians(45)))

    # The plane tilted 45 degrees about y, then stretched 3x along world x (not its
    # normal). The true normal is the cross product of the transformed tangents;
    # the wrong one, M n, leans towards x instead of away from it.
    model = T.scale(3, 1, 1) @ T.rotate((0, 1, 0), 45)
    scene = Scene()
    scene.add(shapes.plane(0.5, 1), material=mat, matrix=model)
    scene.add(DirectionalLight((0, 0, 1), (1, 1, 1)))
    image = r.render(scene, ortho_camera())
    tangent_u, tangent_v = model[:3, :3] @ [1.0, 0, 0], model[:3, :3] @ [0, 1.0, 0]
    normal = np.cross(tangent_u, tangent_v)
    normal /= np.linalg.norm(normal)
    wrong = model[:3, :3] @ [0, 0, 1.0]
    wrong /= np.linalg.norm(wrong)
    assert abs(normal[2] - wrong[2]) > 0.5  # the two readings are far apart here
    assert image[32, 32, 0] == round(255 * normal[2])  # N.L with L = +z: 0.949 -> 242


def test_camera_from_intrinsics_matches_opencv_projection(make_renderer):
    w, h = 80, 60
    fx, fy, cx, cy = 70.0, 65.0, 37.0, 28.0
    r = make_renderer(w, h)
    cam = Camera.from_intrinsics(fx, fy, cx, cy, w, h)
    X, Y, Z = 0.31, -0.21, 2.0  # an OpenCV camera-space point (y down, z forward)
    u, v = fx * X / Z + cx, fy * Y / Z + cy
    scene = Scene()
    scene.add(Mesh([(X, -Y, -Z)], mode="points"), material=WHITE)
    ys, xs = np.nonzero(lit(r.render(scene, cam)))
    # OpenCV pixel k covers [k - 0.5, k + 0.5)
    assert (xs[0], ys[0]) == (math.floor(u + 0.5), math.floor(v + 0.5))


@pytest.mark.parametrize("size", [(0, 10), (10, -1), (100000, 10)])
def test_impossible_sizes_are_refused(gl_available, size):
    from renderer.render.offscreen import OffscreenRenderer

    with pytest.raises(SizeError):
        OffscreenRenderer(*size)


def test_too_many_samples_is_refused(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    with pytest.raises(SizeError, match="GL_MAX_SAMPLES"):
        OffscreenRenderer(16, 16, samples=1024)


def test_closed_renderer_says_so(make_renderer):
    from renderer.errors import RendererError

    r = make_renderer(8, 8)
    r.close()
    r.close()
    with pytest.raises(RendererError, match="closed"):
        r.render(Scene(), ortho_camera())


@pytest.mark.parametrize("background", [(0.1, 0.2, 0.3), (0.1, 0.2, 0.3, 0.5)])
def test_channels_3_is_the_rgb_of_the_rgba_frame(make_renderer, background):
    """RGB read back on its own (or, over a transparent background, taken from the
    straight-alpha RGBA) is the RGBA frame's first three channels, byte for byte."""
    r = make_renderer(32, 24)
    scene = Scene(background=background)
    scene.add(shapes.plane(1, 1), material=Material(ambient=(0, 0, 0), emission=(1, 0.5, 0.25)))
    rgba = r.render(scene, ortho_camera())
    rgb = r.render(scene, ortho_camera(), channels=3)
    assert rgba.shape == (24, 32, 4) and rgb.shape == (24, 32, 3) and rgb.flags.c_contiguous
    assert np.array_equal(rgb, rgba[:, :, :3])
    assert np.abs(rgb[12, 16].astype(int) - (255, 127.5, 63.75)).max() <= 1  # the plane: emission (1, 0.5, 0.25)
    assert np.abs(rgb[0, 0].astype(int) - 255 * np.array(background[:3])).max() <= 2  # the background


@pytest.mark.parametrize("bad", [2, 5, True, "3"])
def test_channels_other_than_3_or_4_are_refused(make_renderer, bad):
    r = make_renderer(8, 8)
    with pytest.raises(ArgumentError, match="channels must be 3"):
        r.render(Scene(), ortho_camera(), channels=bad)
