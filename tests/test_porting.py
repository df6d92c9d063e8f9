"""What a pyrender, trimesh, Open3D or PyVista user does without thinking (issue
24), each checked against something worked out without the renderer: the
colour the user asked for, a file's own vertex index, the geometry of a framed
sphere (its angular radius), the pinhole projection of a pose, the lighting
equation, a file's magic bytes.

Each test here was run against the code without its fix (the change reverted in
a scratch copy) and failed there; the comment on each says how."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import renderer
from renderer import (Camera, DirectionalLight, Material, Mesh, MeshError, Node, PointLight, RendererWarning, Scene,
                      SpotLight, shapes, transforms as T)
from renderer.errors import ArgumentError, ArgumentTypeError, OutputError

REPO = Path(__file__).resolve().parents[1]
W, H = 64, 48


def front_camera(distance=4.0, fovy=40.0):
    return Camera.perspective(fovy=fovy).look_at((0, 0, distance), (0, 0, 0), (0, 1, 0))


def pixel_of(point, camera, w=W, h=H):
    """The (column, row) of the pixel a world point falls in: gluProject's window
    coordinates, row counted from the top."""
    x, y = T.project(np.asarray(point, float), np.eye(4), camera.view, camera.projection_matrix(w / h),
                     (0, 0, w, h)).window[:2]
    return int(math.floor(x)), h - 1 - int(math.floor(y))


# -- colours given as Python ints are 0..1 ------------------------------------------------

def test_python_int_colours_are_numbers_in_0_1_and_only_uint8_is_0_255():
    # Without the fix (any integer dtype taken as 0..255) the README's colors=(1, 0, 0)
    # gave a diffuse of (1/255, 0, 0): this failed on the first assert.
    scene = Scene()
    lines = scene.add_lines(np.array([[-1.0, 0, 0], [1, 0, 0]]), colors=(1, 0, 0))
    points = scene.add_points(np.zeros((3, 3)), colors=(0, 1, 0))
    assert lines.material.diffuse == (1.0, 0.0, 0.0)
    assert points.material.diffuse == (0.0, 1.0, 0.0)
    per_point = scene.add_points(np.zeros((2, 3)), colors=[[1, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(per_point.mesh.colors[:, :3], [[1, 0, 0], [0, 0, 1]])
    as_bytes = scene.add_points(np.zeros((2, 3)), colors=np.array([[255, 0, 0], [0, 51, 0]], np.uint8))
    np.testing.assert_allclose(as_bytes.mesh.colors[:, :3], [[1, 0, 0], [0, 0.2, 0]], atol=1e-7)
    with pytest.raises(ArgumentError, match=r"colors are integers outside 0\.\.1.*uint8"):
        scene.add_points(np.zeros((1, 3)), colors=(255, 0, 0))


def test_the_readme_red_line_is_drawn_red(make_renderer):
    r = make_renderer(W, H)
    scene = Scene()
    scene.add_lines(np.array([[-1.0, 0, 0], [1, 0, 0]]), colors=(1, 0, 0), width=3)
    camera = front_camera()
    image = r.render(scene, camera)
    u, v = pixel_of((0.3, 0, 0), camera)
    assert tuple(image[v, u, :3]) == (255, 0, 0)


# -- Scene.add labels loaded models ---------------------------------------------------------

@pytest.fixture
def mug_file(tmp_path):
    import trimesh

    path = tmp_path / "mug.glb"
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(extents=(1, 1, 1)), geom_name="body")
    scene.add_geometry(trimesh.creation.cylinder(radius=0.2, height=0.6), geom_name="handle",
                       transform=T.translate(0.7, 0, 0))
    scene.export(path)
    return path


def meshes_of(node):
    stack, out = [node], []
    while stack:
        n = stack.pop()
        if n.mesh is not None:
            out.append(n)
        stack.extend(n.children)
    return out


def test_add_gives_a_loaded_model_its_id_name_and_material(mug_file, make_renderer):
    # Without the fix Scene.add ignored id, name and material for a Node: the ids came
    # out 0 (numbered), the name stayed 'mug' from the file... the first assert failed.
    m = Material(diffuse=(0.2, 0.4, 0.6))
    scene = Scene()
    node = scene.add(renderer.load(mug_file), id=5, name="cup", material=m)
    assert node.id == 5 and node.name == "cup"
    parts = meshes_of(node)
    assert len(parts) == 2 and all(p.material is m for p in parts)
    r = make_renderer(W, H)
    out = r.render(scene, front_camera(), outputs=("instance",))
    drawn = out.instance[out.instance >= 0]
    assert drawn.size > 100 and set(np.unique(drawn)) == {5}


def test_add_refuses_a_misspelt_argument_by_name():
    # Without the fix, idd=5 on a Node was accepted and dropped (no error at all).
    scene = Scene()
    with pytest.raises(ArgumentTypeError, match=r"no argument 'idd'; did you mean 'id'"):
        scene.add(Node(mesh=shapes.cube()), idd=5)
    with pytest.raises(ArgumentTypeError, match=r"no argument 'materal'"):
        scene.add(shapes.cube(), materal=Material())
    with pytest.raises(ArgumentError, match="material is for meshes"):
        scene.add(PointLight(), material=Material())


def test_add_takes_pyrenders_pose():
    scene = Scene()
    pose = T.translate(1, 2, 3)
    node = scene.add(shapes.cube(), pose=pose)
    np.testing.assert_array_equal(node.matrix, pose)
    with pytest.raises(ArgumentError, match="matrix or pose"):
        scene.add(shapes.cube(), matrix=pose, pose=pose)


# -- trimesh conversion ---------------------------------------------------------------------

def test_from_trimesh_prints_nothing_without_scipy():
    # Without the fix this child printed trimesh's 14-line "No module named 'scipy'" traceback.
    code = ("import sys; sys.modules['scipy'] = None\n"
            "import trimesh, renderer\n"
            "t = trimesh.creation.icosphere(subdivisions=2)\n"
            "t = trimesh.Trimesh(t.vertices, t.faces)\n"
            "m = renderer.Mesh.from_trimesh(t)\n"
            "s = renderer.Scene.from_trimesh(trimesh.Trimesh(t.vertices, t.faces))\n"
            "print(m.vertex_count, len(s.collect()[0]))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["162", "1"]
    assert res.stderr == ""


def test_from_trimesh_keeps_face_colours_and_smooth_false_is_flat():
    # Without the fix the face colours were dropped: mesh.colors was None.
    import trimesh

    box = trimesh.creation.box(extents=(1, 1, 1))
    face_colors = (np.arange(len(box.faces) * 4).reshape(-1, 4) * 7 % 256).astype(np.uint8)
    face_colors[:, 3] = 255
    box.visual.face_colors = face_colors
    mesh = Mesh.from_trimesh(box)
    assert mesh.colors is not None
    tri = mesh.triangles()
    np.testing.assert_allclose(mesh.colors[tri][:, 0], face_colors / 255.0, atol=1e-6)  # each face's corners
    np.testing.assert_allclose(mesh.colors[tri][:, 1], mesh.colors[tri][:, 0])
    np.testing.assert_allclose(mesh.positions[tri], box.vertices[box.faces], atol=1e-6)
    flat = Mesh.from_trimesh(trimesh.creation.box(extents=(1, 1, 1)), smooth=False)
    p = flat.positions[flat.triangles()].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for k in range(3):
        np.testing.assert_allclose(flat.normals[flat.triangles()][:, k], n, atol=1e-6)


# -- PLY point clouds -----------------------------------------------------------------------

def test_a_ply_point_cloud_loads_as_coloured_points(tmp_path, make_renderer):
    # Without the fix renderer.load raised "the file has no triangles".
    import trimesh

    xyz = np.array([[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]])
    rgba = np.array([[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255]], np.uint8)
    trimesh.PointCloud(xyz, colors=rgba).export(tmp_path / "cloud.ply")
    node = renderer.load(tmp_path / "cloud.ply")
    (part,) = meshes_of(node)
    assert part.mesh.mode == "points" and part.material.unlit
    np.testing.assert_allclose(part.mesh.positions, xyz, atol=1e-6)
    np.testing.assert_allclose(part.mesh.colors, rgba / 255.0, atol=1e-6)
    scene = Scene()
    scene.add(node, material=Material(unlit=True, point_size=5))
    camera = front_camera()
    image = make_renderer(W, H).render(scene, camera)
    for p, c in zip(xyz, rgba):
        u, v = pixel_of(p, camera)
        assert tuple(image[v, u, :3]) == tuple(c[:3])


# -- bad geometry: one error for every format -----------------------------------------------

@pytest.mark.parametrize("suffix", ["ply", "obj", "stl", "glb"])
def test_a_nan_vertex_is_one_mesh_error_naming_the_file_and_the_vertex(tmp_path, suffix):
    # Without the fix PLY, OBJ and STL loaded with a hole (161 of 162 vertices) and
    # glTF said "accessor 1 holds NaN or infinity" as a SceneError, not a MeshError.
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    vertices = sphere.vertices.copy()
    vertices[17] = np.nan
    path = tmp_path / f"broken.{suffix}"
    trimesh.Trimesh(vertices, sphere.faces, process=False).export(path)
    # STL has no shared vertices: the file's first bad vertex is the first corner of a
    # face that uses vertex 17.
    first = 17 if suffix != "stl" else int(np.argmax((sphere.faces == 17).reshape(-1)))
    with pytest.raises(MeshError, match=rf"broken\.{suffix}: .*vertex {first} of \d+ is NaN or infinite"):
        renderer.load(path)


# -- show() of every output -----------------------------------------------------------------

def test_show_colour_maps_ids_depth_and_normals():
    # Without the fix show(color, instance) raised "image data must be uint8 or float".
    from renderer.io.visualize import picture_of

    ids_a = np.full((4, 6), -1, np.int32)
    ids_a[1:3, 1:3] = 7
    ids_a[1:3, 4:6] = 2
    ids_b = np.full((4, 6), -1, np.int32)
    ids_b[0, 0] = 7
    ids_b[3, 5] = 40
    pa, pb = picture_of(ids_a), picture_of(ids_b)
    assert tuple(pa[1, 1]) == tuple(pb[0, 0])  # id 7: the same colour whatever else is there
    assert tuple(pa[1, 1]) != tuple(pa[1, 4]) and tuple(pa[0, 0]) == (0, 0, 0)
    depth = np.array([[1.0, 2.0, np.inf]], np.float32)
    d = picture_of(depth)
    assert d[0, 0] > d[0, 1] > 0 and d[0, 2] == 0  # near bright, background black
    normals = np.zeros((1, 2, 3), np.float32)
    normals[0, 0] = (0, 0, -1)
    n = picture_of(normals)
    assert tuple(n[0, 0]) == (128, 128, 0) and tuple(n[0, 1]) == (0, 0, 0)  # (n + 1) / 2, black background
    color = np.zeros((4, 6, 4), np.uint8)
    picture = renderer.show(color, ids_a, depth.repeat(4, 0)[:, :3].repeat(2, 1), normals.repeat(4, 0).repeat(3, 1))
    assert picture.image.shape == (4, 6 * 4 + 3 * 4, 3)


# -- files in the format their name says ----------------------------------------------------

MAGIC = {".png": b"\x89PNG", ".jpg": b"\xff\xd8\xff", ".jpeg": b"\xff\xd8\xff", ".tif": b"II*\x00",
         ".bmp": b"BM"}


@pytest.mark.parametrize("suffix", sorted(MAGIC))
def test_save_png_writes_the_format_of_the_extension(tmp_path, suffix):
    # Without the fix x.jpg held PNG bytes (the .jpg case failed on its magic number).
    image = np.zeros((8, 10, 4), np.uint8)
    image[..., 0], image[..., 3] = 200, 255
    path = renderer.save_png(tmp_path / f"x{suffix}", image)
    assert path.read_bytes().startswith(MAGIC[suffix])


def test_save_png_refuses_what_it_cannot_write(tmp_path):
    image = np.zeros((8, 10, 4), np.uint8)
    with pytest.raises(OutputError, match=r"\.exr.*\.npy"):
        renderer.save_png(tmp_path / "x.exr", image)
    with pytest.raises(OutputError, match="no alpha channel and this image is transparent"):
        renderer.save_png(tmp_path / "x.jpg", image)
    assert not list(tmp_path.iterdir())


def test_render_result_save_writes_jpeg(tmp_path, make_renderer):
    scene = Scene()
    scene.add(shapes.sphere(1.0), material=Material(emission=(1, 0, 0)))
    out = make_renderer(W, H).render(scene, front_camera(), outputs=("color", "depth"))
    paths = out.save(tmp_path / "frame.jpg")
    assert paths["color"].read_bytes().startswith(MAGIC[".jpg"])


def test_render_o_writes_the_format_of_the_extension(tmp_path, gl_available):
    from renderer.cli import main

    (tmp_path / "s.txt").write_text("size 32 24\ncamera 0 0 3 0 0 0 0 1 0 45\nemission 1 0 0\nsphere 0.5\n")
    for suffix in (".jpg", ".tif"):
        assert main(["render", str(tmp_path / "s.txt"), "-o", str(tmp_path / f"x{suffix}")]) == 0
        assert (tmp_path / f"x{suffix}").read_bytes().startswith(MAGIC[suffix])


# -- the example shaders from anywhere ------------------------------------------------------

def test_example_shader_is_found_from_any_folder(tmp_path, monkeypatch, make_renderer):
    # Without the fix there was no renderer.example_shader (AttributeError), and the
    # README's relative "shaders/examples/toon.frag" is not found outside the checkout.
    monkeypatch.chdir(tmp_path)
    path = renderer.example_shader("toon.frag")
    assert path.is_file() and path.is_absolute()
    toon = renderer.Program.from_files(fragment=path, uniforms={"bands": 3.0, "rim_color": (0, 0, 0)})
    scene = Scene()
    scene.add(shapes.sphere(1.0), material=Material(diffuse=(0.8, 0.3, 0.2), shader=toon))
    scene.add(DirectionalLight((0, 0, 1)))
    image = make_renderer(W, H).render(scene, front_camera())
    assert image[H // 2, W // 2, :3].max() > 50
    with pytest.raises(ArgumentError, match="toon.frag"):
        renderer.example_shader("nope.frag")


# -- cameras from poses ---------------------------------------------------------------------

S = math.sqrt(2) / 2
PYRENDER_POSE = np.array([[0.0, -S, S, 0.3], [1.0, 0.0, 0.0, 0.0], [0.0, S, S, 0.35], [0.0, 0.0, 0.0, 1.0]])


@pytest.mark.parametrize("convention", ["opengl", "opencv"])
def test_from_pose_is_the_inverse_of_camera_to_world(convention):
    camera = Camera.from_pose(PYRENDER_POSE, convention, yfov=math.pi / 3)
    np.testing.assert_allclose(camera.camera_to_world(convention), PYRENDER_POSE, atol=1e-12)
    assert camera.fovy == pytest.approx(60.0)
    # A point one unit along the camera's viewing axis is seen at the image centre:
    # -z of the pose for OpenGL axes, +z for OpenCV's.
    axis = PYRENDER_POSE[:3, 2] * (-1 if convention == "opengl" else 1)
    ahead = PYRENDER_POSE[:3, 3] + axis
    eye = camera.view @ np.append(ahead, 1.0)
    np.testing.assert_allclose(eye[:3], [0, 0, -1], atol=1e-12)


def test_a_pose_given_as_a_view_matrix_warns(make_renderer):
    # Without the fix the image was empty and nothing was said.
    scene = Scene()
    scene.add(shapes.sphere(0.05), material=Material(emission=(1, 1, 1)))
    wrong = Camera.perspective(fovy=60).set_view(PYRENDER_POSE)
    r = make_renderer(W, H)
    with pytest.warns(RendererWarning, match="from_pose"):
        r.render(scene, wrong)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        image = r.render(scene, Camera.from_pose(PYRENDER_POSE, fovy=60))
    assert image[H // 2, W // 2, :3].tolist() == [255, 255, 255]  # the origin is on the camera's axis


# -- a default camera and light -------------------------------------------------------------

def test_render_without_a_camera_frames_the_scene_and_lights_it(make_renderer):
    # Without the fix render(scene) raised "nothing to look through: pass a Camera".
    radius, centre = 0.5, np.array([1.0, 2.0, -3.0])
    scene = Scene()
    scene.add(shapes.sphere(radius, slices=96, stacks=48), matrix=T.translate(*centre),
              material=Material(ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0)))
    w, h = 96, 64
    out = make_renderer(w, h).render(scene, outputs=("color", "instance"))
    # The bounds' circumscribed sphere (radius r sqrt 3) fills the vertical field of
    # view, 45 degrees (the narrower one here): the sphere is seen from
    # d = r sqrt(3) / sin(22.5 deg), its silhouette a disc of angular radius asin(r / d).
    d = radius * math.sqrt(3) / math.sin(math.radians(22.5))
    pixels = (h / 2) * math.tan(math.asin(radius / d)) / math.tan(math.radians(22.5))
    drawn = out.instance >= 0
    assert drawn.sum() == pytest.approx(math.pi * pixels ** 2, rel=0.06)
    rows, cols = np.nonzero(drawn)
    assert rows.mean() == pytest.approx((h - 1) / 2, abs=0.5) and cols.mean() == pytest.approx((w - 1) / 2, abs=0.5)
    # a headlight: the centre faces the eye, so it is lit as D N.L = 0.5
    assert out.color[h // 2, w // 2, :3].tolist() == pytest.approx([128] * 3, abs=2)


def test_fit_looks_from_the_direction_and_a_lit_scene_gets_no_headlight():
    from renderer.render.frame import setup_frame

    scene = Scene()
    scene.add(shapes.cube(2.0))
    camera = Camera.fit(scene, direction=(0, 0, 1), fovy=30)
    d = math.sqrt(3) / math.sin(math.radians(15))
    np.testing.assert_allclose(camera.eye, [0, 0, d], atol=1e-9)
    unlit = setup_frame(scene, None, 1.0)
    assert len(unlit.lights) == 1 and isinstance(unlit.lights[0].light, DirectionalLight)
    scene.add(PointLight((0, 5, 0)))
    lit = setup_frame(scene, None, 1.0)
    assert [p.light for p in lit.lights] == [scene.lights[0].light]
    given = setup_frame(Scene([Node(mesh=shapes.cube())]), front_camera(), 1.0)
    assert given.lights == []  # a camera given: the scene's own lights only, as pyrender


# -- units: fovy in degrees, light intensity ------------------------------------------------

def test_a_fovy_that_looks_like_radians_warns():
    # Without the fix Camera.perspective(fovy=0.6) was a 0.6-degree telescope, silently.
    with pytest.warns(RendererWarning, match=r"fovy=0\.6 .*radians.*34\.38"):
        Camera.perspective(fovy=0.6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Camera.perspective(fovy=35).fovy == 35
        assert Camera.perspective(yfov=0.6).fovy == pytest.approx(math.degrees(0.6))
    with pytest.raises(ArgumentError, match="not both"):
        Camera.perspective(fovy=30, yfov=0.5)


@pytest.mark.parametrize("make_light", [
    lambda c, i: DirectionalLight((0, 0, 1), c, intensity=i),
    lambda c, i: PointLight((0, 0, 3), c, intensity=i),
    lambda c, i: SpotLight((0, 0, 3), (0, 0, -1), 60.0, 0.0, c, intensity=i),
])
def test_intensity_is_a_factor_on_the_colour(make_light, make_renderer):
    # Without the fix intensity= was an unexpected keyword (TypeError).
    r = make_renderer(W, H)
    camera = front_camera()
    values = []
    for colour, intensity in (((0.2, 0.3, 0.4), 2.0), ((0.4, 0.6, 0.8), 1.0)):
        scene = Scene()
        scene.add(shapes.plane(4.0, 4.0),
                  material=Material(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0)))
        scene.add(make_light(colour, intensity))
        values.append(r.render(scene, camera)[H // 2, W // 2, :3].astype(int))
    # Lambert at the centre (N.L = 1): I = D (colour x intensity) = (0.4, 0.6, 0.8)
    np.testing.assert_allclose(values[0], np.round(np.array([0.4, 0.6, 0.8]) * 255), atol=1)
    np.testing.assert_array_equal(values[0], values[1])
    with pytest.raises(ArgumentError, match="intensity"):
        PointLight(intensity=-1)
