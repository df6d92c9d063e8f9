"""Geometry shaders: edges over shaded surfaces (surface.geom + surface_in.glsl),
normals drawn as lines (normals.geom) and face normals for flat lighting, against
edges projected with renderer.transforms.project, a sphere's analytic normals and
the lighting equation evaluated in numpy on each triangle's own normal."""

from __future__ import annotations

import numpy as np
import pytest

from renderer import Camera, DirectionalLight, Material, Scene, shapes, transforms
from renderer.errors import ArgumentError

EDGE = (1.0, 0.0, 0.0)
GREY = Material(ambient=(0, 0, 0), emission=(0.5, 0.5, 0.5), edges=EDGE, edge_width=3.0)


def _segment_distance(points, a, b):
    """Distance of each of points (N, 2) to the nearest of segments a[k] -> b[k] (K, 2)."""
    d = b - a
    t = np.clip(np.einsum("nkc,kc->nk", points[:, None, :] - a[None], d) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
    nearest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


def _projected_edges(mesh, matrix, camera, size):
    w, h = size
    proj = camera.projection_matrix(w / h)
    window = transforms.project(mesh.positions, matrix, camera.view, proj, (0, 0, w, h)).window[:, :2]
    tri = mesh.triangles()
    pairs = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    return window[pairs[:, 0]], window[pairs[:, 1]], window


def _pixel_centres(mask, height):
    ys, xs = np.nonzero(mask)
    return np.stack([xs + 0.5, height - (ys + 0.5)], axis=1)


@pytest.mark.parametrize("distance", [3.0, 8.0])  # at 3 the plane is clipped at the image's sides
def test_edge_pixels_are_where_the_projected_edges_are_at_their_width(make_renderer, distance):
    size = (120, 90)
    mesh = shapes.plane(2.0, 1.5, segments=2)
    matrix = transforms.rotate((0, 1, 0), 25)
    scene = Scene(background=(0, 0, 0))
    scene.add(mesh, material=GREY, matrix=matrix)
    camera = Camera.perspective(30, near=0.5, far=50).look_at((0, 0.3, distance), (0, 0, 0), (0, 1, 0))
    image = make_renderer(*size).render(scene, camera).astype(int)
    drawn = image[..., :3].sum(axis=2) > 0
    edge = drawn & (image[..., 1] < 64)  # more than half the edge colour (red mixed into grey 0.5)
    a, b, _ = _projected_edges(mesh, matrix, camera, size)
    dist_edge = _segment_distance(_pixel_centres(edge, size[1]), a, b)
    assert edge.sum() > 100
    # cover > 0.5 means within width / 2 of an edge (up to rasterization's rounding of the distance)
    assert dist_edge.max() <= 1.5 + 0.05, dist_edge.max()
    surface = drawn & ~edge
    dist_surface = _segment_distance(_pixel_centres(surface, size[1]), a, b)
    assert dist_surface.min() >= 1.5 - 0.05, dist_surface.min()


def test_edges_keep_their_width_in_pixels_at_two_distances(make_renderer):
    widths = []
    for distance in (3.0, 7.0):
        scene = Scene(background=(0, 0, 0))
        scene.add(shapes.plane(2.0, 2.0, segments=2), material=GREY)  # a horizontal edge through the middle
        camera = Camera.perspective(30, near=0.5, far=50).look_at((0, 0, distance), (0, 0, 0), (0, 1, 0))
        image = make_renderer(100, 100).render(scene, camera).astype(int)
        edge = (image[..., :3].sum(axis=2) > 0) & (image[..., 1] < 64)
        proj = camera.projection_matrix(1.0)
        x, y = transforms.project([-0.5, 0, 0], np.eye(4), camera.view, proj, (0, 0, 100, 100)).window[:2]
        column = edge[:, int(x)]  # halfway along the left half of the edge: far from the diagonals
        row = 100 - int(y)
        # the pixel centres within 1.5 pixels (half the width) of the projected edge
        centres = 100 - (np.arange(row - 8, row + 8) + 0.5)
        expected = int((np.abs(centres - y) < 1.5).sum())
        widths.append((int(column[row - 8: row + 8].sum()), expected))
    # 3 pixels wide (2 or 3 pixel centres, by where the edge falls), though the plane
    # is 2.3 times larger on screen at 3 than at 7
    assert all(got == expected for got, expected in widths), widths


def test_edges_on_every_material_from_the_render_option(make_renderer):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.plane(2.0, 2.0), material=Material(ambient=(0, 0, 0), emission=(0.5, 0.5, 0.5)))
    camera = Camera.orthographic(1.2, 1.2, near=1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    r = make_renderer(60, 60)
    plain = r.render(scene, camera)
    assert len(np.unique(plain[10:50, 10:50].reshape(-1, 4), axis=0)) == 1
    edged = r.render(scene, camera, edges=True)
    dark = edged[..., 0] < 64  # the edges option's colour is black
    main = [dark[i, i - 1: i + 2].any() for i in range(10, 50)]
    anti = [dark[i, 59 - i - 1: 59 - i + 2].any() for i in range(10, 50)]
    assert all(main) or all(anti)  # the quad's diagonal, corner to corner
    assert dark[8:52, 8:52].sum() < 3 * 44 + 10  # and nothing else inside


def test_normal_lines_point_along_a_spheres_analytic_normals(make_renderer):
    size = 96
    mesh = shapes.sphere(1.0, 12, 8)
    scene = Scene(background=(0, 0, 0))
    scene.add(mesh, material=Material(ambient=(0, 0, 0), emission=(0, 0, 0.6)))
    camera = Camera.orthographic(2.0, 2.0, near=1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    image = make_renderer(size, size).render(scene, camera, normal_lines="vertex", normal_length=0.5).astype(int)
    yellow = (image[..., 0] > 128) & (image[..., 1] > 128) & (image[..., 2] < 64)
    p = mesh.positions.astype(np.float64)
    tips = p + 0.5 * p / np.linalg.norm(p, axis=1, keepdims=True)  # the analytic normal, 0.5 long
    proj = camera.projection_matrix(1.0)
    at = lambda q: transforms.project(q, np.eye(4), camera.view, proj, (0, 0, size, size)).window[:, :2]  # noqa: E731
    a, b = at(p), at(tips)
    centres = _pixel_centres(yellow, size)
    assert len(centres) > 200
    assert _segment_distance(centres, a, b).max() <= 1.0
    # Lines from the front half are drawn over the sphere: each one reaches its tip
    # (GL's diamond-exit rule leaves out the last pixel: within 2 pixels), but for
    # those seen end-on (under 2 pixels long on screen).
    front = (p[:, 2] > 0.05) & (np.linalg.norm(b - a, axis=1) > 2)
    tip_gap = np.linalg.norm(b[front][:, None, :] - centres[None], axis=2).min(axis=1)
    assert front.sum() > 20 and tip_gap.max() <= 2.0, tip_gap.max()


def test_face_normal_lines_start_at_centroids_along_the_triangles_normals(make_renderer):
    size = 96
    mesh = shapes.sphere(1.0, 10, 6)
    scene = Scene(background=(0, 0, 0))
    scene.add(mesh, material=Material(ambient=(0, 0, 0)))
    camera = Camera.orthographic(2.0, 2.0, near=1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    image = make_renderer(size, size).render(scene, camera, normal_lines="face", normal_length=0.6).astype(int)
    yellow = (image[..., 0] > 128) & (image[..., 1] > 128) & (image[..., 2] < 64)
    p = mesh.positions.astype(np.float64)
    tri = mesh.triangles()
    centroid = p[tri].mean(axis=1)
    n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    proj = camera.projection_matrix(1.0)
    at = lambda q: transforms.project(q, np.eye(4), camera.view, proj, (0, 0, size, size)).window[:, :2]  # noqa: E731
    centres = _pixel_centres(yellow, size)
    assert len(centres) > 100
    assert _segment_distance(centres, at(centroid), at(centroid + 0.6 * n)).max() <= 1.0
    # ... and not along the vertex normals: their tips are elsewhere
    vertex_tips = at(p[tri[:, 0]] + 0.6 * p[tri[:, 0]])
    assert np.linalg.norm(vertex_tips[:, None] - centres[None], axis=2).min(axis=1).max() > 3


def test_face_normals_light_each_triangle_with_its_own_normal(make_renderer):
    size = 128
    mesh = shapes.sphere(1.0, 10, 6)  # smooth (analytic) vertex normals
    light = np.array([0.3, 0.5, 1.0])
    camera = Camera.orthographic(1.2, 1.2, near=1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))

    def render(face_normals):
        scene = Scene(background=(0, 0, 0))
        scene.add(mesh, material=Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.8), face_normals=face_normals))
        scene.add(DirectionalLight(direction=light, color=(1, 1, 1)))
        return make_renderer(size, size).render(scene, camera).astype(int)

    faceted, smooth = render(True), render(False)
    p = mesh.positions.astype(np.float64)
    tri = mesh.triangles()
    n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    expected = np.floor((0.1 + 0.8 * np.maximum(n @ (light / np.linalg.norm(light)), 0)) * 255 + 0.5)
    proj = camera.projection_matrix(1.0)
    centroid = transforms.project(p[tri].mean(axis=1), np.eye(4), camera.view, proj, (0, 0, size, size)).window
    big = n[:, 2] > 0.5  # facing the camera, so their centroid pixel is inside them
    x, y = centroid[big, 0].astype(int), size - 1 - centroid[big, 1].astype(int)
    assert big.sum() > 10
    assert np.abs(faceted[y, x, 0] - expected[big]).max() <= 2
    assert np.abs(smooth[y, x, 0] - expected[big]).max() > 4  # smooth normals light it otherwise


@pytest.mark.parametrize("kwargs, words", [
    ({"edges": (1, 0)}, "edges must be 3 numbers"),
    ({"edge_width": 0}, "edge_width must be a number of pixels"),
    ({"face_normals": 1}, "face_normals must be True or False"),
])
def test_bad_geometry_options_are_refused(kwargs, words):
    with pytest.raises((ArgumentError, TypeError), match=words):
        Material(**kwargs)


def test_bad_normal_options_are_refused(make_renderer):
    r = make_renderer(8, 8)
    scene = Scene()
    scene.add(shapes.cube())
    with pytest.raises(ArgumentError, match="normal_lines must be one of vertex, face"):
        r.render(scene, normal_lines="smooth")
    with pytest.raises(ArgumentError, match="normal_length must be a positive number"):
        r.render(scene, normal_lines="vertex", normal_length=-1)


def test_objects_sharing_a_mesh_each_get_their_edges(make_renderer):
    """Objects that share a mesh and a program are otherwise drawn in one instanced
    call; with edges (our geometry stage) each is drawn alone, and each shows them."""
    mesh = shapes.plane(0.8, 0.8)
    scene = Scene(background=(0, 0, 0))
    for x in (-1.0, 0.0, 1.0):
        scene.add(mesh, material=GREY, matrix=transforms.translate(x, 0, 0))
    camera = Camera.orthographic(1.5, 0.5, near=1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    r = make_renderer(150, 50)
    image = r.render(scene, camera).astype(int)
    edge = (image[..., :3].sum(axis=2) > 0) & (image[..., 1] < 64)
    for x0 in (0, 50, 100):
        assert edge[:, x0: x0 + 50].sum() > 60
    assert r._frames.drawer.draw_calls == 3
