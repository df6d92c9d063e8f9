"""Tests of the CSE167x scene-file reader (no OpenGL needed)."""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from renderer import DirectionalLight, PointLight, SceneError
from renderer.scene.light import MAX_LIGHTS
from renderer.loaders.scene_file import MAX_LINE_LENGTH, SceneWarning, load_scene, parse_scene

from conftest import course_file

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "cse167x"
HW2 = SHARED / "hw2"
HW3 = SHARED / "hw3"

CAM = "camera 0 0 5 0 0 0 0 1 0 45\n"


def shared(rel: str) -> Path:
    """A course data file; skips without it (fails with RENDERER_REQUIRE_COURSE_DATA=1)."""
    return course_file(rel)


def teapot_available() -> bool:
    try:
        import renderer.scene.teapot  # noqa: F401
    except Exception:
        return False
    return True


needs_teapot = pytest.mark.skipif(not teapot_available(), reason="renderer.scene.teapot is not importable yet")


# hand-made matrices, independent of renderer.transforms
def T(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def S(x, y, z):
    return np.diag([x, y, z, 1.0])


def by_name(scene, name):
    return [(d.node, d.world) for d in scene.collect()[0] if d.mesh.name == name]


def triangle_count(scene):
    return sum(len(d.mesh.triangles()) for d in scene.collect()[0])


# ------------------------------------------------------------------------------------
# the course scenes

HW2_SCENES = ["demo.txt", "scene.txt", "hw1.txt", "test.txt", "student_scenes/demo2.txt"]
HW3_SCENES = [f"testscenes/scene{i}.test" for i in (1, 2, 3)] + [
    f"hw3-submissionscenes/{n}.test"
    for n in ("scene4-ambient", "scene4-diffuse", "scene4-emission", "scene4-specular", "scene5", "scene6")
]


@needs_teapot
@pytest.mark.parametrize("name", HW2_SCENES)
def test_hw2_course_scenes_load(name):
    scene = load_scene(shared(f"hw2/{name}"))
    assert scene.dialect == "hw2"
    assert scene.camera is not None and scene.camera.near == 0.1 and scene.camera.far == 99
    assert scene.background == (0.0, 0.0, 1.0)
    assert len(scene.lights) == 2
    assert by_name(scene, "teapot")
    assert scene.name == Path(name).stem and scene.source.endswith(name)


@pytest.mark.parametrize("name", HW3_SCENES)
def test_hw3_course_scenes_load(name):
    scene = load_scene(shared(f"hw3/{name}"))
    assert scene.dialect == "hw3"
    assert scene.background == (0.0, 0.0, 0.0)
    assert scene.camera.near is None and scene.camera.far is None
    assert scene.size == (640, 480)
    assert scene.collect()[0]


def test_hw2_input_txt_is_not_a_scene():
    # input.txt is the grader's keystroke script: it must fail with a SceneError
    with pytest.raises(SceneError):
        load_scene(shared("hw2/input.txt"))


@needs_teapot
def test_demo_facts():
    scene = load_scene(shared("hw2/demo.txt"))
    assert scene.dialect == "hw2"
    assert scene.size == (500, 500)
    assert scene.background == (0.0, 0.0, 1.0)
    assert scene.camera.fovy == 30.0
    np.testing.assert_allclose(scene.camera.eye, (0, -2, 2))

    lights = scene.lights
    assert len(lights) == 2
    assert isinstance(lights[0].light, DirectionalLight)
    np.testing.assert_allclose(lights[0].light.direction, (0.6, 0, 0.1))
    np.testing.assert_allclose(lights[0].light.color, (1, 0.5, 0))
    assert isinstance(lights[1].light, PointLight)
    np.testing.assert_allclose(lights[1].light.position, (0, -0.6, 0.1))
    np.testing.assert_allclose(lights[1].light.color, (0.5, 0.5, 1))
    np.testing.assert_allclose(lights[1].world, np.eye(4))

    teapots, cubes, spheres = by_name(scene, "teapot"), by_name(scene, "cube"), by_name(scene, "sphere")
    assert (len(teapots), len(cubes), len(spheres)) == (1, 5, 4)
    assert len(scene.collect()[0]) == 10

    rx90 = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
    np.testing.assert_allclose(teapots[0][1], T(0, 0, -0.2) @ T(0, 0, 0.1) @ rx90, atol=1e-12)

    floor_node, floor_world = cubes[0]
    np.testing.assert_allclose(floor_world, T(0, 0, -0.2) @ S(1, 1, 0.025), atol=1e-12)
    pillar1 = T(0, 0, -0.2) @ T(-0.4, -0.4, 0) @ S(0.2, 0.2, 0.5) @ T(0, 0, 0.5)
    np.testing.assert_allclose(cubes[1][1], pillar1, atol=1e-12)
    np.testing.assert_allclose(spheres[0][1], T(0, 0, -0.2) @ T(-0.4, -0.4, 0) @ T(0, 0, 0.6), atol=1e-12)

    # identical objects share one mesh; materials follow the state
    assert len({id(n.mesh) for n, _ in cubes}) == 1
    assert len({id(n.mesh) for n, _ in spheres}) == 1
    teapot_mat = teapots[0][0].material
    assert teapot_mat.ambient == (0.2, 0.2, 0.2) and teapot_mat.diffuse == (0.5, 0.5, 0.5)
    assert teapot_mat.specular == (1, 1, 1) and teapot_mat.shininess == 100
    assert floor_node.material.ambient == (0, 0, 0) and floor_node.material.diffuse == (1, 1, 1)
    assert floor_node.material.specular == (1, 1, 1) and floor_node.material.shininess == 100
    assert cubes[1][0].material.diffuse == (1, 0.25, 0.25)
    assert cubes[1][0].material is spheres[0][0].material  # same state, one Material


def test_scene1_uses_the_uncommented_camera():
    scene = load_scene(shared("hw3/testscenes/scene1.test"))
    np.testing.assert_allclose(scene.camera.eye, (-4, -4, 4))
    assert scene.camera.fovy == 30
    assert triangle_count(scene) == 2
    kinds = sorted(type(p.light).__name__ for p in scene.lights)
    assert kinds == ["DirectionalLight", "PointLight"]


def test_scene7_is_fast_and_batched():
    path = shared("hw3/hw3-submissionscenes/scene7.test")
    t0 = time.perf_counter()
    scene = load_scene(path)
    elapsed = time.perf_counter() - t0
    assert elapsed < 2.0, f"scene7 took {elapsed:.2f} s to parse"
    drawables = scene.collect()[0]
    assert 1 <= len(drawables) <= 4
    assert triangle_count(scene) == 100000
    np.testing.assert_allclose(drawables[0].world, T(0, -5, 0))
    assert drawables[0].material.diffuse == (0.4, 0.1, 0.1) and drawables[0].material.shininess == 20
    assert scene.output == "scene7.png" and scene.maxdepth == 5


def test_scene6_attenuation():
    scene = load_scene(shared("hw3/hw3-submissionscenes/scene6.test"))
    points = [p.light for p in scene.lights if isinstance(p.light, PointLight)]
    dirs = [p.light for p in scene.lights if isinstance(p.light, DirectionalLight)]
    assert len(points) == 1 and len(dirs) == 1
    assert points[0].attenuation == (1.0, 0.1, 0.05)
    np.testing.assert_allclose(points[0].position, (0, 0.44, -1.5))
    np.testing.assert_allclose(dirs[0].direction, (0, 1, -1))
    assert scene.output == "scene6.png" and scene.maxdepth == 5


def test_scene2_materials_split_batches():
    scene = load_scene(shared("hw3/testscenes/scene2.test"))
    drawables = scene.collect()[0]
    tris = [d for d in drawables if d.mesh.name == "triangles"]
    assert len(tris) == 6  # one batch per ambient colour
    assert [len(d.mesh.triangles()) for d in tris] == [2] * 6
    assert tris[0].material.ambient == (0.5, 0, 0.5)
    spheres = [d for d in drawables if d.mesh.name == "sphere"]
    assert len(spheres) == 21 and len({id(d.mesh) for d in spheres}) == 1
    np.testing.assert_allclose(spheres[0].world, T(1, 0, 0))


def test_hw3_sphere_matrix_is_top_times_translate():
    scene = parse_scene(CAM + "translate 1 2 3\nscale 2 2 2\nsphere 1 0 0 0.5\n")
    (d,) = scene.collect()[0]
    np.testing.assert_allclose(d.world, T(1, 2, 3) @ S(2, 2, 2) @ T(1, 0, 0))
    lo, hi = d.mesh.bounds()
    np.testing.assert_allclose(hi, (0.5, 0.5, 0.5), atol=1e-6)
    assert scene.dialect == "hw3"


def test_meshes_are_cached_by_kind_and_size():
    scene = parse_scene(CAM + "cube 1\ncube 1\ncube 2\nsphere 0.5\nsphere 0.5\n")
    meshes = [n.mesh for n in scene.nodes]
    assert meshes[0] is meshes[1] and meshes[1] is not meshes[2]
    assert meshes[3] is meshes[4]
    assert scene.dialect == "hw2"


# ------------------------------------------------------------------------------------
# triangles


def test_tri_face_normal_and_object_space():
    text = CAM + ("vertex 0 0 0\nvertex 2 0 0\nvertex 0 3 0\n"
                  "translate 5 0 0\nrotate 0 1 0 90\ntri 0 1 2\ntri 0 2 1\n")
    scene = parse_scene(text)
    (d,) = scene.collect()[0]
    mesh = d.mesh
    assert len(mesh.triangles()) == 2
    tri = mesh.positions[mesh.triangles()]
    np.testing.assert_allclose(tri[0], [[0, 0, 0], [2, 0, 0], [0, 3, 0]])  # object space
    n = mesh.normals[mesh.triangles()]
    np.testing.assert_allclose(n[0], [[0, 0, 1]] * 3, atol=1e-6)  # counter-clockwise: +z
    np.testing.assert_allclose(n[1], [[0, 0, -1]] * 3, atol=1e-6)  # clockwise: -z
    rot_y90 = np.array([[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1.0]])
    np.testing.assert_allclose(d.world, T(5, 0, 0) @ rot_y90, atol=1e-12)


def test_tilted_triangle_normal():
    scene = parse_scene(CAM + "vertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\ntri 0 1 2\n")
    n = scene.collect()[0][0].mesh.normals
    np.testing.assert_allclose(n, [[1 / math.sqrt(3)] * 3] * 3, atol=1e-6)


def test_degenerate_tri_is_kept_with_default_normal():
    scene = parse_scene(CAM + "vertex 0 0 0\nvertex 1 1 1\nvertex 2 2 2\ntri 0 1 2\n")
    mesh = scene.collect()[0][0].mesh
    assert len(mesh.triangles()) == 1
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 3)


def test_trinormal_uses_given_normals():
    text = CAM + ("maxvertnorms 3\n"
                  "vertexnormal 0 0 0 1 0 0\nvertexnormal 1 0 0 0 2 0\nvertexnormal 0 1 0 0 0 1\n"
                  "trinormal 0 1 2\n")
    scene = parse_scene(text)
    mesh = scene.collect()[0][0].mesh
    np.testing.assert_allclose(mesh.positions[mesh.triangles()[0]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(mesh.normals[mesh.triangles()[0]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], atol=1e-6)
    assert scene.dialect == "hw3"


def test_tri_batches_split_on_transform_and_material_but_not_on_vertex():
    text = CAM + ("vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                  "tri 0 1 2\nvertex 1 1 0\ntri 1 3 2\n"      # one batch (a vertex line between)
                  "translate 0 0 1\ntri 0 1 2\n"              # new transform
                  "diffuse 1 0 0\ntri 0 1 2\ntri 0 1 2\n"     # new material
                  "cube 1\ntri 0 1 2\n")                      # another object in between
    scene = parse_scene(text)
    counts = [(n.mesh.name, len(n.mesh.triangles())) for n in scene.nodes]
    assert counts == [("triangles", 2), ("triangles", 1), ("triangles", 2), ("cube", 12), ("triangles", 1)]
    np.testing.assert_allclose(scene.nodes[1].matrix, T(0, 0, 1))
    assert scene.nodes[2].material.diffuse == (1, 0, 0)
    assert scene.nodes[0].material.diffuse == (0, 0, 0)


def test_lights_take_the_stack_top():
    text = CAM + "pushTransform\ntranslate 1 2 3\npoint 0 0 0 1 1 1\npopTransform\ndirectional 0 0 1 1 1 1\ncube 1\n"
    scene = parse_scene(text)
    placed = scene.lights
    np.testing.assert_allclose(placed[0].world_homogeneous(), (1, 2, 3, 1))
    np.testing.assert_allclose(placed[1].world, np.eye(4))


def test_hw2_point_light_divides_by_w_and_attenuation_state():
    scene = parse_scene(CAM + "light 2 4 6 2 1 1 1 1\nattenuation 0 1 0\npoint 0 0 0 1 1 1\ncube 1\n")
    first, second = (p.light for p in scene.lights)
    assert first.position == (1, 2, 3) and first.attenuation == (1, 0, 0)
    assert second.attenuation == (0, 1, 0)


# ------------------------------------------------------------------------------------
# dialects, syntax, extensions


def test_dialect_is_decided_by_commands_not_extension(tmp_path):
    hw3 = tmp_path / "looks_hw2.txt"
    hw3.write_text(CAM + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\ntri 0 1 2\n")
    assert load_scene(hw3).dialect == "hw3"
    hw2 = tmp_path / "looks_hw3.test"
    hw2.write_text(CAM + "light 0 0 1 0 1 1 1 1\ncube 1\n")
    s = load_scene(hw2)
    assert s.dialect == "hw2" and s.background == (0, 0, 1) and s.camera.near == 0.1
    neither = tmp_path / "neither.txt"
    neither.write_text(CAM + "mesh " + str(write_obj(tmp_path)) + "\n")
    assert load_scene(neither).dialect == "hw3"
    assert parse_scene(CAM + "sphere 0 0 0 1\n").dialect == "hw3"
    assert parse_scene(CAM + "sphere 1\n").dialect == "hw2"


def test_comments_blank_lines_and_crlf():
    text = ("# header\r\n\r\n   # indented comment\r\n"
            "size 20 10   # trailing comment\r\n"
            "camera 0 0 5 0 0 0 0 1 0 45\t# another\r\n"
            "cube 1 #\r\n")
    scene = parse_scene(text)
    assert scene.size == (20, 10)
    assert len(scene.nodes) == 1


def test_hash_inside_a_token_is_not_a_comment():
    with pytest.raises(SceneError, match=r"<string>:2: cube: '1#x' is not a number"):
        parse_scene(CAM + "cube 1#x\n")


def test_extensions_background_shading_illumination_roughness():
    text = CAM + ("background 0.1 0.2 0.3\nshading flat\nillumination torrance-sparrow\nroughness 0.3\n"
                  "diffuse 1 1 1 0.5\ncube 1\n")
    scene = parse_scene(text)
    m = scene.nodes[0].material
    assert scene.background == (0.1, 0.2, 0.3)
    assert (m.shading, m.illumination, m.roughness, m.diffuse) == ("flat", "torrance-sparrow", 0.3, (1, 1, 1))


def test_output_maxdepth_and_source():
    scene = parse_scene(CAM + "output out.PNG\nmaxdepth 3\ncube 1\n", path="some/dir/thing.test")
    assert scene.output == "out.PNG" and scene.maxdepth == 3
    assert scene.source == "some/dir/thing.test" and scene.name == "thing"


def write_obj(folder: Path) -> Path:
    p = folder / "tri.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
                 "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1/1 2/2/2 3/3/3\n")
    return p


def test_mesh_command_keeps_normals_and_texcoords(tmp_path):
    write_obj(tmp_path)
    scene_file = tmp_path / "m.txt"
    scene_file.write_text(CAM + "translate 1 0 0\ndiffuse 0 1 0\nmesh tri.obj  # relative to the scene file\n")
    scene = load_scene(scene_file)
    (node,) = scene.nodes
    mesh = node.mesh
    assert len(mesh.triangles()) == 1
    order = np.argsort(mesh.positions[:, 0] + 2 * mesh.positions[:, 1])
    np.testing.assert_allclose(mesh.normals[order], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], atol=1e-6)
    assert mesh.texcoords is not None
    np.testing.assert_allclose(mesh.texcoords[order], [[0, 0], [1, 0], [0, 1]], atol=1e-6)
    np.testing.assert_allclose(node.matrix, T(1, 0, 0))
    assert node.material.diffuse == (0, 1, 0)


def test_mesh_command_with_course_teapot_obj():
    shared("hw2/teapot.obj")
    scene = parse_scene(CAM + "mesh teapot.obj\n", path=str(HW2 / "x.txt"))
    mesh = scene.nodes[0].mesh
    assert len(mesh.triangles()) == 2464


def test_mesh_base_dir(tmp_path):
    write_obj(tmp_path)
    scene = parse_scene(CAM + "mesh tri.obj\n", base_dir=tmp_path)
    assert len(scene.nodes) == 1


# ------------------------------------------------------------------------------------
# errors: each names the file and line with a clear phrase


def error_text(tmp_path, text, name="bad.txt", lenient=False) -> str:
    p = tmp_path / name
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    with pytest.raises(SceneError) as info:
        load_scene(p, lenient=lenient)
    return str(info.value)


V3 = "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"

ERROR_CASES = {
    "too few": (CAM + "rotate 1 0 0\n", 2, "rotate expects 4 numbers (axis x y z, angle in degrees), got 3"),
    "too many": (CAM + "translate 1 2 3 4\n", 2, "translate expects 3 numbers (x y z), got 4"),
    "too many camera": ("camera 0 0 5 0 0 0 0 1 0 45 1\n", 1, "camera expects 10 numbers (eye x y z, center x y z"),
    "push args": (CAM + "pushTransform 1\n", 2, "pushTransform expects no arguments, got 1"),
    "light arity": (CAM + "light 0 0 1 0 1 1 1\n", 2, "light expects 8 numbers (position x y z w, colour r g b a), got 7"),
    "sphere arity": (CAM + "sphere 1 2\n", 2, "sphere expects 1 number (radius; HW2) or 4 numbers"),
    "not a number": (CAM + "translate 1 abc 3\n", 2, "translate: 'abc' is not a number"),
    "nan": (CAM + "scale 1 nan 1\n", 2, "scale: 'nan' is not a finite number"),
    "infinity": (CAM + "vertex 1 inf 0\n", 2, "vertex: 'inf' is not a finite number"),
    "overflow number": (CAM + "translate 1e400 0 0\n", 2, "translate: '1e400' is not a finite number"),
    "negative radius": (CAM + "sphere -1\n", 2, "sphere: radius must be positive, got -1"),
    "zero cube": (CAM + "cube 0\n", 2, "cube: size must be positive, got 0"),
    "zero teapot": (CAM + "teapot -0.5\n", 2, "teapot: size must be positive, got -0.5"),
    "hw3 sphere radius": (CAM + "sphere 0 0 0 0\n", 2, "sphere: radius must be positive, got 0"),
    "zero size": ("size 0 480\n" + CAM, 1, "size: width and height must be positive integers, got 0 480"),
    "fractional size": ("size 640.5 480\n" + CAM, 1, "size: width and height must be positive integers"),
    "pop empty": (CAM + "pushTransform\npopTransform\npopTransform\n", 4,
                  "popTransform without a matching pushTransform: the transform stack is empty"),
    "index out of range": (CAM + V3 + "tri 0 1 3\n", 5,
                           "tri: index 3 is out of range: the vertex pile has 3 vertices (valid indices are 0..2)"),
    "negative index": (CAM + V3 + "tri -1 1 2\n", 5, "tri: index -1 is out of range"),
    "index before vertices": (CAM + "tri 0 1 2\n", 2, "no vertex has been defined yet"),
    "fractional index": (CAM + V3 + "tri 0 1 1.5\n", 5, "tri: '1.5' is not an integer"),
    "trinormal range": (CAM + "vertexnormal 0 0 0 0 0 1\ntrinormal 0 0 1\n", 3,
                        "trinormal: index 1 is out of range: the vertexnormal pile has 1 vertexnormal"),
    "maxverts exceeded": (CAM + "maxverts 2\n" + V3, 5, "vertex: more vertices than maxverts 2 (line 2) allows"),
    "maxvertnorms exceeded": (CAM + "maxvertnorms 0\nvertexnormal 0 0 0 0 0 1\n", 3,
                              "more vertexnormals than maxvertnorms 0"),
    "negative maxverts": (CAM + "maxverts -3\n", 2, "maxverts: must not be negative, got -3"),
    "camera eye is center": ("camera 1 1 1 1 1 1 0 1 0 45\ncube 1\n", 1,
                             "degenerate camera: eye and center are the same point"),
    "camera up parallel": ("camera 0 0 5 0 0 0 0 0 1 45\ncube 1\n", 1,
                           "degenerate camera: the up vector (0 0 1) is parallel to the viewing direction"),
    "camera up zero": ("camera 0 0 5 0 0 0 0 0 0 45\ncube 1\n", 1, "degenerate camera: the up vector is zero"),
    "camera fovy": ("camera 0 0 5 0 0 0 0 1 0 180\ncube 1\n", 1,
                    "degenerate camera: fovy must be between 0 and 180 degrees, got 180"),
    "unknown command": (CAM + "foo 1 2 3\n", 2, "unknown command 'foo'"),
    "unknown with hint": (CAM + "pushtransform\n", 2, "unknown command 'pushtransform' (did you mean 'pushTransform'?)"),
    "zero rotation axis": (CAM + "rotate 0 0 0 45\n", 2, "rotate: the axis must not be the zero vector"),
    "zero scale": (CAM + "scale 1 0 1\n", 2, "scale: a zero factor flattens everything"),
    "negative colour": (CAM + "diffuse 1 -0.5 0\n", 2, "diffuse: colour components must not be negative"),
    "negative shininess": (CAM + "shininess -1\n", 2, "shininess: must be >= 0, got -1"),
    "bad roughness": (CAM + "roughness 0\n", 2, "roughness: must be in (0, 1], got 0"),
    "bad shading": (CAM + "shading smooth\n", 2, "shading: expects one of flat, gouraud, phong, got 'smooth'"),
    "bad attenuation": (CAM + "attenuation 0 0 0\n", 2, "attenuation: constant, linear and quadratic terms"),
    "negative attenuation": (CAM + "attenuation 1 -1 0\n", 2, "must be non-negative and not all zero"),
    "zero light direction": (CAM + "directional 0 0 0 1 1 1\n", 2, "directional: the direction must not be the zero"),
    "zero hw2 direction": (CAM + "light 0 0 0 0 1 1 1 1\n", 2, "light: a directional light (w = 0) needs a non-zero"),
    "too many lights": (CAM + "point 0 0 0 1 1 1\n" * (MAX_LIGHTS + 1), MAX_LIGHTS + 2,
                        f"point: too many lights: at most {MAX_LIGHTS} are supported"),
    "huge vertex": (CAM + "vertex 1e39 0 0\n", 2, "vertex: '1e39' is too large"),
    "transform overflow": (CAM + "scale 1e200 1e200 1e200\nscale 1e200 1 1\n", 3, "scale: the transform overflowed"),
    "missing mesh": (CAM + "mesh nowhere.obj\n", 2, "mesh: file not found: "),
    "no mesh path": (CAM + "mesh\n", 2, "mesh expects a file path"),
    "long line": (CAM + "translate " + "1 " * (MAX_LINE_LENGTH // 2 + 10) + "\n", 2, "line is too long"),
    "control characters": ("size 1 1\x01\x02\n", 1, "not a text scene file"),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_error_messages(tmp_path, case):
    text, line, phrase = ERROR_CASES[case]
    message = error_text(tmp_path, text)
    assert message.startswith(f"{tmp_path / 'bad.txt'}:{line}: "), message
    assert phrase in message, message


def test_parse_scene_errors_name_the_given_path():
    with pytest.raises(SceneError) as info:
        parse_scene(CAM + "rotate 1 0 0\n", path="here.test")
    err = info.value
    assert (err.path, err.line) == ("here.test", 2)
    assert str(err) == "here.test:2: rotate expects 4 numbers (axis x y z, angle in degrees), got 3"


def test_missing_mesh_names_resolved_path(tmp_path):
    message = error_text(tmp_path, CAM + "mesh sub/nowhere.obj\n")
    assert str((tmp_path / "sub" / "nowhere.obj").resolve()) in message or str(tmp_path / "sub" / "nowhere.obj") in message


def test_unreadable_mesh_file(tmp_path):
    (tmp_path / "junk.obj").write_text("this is not an obj file at all\n")
    message = error_text(tmp_path, CAM + "mesh junk.obj\n")
    assert message.startswith(f"{tmp_path / 'bad.txt'}:2: mesh: ") and "junk.obj" in message


@pytest.mark.parametrize("text", ["", "\n\n   \n", "# only a comment\n# and another\n"])
def test_empty_file(tmp_path, text):
    message = error_text(tmp_path, text)
    assert str(tmp_path / "bad.txt") in message and "empty scene: no camera and no geometry" in message


def test_nothing_to_draw_and_no_camera(tmp_path):
    message = error_text(tmp_path, "size 640 480\nambient 1 1 1\npoint 0 0 0 1 1 1\n")
    assert "empty scene: no camera and no geometry" in message


def test_geometry_without_camera(tmp_path):
    message = error_text(tmp_path, "size 640 480\ncube 1\n")
    assert str(tmp_path / "bad.txt") in message
    assert "no camera" in message and "add a line `camera" in message


def test_camera_without_geometry_is_allowed():
    scene = parse_scene(CAM)
    assert scene.nodes == [] and scene.camera is not None


def test_missing_file(tmp_path):
    p = tmp_path / "nope.txt"
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert str(info.value) == f"{p}: scene file not found" and info.value.line is None


def test_directory(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a scene file"


def test_binary_garbage(tmp_path):
    message = error_text(tmp_path, bytes(range(256)) * 4)
    assert str(tmp_path / "bad.txt") in message and "not a text scene file" in message


def test_not_utf8(tmp_path):
    message = error_text(tmp_path, "size 10 10\n# caf\xe9\n".encode("latin-1"))
    assert message.startswith(f"{tmp_path / 'bad.txt'}: not a text scene file")


def test_nul_bytes_in_text():
    with pytest.raises(SceneError, match=r"<string>:2: not a text scene file"):
        parse_scene(CAM + "cube\x001\n")


def test_utf8_bom_is_accepted(tmp_path):
    p = tmp_path / "bom.txt"
    p.write_bytes(b"\xef\xbb\xbf" + (CAM + "cube 1\n").encode())
    assert len(load_scene(p).nodes) == 1


def test_lenient_warns_and_skips_unknown_commands(tmp_path):
    p = tmp_path / "lenient.txt"
    p.write_text(CAM + "foo 1 2\ncube 1\n")
    with pytest.warns(SceneWarning, match=r"lenient\.txt:2: unknown command 'foo'"):
        scene = load_scene(p, lenient=True)
    assert len(scene.nodes) == 1
    with pytest.raises(SceneError, match="lenient.txt:2: unknown command 'foo'"):
        load_scene(p)


# ------------------------------------------------------------------------------------
# fuzz: nothing but SceneError escapes

try:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
except ImportError:  # only the fuzz tests need hypothesis
    st = None


def assert_only_scene_error(text, lenient):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            parse_scene(text, lenient=lenient)
        except SceneError:
            pass


DEMO_LINES = """size 500 500
camera 0 -2 2 0 0 0 0 1 1 30.0
light 0.6 0 0.1 0 1 0.5 0 1
light 0 -0.6 0.1 1 0.5 0.5 1 1
pushTransform
translate 0 0 -0.2
ambient 0.2 0.2 0.2 1
diffuse 0.5 0.5 0.5 1
specular 1 1 1 1
shininess 100
rotate 1 0 0 90
scale 1.0 1.0 0.025
cube 1.0
sphere 0.1
popTransform
maxverts 4
vertex -1 -1 0
vertex +1 -1 0
vertex +1 +1 0
vertexnormal 0 0 0 0 0 1
tri 0 1 2
trinormal 0 0 0
sphere 0 0 0 1
point 4 0 4 .5 .5 .5
directional 0 0 1 .5 .5 .5
attenuation 1 0.1 0.05
output out.png
maxdepth 5
background 0 0 0
shading flat
illumination phong
roughness 0.5
mesh missing.obj
# comment""".splitlines()

ODD_TOKENS = ["nan", "inf", "-inf", "-1", "0", "1e400", "1e39", "1e300", "abc", "#", "0x10", "1.5", "-0",
              "99999999999999999999", "1_0", "\u00a0", "+", ".", "e5", "pushTransform", "teapot", "\t", "\r"]


if st is not None:
    @st.composite
    def mutated_demo(draw):
        lines = draw(st.lists(st.sampled_from(DEMO_LINES), min_size=0, max_size=25))
        out = []
        for line in lines:
            toks = line.split()
            op = draw(st.integers(0, 5))
            if op == 1 and toks:
                del toks[draw(st.integers(0, len(toks) - 1))]
            elif op == 2:
                toks.insert(draw(st.integers(0, len(toks))), draw(st.sampled_from(ODD_TOKENS)))
            elif op == 3 and toks:
                toks[draw(st.integers(0, len(toks) - 1))] = draw(st.sampled_from(ODD_TOKENS))
            elif op == 4:
                toks.append(draw(st.text(max_size=8)))
            out.append(" ".join(toks))
        return draw(st.sampled_from(["\n", "\r\n", "\r"])).join(out)


    @settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(mutated_demo(), st.booleans())
    def test_fuzz_mutated_demo_lines(text, lenient):
        assert_only_scene_error(text, lenient)


    @settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.text(max_size=200), st.booleans())
    def test_fuzz_random_text(text, lenient):
        assert_only_scene_error(text, lenient)
else:

    def test_fuzz_needs_hypothesis():
        pytest.skip("hypothesis is not installed")
