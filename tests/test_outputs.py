"""Several outputs of one render (ids, classes, normals, depth, distance), point
clouds, lines, wireframes and grids, each checked against geometry worked out
in numpy: analytic spheres and planes, OpenCV's pinhole formula and
``renderer.transforms.project``."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from PIL import Image

from renderer import Camera, Material, Mesh, Node, Scene, shapes, transforms as T
from renderer.errors import ArgumentError, ArgumentTypeError
from renderer.render.outputs import instance_ids

W, H = 160, 120
K = np.array([[150.0, 0.0, 81.3], [0.0, 140.0, 58.7], [0.0, 0.0, 1.0]])
RVEC = np.array([0.05, -0.1, 0.02])
TVEC = np.array([0.1, 0.0, 0.0])


def rodrigues(rvec):
    angle = np.linalg.norm(rvec)
    k = rvec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


R = rodrigues(RVEC)


def pixel_rays(k=K, r=R, t=TVEC, w=W, h=H):
    """OpenCV's back-projection of every pixel centre (u, v integers): the eye and
    the (H, W, 3) unit directions of the rays, in world space."""
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    cam = np.stack([u, v, np.ones_like(u)], -1).astype(np.float64) @ np.linalg.inv(k).T
    d = cam @ r  # R^T applied to each row
    return -r.T @ t, d / np.linalg.norm(d, axis=-1, keepdims=True)


def world_from_camera(x_cam):
    return R.T @ (np.asarray(x_cam, float) - TVEC)


def translate(c):
    return T.translate(*c)


def inner_radius(mesh) -> float:
    """The radius of the largest ball about the origin inside a convex mesh: the
    nearest of its face planes."""
    p = mesh.positions.astype(np.float64)
    tri = p[mesh.triangles()]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1)
    ok = length > 1e-12
    return float(np.min(np.abs(np.einsum("ij,ij->i", n[ok], tri[ok, 0])) / length[ok]))


def sphere_hits(eye, rays, center, radius, mesh):
    """Per pixel: 1 where the ray surely hits the tessellated sphere (it passes
    inside its inner ball), 0 where it surely misses (it misses the circumscribed
    sphere), -1 where it could go either way; and the analytic distance t of the
    front intersection with the true sphere."""
    oc = np.asarray(center) - eye
    along = rays @ oc
    closest = np.linalg.norm(oc - along[..., None] * rays, axis=-1)
    status = np.where(closest < inner_radius(mesh) * radius / 1.0, 1, np.where(closest > radius, 0, -1))
    t = along - np.sqrt(np.maximum(radius ** 2 - closest ** 2, 0.0))
    status[(along <= 0)] = 0
    return status, t


UNLIT = {c: Material(diffuse=c, unlit=True) for c in [(1, 0, 0), (0, 1, 0), (0, 0, 1)]}


def three_spheres():
    """Spheres at known places in the camera's frame: A in front of B, which C's
    parent labels with its id (the child has none)."""
    scene = Scene()
    spheres = []
    mesh = shapes.sphere(1.0, 96, 48)  # one mesh for all three: drawn in one instanced call
    for (c_cam, radius, color, label) in [((-0.6, -0.2, 4.0), 0.7, (1, 0, 0), "A"),
                                         ((0.5, 0.3, 6.5), 1.2, (0, 1, 0), "B"),
                                         ((-0.3, 0.9, 5.5), 0.4, (0, 0, 1), "C")]:
        c = world_from_camera(c_cam)
        child = Node(mesh=mesh, material=UNLIT[color], matrix=translate(c) @ T.scale(radius, radius, radius))
        if label == "A":
            node = scene.add(Node(mesh=mesh, material=UNLIT[color], matrix=child.matrix, id=5, name="A"))
        elif label == "B":
            node = scene.add(Node(mesh=mesh, material=UNLIT[color], matrix=child.matrix, id=2, name="B"))
        else:
            node = scene.add(Node(children=[child], id=9, name="C"))
        spheres.append((node, c, radius, mesh))
    return scene, spheres


def expected_ids(spheres, ids):
    eye, rays = pixel_rays()
    best_t = np.full((H, W), np.inf)
    second_t = np.full((H, W), np.inf)
    expected = np.full((H, W), -1)
    unsure = np.zeros((H, W), bool)
    for (node, c, radius, mesh), i in zip(spheres, ids):
        status, t = sphere_hits(eye, rays, c, radius, mesh)
        unsure |= status == -1
        hit = status == 1
        nearer = hit & (t < best_t)
        second_t = np.where(nearer, best_t, np.where(hit, np.minimum(second_t, t), second_t))
        best_t = np.where(nearer, t, best_t)
        expected = np.where(nearer, i, expected)
    unsure |= np.isfinite(second_t) & ((second_t - np.where(np.isfinite(best_t), best_t, 0)) < 0.05)  # too close
    return expected, unsure


@pytest.mark.parametrize("samples,instancing", [(1, True), (4, True), (1, False)])
def test_instance_ids_are_the_analytic_silhouettes_exactly_also_with_msaa_colour(make_renderer, samples,
                                                                                 instancing):
    scene, spheres = three_spheres()
    camera = Camera.from_opencv(K, RVEC, TVEC, W, H, near=0.5, far=20)
    r = make_renderer(W, H, samples=samples)
    r._frames.drawer.instancing = instancing
    result = r.render(scene, camera, outputs=("color", "instance"))
    assert r._frames.drawer.draw_calls == (1 if instancing else 3)  # the id pass, the last drawn
    assert result.instance.dtype == np.int32 and result.instance.shape == (H, W)
    assert set(result.instances) == {2, 5, 9} and result.instances[9].name == "C"
    expected, unsure = expected_ids(spheres, [5, 2, 9])
    sure = ~unsure
    assert unsure.sum() < 0.01 * W * H  # the band where a tessellated sphere may differ is thin
    np.testing.assert_array_equal(result.instance[sure], expected[sure])
    for i in (5, 2, 9):
        assert (expected[sure] == i).sum() > 100  # every sphere is seen, partly hidden or not
    # unsure pixels still carry an id of a sphere there or the background
    assert set(np.unique(result.instance[unsure])) <= {-1, 2, 5, 9}
    colors = result.color[:, :, :3].reshape(-1, 3)
    pure = np.isin(colors, (0, 255)).all(axis=1)
    if samples == 4:
        assert (~pure).sum() > 50  # the colour really is antialiased at the edges
    else:
        assert pure.all()
        # single-sampled, the colour image agrees with the ids where the ids are sure
        np.testing.assert_array_equal(result.color[:, :, 0][sure & (expected == 5)], 255)


def test_segmentation_from_a_node_to_class_map(make_renderer):
    scene, spheres = three_spheres()
    camera = Camera.from_opencv(K, RVEC, TVEC, W, H, near=0.5, far=20)
    r = make_renderer(W, H)
    a, b, c = (s[0] for s in spheres)
    result = r.render(scene, camera, outputs="instance,segmentation", classes={a: 1, c: 3})
    seg, inst = result.segmentation, result.instance
    assert seg.dtype == np.int32
    np.testing.assert_array_equal(seg[inst == 5], 1)
    np.testing.assert_array_equal(seg[inst == 9], 3)  # the class of the parent applies to its child
    np.testing.assert_array_equal(seg[inst == 2], -1)  # no class: like the background
    np.testing.assert_array_equal(seg[inst == -1], -1)
    by_name = r.render(scene, camera, outputs=("segmentation",), classes={"B": 4, "A": 1})
    np.testing.assert_array_equal(by_name.segmentation[inst == 2], 4)
    np.testing.assert_array_equal(by_name.segmentation[inst == 5], 1)


def test_ids_in_traversal_order_without_labels_and_above_the_largest_label_with_some():
    scene = Scene()
    for _ in range(3):
        scene.add(shapes.cube())
    ids, nodes = instance_ids(scene.collect()[0])
    assert ids == (0, 1, 2) and nodes[1] is scene.nodes[1]
    scene.nodes[1].id = 7
    ids, _ = instance_ids(scene.collect()[0])
    assert ids == (8, 7, 9)


def test_ids_stay_those_of_the_scene_when_objects_leave_the_view(make_renderer):
    scene = Scene()
    for x in (-50.0, -0.5, 0.5):  # the first is far outside the view, so the frame skips it
        scene.add(shapes.cube(0.4), material=UNLIT[(1, 0, 0)], matrix=T.translate(x, 0, 0))
    r = make_renderer(64, 64)
    result = r.render(scene, ORTHO, outputs=("instance", "segmentation"), classes={scene.nodes[2]: 4})
    assert r._frames.frame(scene, ORTHO, 1.0).skipped == 1
    assert result.instance[32, 16] == 1 and result.instance[32, 48] == 2
    assert result.segmentation[32, 48] == 4 and result.segmentation[32, 16] == -1
    assert set(result.instances) == {0, 1, 2}


@pytest.mark.parametrize("space", ["world", "camera", "opencv"])
def test_sphere_normals_equal_the_analytic_normal_at_each_pixel(make_renderer, space):
    w, h = 128, 96
    k = np.array([[110.0, 0, 63.4], [0, 110.0, 47.8], [0, 0, 1]])
    camera = Camera.from_opencv(k, RVEC, TVEC, w, h, near=0.5, far=20)
    mesh = shapes.sphere(1.0, 256, 128)
    c = world_from_camera((0.2, -0.1, 3.0))
    scene = Scene()
    scene.add(mesh, material=Material(diffuse=(1, 1, 1)), matrix=translate(c) @ T.rotate((1, 1, 0), 30))
    r = make_renderer(w, h)
    n = r.render(scene, camera, outputs=("normals",), normal_space=space).normals
    assert n.dtype == np.float32 and n.shape == (h, w, 3)
    eye, rays = pixel_rays(k, R, TVEC, w, h)
    status, t = sphere_hits(eye, rays, c, 1.0, mesh)
    analytic = eye + t[..., None] * rays - c  # unit: the radius is 1
    facing = -(rays * analytic).sum(-1)
    check = (status == 1) & (facing > 0.5)  # not grazing, where the tessellation would show
    assert check.sum() > 1500
    if space == "camera":
        analytic = analytic @ (np.diag([1, -1, -1]) @ R).T  # OpenGL eye axes
    elif space == "opencv":
        analytic = analytic @ R.T
    assert np.abs(n[check] - analytic[check]).max() < 1e-3
    np.testing.assert_array_equal(n[status == 0], 0.0)


def plane_scene():
    """A 40 x 40 plane through p0 = (0.3, -0.2, 5) (camera frame), tilted."""
    model = translate(world_from_camera((0.3, -0.2, 5.0))) @ T.rotate((1, 0.5, 0), 35)
    scene = Scene()
    scene.add(shapes.plane(40, 40), material=Material(diffuse=(1, 1, 1)), matrix=model)
    p = (model @ np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]], float).T).T[:, :3]
    normal = np.cross(p[1] - p[0], p[2] - p[0])
    return scene, p[0], normal / np.linalg.norm(normal)


def test_distance_along_the_ray_and_depth_equal_those_of_an_analytic_plane(make_renderer):
    scene, p0, normal = plane_scene()
    camera = Camera.from_opencv(K, RVEC, TVEC, W, H, near=0.5, far=50)
    result = make_renderer(W, H).render(scene, camera, outputs=("depth", "distance"))
    eye, rays = pixel_rays()
    t = ((p0 - eye) @ normal) / (rays @ normal)
    forward = R.T @ np.array([0.0, 0.0, 1.0])
    assert np.isfinite(result.distance).all()  # the plane fills the view
    np.testing.assert_allclose(result.distance, t, rtol=2e-6)
    np.testing.assert_allclose(result.depth, t * (rays @ forward), rtol=2e-6)
    # the depth output is render_depth's
    np.testing.assert_allclose(result.depth, make_renderer(W, H).render_depth(scene, camera), rtol=1e-6)


def test_orthographic_distance_is_the_depth_and_background_is_inf(make_renderer):
    scene = Scene()
    scene.add(shapes.plane(1, 1), material=Material(diffuse=(1, 1, 1)), matrix=T.translate(0, 0, -2))
    camera = Camera.orthographic(1, 1, near=0.1, far=10).look_at((0, 0, 1), (0, 0, 0), (0, 1, 0))
    result = make_renderer(32, 32).render(scene, camera, outputs=("depth", "distance", "instance"))
    np.testing.assert_allclose(result.depth[16, 16], 3.0, rtol=1e-6)
    np.testing.assert_array_equal(result.depth, result.distance)
    assert np.isinf(result.depth[0, 0]) and result.instance[0, 0] == -1


def test_a_point_lands_where_opencvs_formula_puts_it(make_renderer):
    camera = Camera.from_opencv(K, RVEC, TVEC, W, H, near=0.5, far=50)
    np.testing.assert_allclose(camera.intrinsics(W, H), K, atol=1e-9)
    rng = np.random.default_rng(5)
    cam_points = np.column_stack([rng.uniform(-1, 1, (40, 2)), rng.uniform(3, 8, 40)])
    world = np.array([world_from_camera(p) for p in cam_points])
    uv = (world @ R.T + TVEC) @ K.T
    uv = uv[:, :2] / uv[:, 2:]
    frac = uv - np.floor(uv)
    keep = (np.abs(frac - 0.5) > 0.02).all(axis=1)  # no ties between two pixels
    pix = np.floor(uv + 0.5).astype(int)
    _, first = np.unique(pix, axis=0, return_index=True)
    keep &= np.isin(np.arange(len(pix)), first)  # one point per pixel
    pix = pix[keep]
    assert len(pix) >= 30
    scene = Scene()
    for i, p in enumerate(world[keep]):
        scene.add_points([p], id=i)
    inst = make_renderer(W, H).render(scene, camera, outputs="instance").instance
    for i, (u, v) in enumerate(pix):
        ys, xs = np.nonzero(inst == i)
        assert list(zip(xs, ys)) == [(u, v)]


@pytest.mark.parametrize("size,shape", [(4, "square"), (5, "square"), (7, "round"), (6, "round")])
def test_point_cloud_points_cover_the_pixels_project_predicts_at_their_size(make_renderer, size, shape):
    w, h = 120, 100
    camera = Camera.perspective(50, near=0.5, far=20).look_at((0.4, 0.3, 6), (0, 0, 0), (0, 1, 0))
    gx, gy = np.meshgrid(np.linspace(-1.6, 1.6, 10), np.linspace(-1.2, 1.2, 8))
    rng = np.random.default_rng(11)
    xyz = np.column_stack([gx.ravel(), gy.ravel(), rng.uniform(-0.5, 0.5, gx.size)]) + rng.uniform(-0.05, 0.05,
                                                                                                   (gx.size, 3))
    win = T.project(xyz, np.eye(4), camera.view, camera.projection_matrix(w / h), (0, 0, w, h)).window[:, :2]
    cx, cy = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)  # pixel centres, window y up
    expected = np.zeros((h, w), bool)
    kept = []
    for p, (x, y) in zip(xyz, win):
        if shape == "square":
            margin = np.minimum(np.abs(np.abs(cx - x) - size / 2), np.abs(np.abs(cy - y) - size / 2))
            inside = (np.abs(cx - x) < size / 2) & (np.abs(cy - y) < size / 2)
        else:
            radius = np.hypot(cx - x, cy - y)
            margin = np.abs(radius - size / 2)
            inside = radius <= size / 2
        if margin[np.hypot(cx - x, cy - y) < size].min() < 0.01:
            continue  # a pixel centre on the edge: either rule would do
        kept.append(p)
        expected |= inside
    assert len(kept) >= 25
    expected = expected[::-1]  # image rows from the top
    scene = Scene()
    scene.add_points(np.array(kept), colors=(1, 1, 1), size=size, shape=shape)
    result = make_renderer(w, h).render(scene, camera, outputs=("color", "instance"))
    np.testing.assert_array_equal(result.color[:, :, :3].max(axis=2) > 0, expected)
    np.testing.assert_array_equal(result.instance >= 0, expected)


def test_unlit_points_show_their_own_colours_without_any_light(make_renderer):
    colors = np.array([[51, 102, 153], [255, 0, 128], [10, 20, 30]], np.uint8)
    scene = Scene()
    scene.add_points([(-0.5, 0.03, 0), (0.02, 0.03, 0), (0.5, 0.03, 0)], colors=colors, size=3)
    camera = Camera.orthographic(1, 1, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    image = make_renderer(64, 64).render(scene, camera)
    found = {tuple(c) for c in image[:, :, :3].reshape(-1, 3)} - {(0, 0, 0)}
    assert found == {tuple(c) for c in colors.tolist()}
    assert (image[:, :, :3].max(axis=2) > 0).sum() == 3 * 9


SQUARE = np.array([(-0.52, -0.47, 0), (0.53, -0.47, 0), (0.53, 0.51, 0), (-0.52, 0.51, 0)])


def square_scene(material):
    scene = Scene()
    scene.add(Mesh(SQUARE, indices=[0, 1, 2, 0, 2, 3]), material=material)
    return scene


ORTHO = Camera.orthographic(1, 1, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))


@pytest.mark.parametrize("how", ["render", "material"])
def test_wireframe_for_the_whole_render_and_per_material(make_renderer, how):
    white = Material(diffuse=(1, 1, 1), unlit=True, wireframe=how == "material")
    r = make_renderer(64, 64)
    result = r.render(square_scene(white), ORTHO, outputs=("color", "instance"), wireframe=how == "render")
    lit = result.color[:, :, 0] > 0
    # edges at x = -0.52 -> column 15, x = 0.53 -> 48; y = 0.51 -> row 15, y = -0.47 -> row 47
    assert lit[32, 15] and lit[32, 48] and lit[15, 32] and lit[47, 32]
    assert not lit[25, 40] and result.instance[25, 40] == -1  # inside, off the diagonal
    np.testing.assert_array_equal(result.instance >= 0, lit)  # the ids follow the wireframe
    solid = r.render(square_scene(Material(diffuse=(1, 1, 1), unlit=True)), ORTHO)
    assert solid[25, 40, 0] == 255


def test_line_width_in_pixels(make_renderer):
    r = make_renderer(64, 64)
    low, high = r.limits["line_width_range"]
    if high < 3:
        pytest.skip(f"this GL draws lines at most {high} pixels wide")
    scene = Scene()
    scene.add_lines([(-0.8, 0.03, 0), (0.8, 0.03, 0)], colors=(1, 1, 1), width=3)
    lit = r.render(scene, ORTHO)[:, :, 0] > 0
    assert lit[:, 32].sum() == 3 and lit[:, 20].sum() == 3
    thin = Scene()
    thin.add_lines(np.array([[(-0.8, 0.03, 0), (0.8, 0.03, 0)]]))  # (S, 2, 3) segments, 1 pixel
    assert (r.render(thin, ORTHO)[:, 32, 0] > 0).sum() == 1


def test_render_grid_tiles_each_cameras_image(make_renderer):
    scene = square_scene(Material(diffuse=(1, 1, 1), unlit=True))
    cams = [Camera.orthographic(s, s, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)) for s in (1, 2, 3)]
    r = make_renderer(40, 30)
    grid = r.render_grid(scene, cams)  # 2 columns, 2 rows, last cell empty
    assert grid.shape == (60, 80, 4)
    np.testing.assert_array_equal(grid[:30, :40], r.render(scene, cams[0]))
    np.testing.assert_array_equal(grid[:30, 40:], r.render(scene, cams[1]))
    np.testing.assert_array_equal(grid[30:, :40], r.render(scene, cams[2]))
    assert not grid[30:, 40:].any()
    assert r.render_grid(scene, cams, columns=3).shape == (30, 120, 4)
    with pytest.raises(ArgumentError):
        r.render_grid(scene, [])


def test_results_and_images_display_in_notebooks_as_png(make_renderer):
    import renderer

    r = make_renderer(40, 30)
    result = r.render(square_scene(Material(diffuse=(1, 1, 1), unlit=True)), ORTHO,
                      outputs=("color", "depth", "normals", "instance"))
    png = Image.open(io.BytesIO(result._repr_png_()))
    assert png.size == (4 * 40 + 3 * 4, 30)  # four outputs side by side, 4 pixels apart
    picture = renderer.show(result.color)
    assert Image.open(io.BytesIO(picture._repr_png_())).size == (40, 30)
    assert renderer.show(result.color, result.color).image.shape == (30, 84, 3)


def test_bad_outputs_and_options_are_argument_errors(make_renderer):
    r = make_renderer(16, 16)
    scene = square_scene(Material())
    with pytest.raises(ArgumentError, match="unknown output 'colour'"):
        r.render(scene, ORTHO, outputs=("colour",))
    with pytest.raises(ArgumentError, match="classes"):
        r.render(scene, ORTHO, outputs=("segmentation",))
    with pytest.raises(ArgumentError, match="normal_space"):
        r.render(scene, ORTHO, outputs=("normals",), normal_space="tangent")
    with pytest.raises(ArgumentTypeError, match="keys must be Nodes"):
        r.render(scene, ORTHO, outputs=("segmentation",), classes={3.5: 1})
    with pytest.raises(ArgumentError, match="whole number"):
        r.render(scene, ORTHO, outputs=("segmentation",), classes={"a": -2})
    with pytest.raises(KeyError, match="not rendered"):
        r.render(scene, ORTHO, outputs=("depth",))["normals"]


@pytest.mark.parametrize("kwargs,error", [
    (dict(point_size=0), "point_size"), (dict(line_width=-1), "line_width"), (dict(point_shape="star"), "point_shape"),
    (dict(unlit="yes"), "unlit"),
])
def test_bad_material_sizes_are_argument_errors(kwargs, error):
    with pytest.raises((ArgumentError, ArgumentTypeError), match=error):
        Material(**kwargs)


def test_bad_node_ids_are_argument_errors():
    with pytest.raises(ArgumentError, match="id"):
        Node(id=-1)
    with pytest.raises(ArgumentTypeError, match="id"):
        Node(id=1.5)


def test_readme_recipe_renders_a_mesh_from_a_calibrated_camera(gl_available, tmp_path, monkeypatch):
    """The README's "render this mesh from this calibrated camera" block, run as
    written on a sphere of radius 0.1 one unit in front of the camera."""
    import re
    import trimesh

    from conftest import REPO

    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("Render this mesh from this calibrated camera"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    trimesh.creation.icosphere(subdivisions=4, radius=0.1).export(tmp_path / "object.ply")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    depth = np.load(tmp_path / "frame.depth.npy")
    ids = np.load(tmp_path / "frame.instance.npy")
    assert set(np.unique(ids)) == {-1, 1}
    assert abs(depth[240, 320] - 0.9) < 1e-3  # the sphere's front, 1 - 0.1 from the eye
    # its silhouette: a disc of radius f tan(asin(r / d)) pixels about the principal point
    radius = 600 * math.tan(math.asin(0.1))
    assert abs((ids == 1).sum() / (math.pi * radius ** 2) - 1) < 0.02
    camera = Camera.load_json(tmp_path / "frame.camera.json")
    np.testing.assert_allclose(camera.intrinsics(640, 480), [[600, 0, 319.5], [0, 600, 239.5], [0, 0, 1]], atol=1e-9)
    assert Image.open(tmp_path / "frame.png").size == (640, 480)


def test_a_wireframe_of_a_closed_mesh_shows_its_back_edges(make_renderer):
    cube = shapes.cube(1.0)
    assert cube.closed  # whose back faces a solid render culls
    model = T.rotate((0, 1, 0), 30) @ T.rotate((1, 0, 0), 20)
    scene = Scene()
    scene.add(cube, material=Material(diffuse=(1, 1, 1), unlit=True), matrix=model)
    camera = Camera.orthographic(1.2, 1.2, near=0.1, far=10).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    corners = np.array([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    far = corners[np.argmin((corners @ model[:3, :3].T)[:, 2])]  # the corner farthest from the eye
    r = make_renderer(96, 96)
    for axis in range(3):  # the midpoints of its three edges, hidden behind the front faces
        mid = far.copy()
        mid[axis] = 0.0
        x, y = T.project(mid, model, camera.view, camera.projection_matrix(1.0), (0, 0, 96, 96)).window[:2]
        row, col = 95 - int(y), int(x)
        lit = r.render(scene, camera, wireframe=True)[row - 1:row + 2, col - 1:col + 2, 0] > 0
        assert lit.any(), f"the back edge through {mid} is not drawn"
