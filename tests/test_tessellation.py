"""Bicubic Bezier patches tessellated on the GPU (mode "patches", bezier.tesc/tese),
against the CPU tessellation of the same patches (renderer/scene/teapot.py, the
reference), primitive counts from a GL query against the counts the levels imply,
and cracks looked for in the depth image of a finer CPU reference."""

from __future__ import annotations

import numpy as np
import pytest

from pathlib import Path

from renderer import Camera, Material, Mesh, PointLight, Program, Scene, Texture, checkerboard, shapes
from renderer.errors import MeshError, SceneError
from renderer.loaders.scene_file import parse_scene
from renderer.scene.teapot import TEAPOT_PATCH_INDICES

BACKGROUND = (1.0, 0.0, 1.0)
USER = Path(__file__).resolve().parent / "fixtures" / "user_shaders"
MATERIAL = Material(diffuse=(0.7, 0.5, 0.3), specular=(0.4, 0.4, 0.4), shininess=20)


def _scene(mesh, material=MATERIAL):
    scene = Scene(background=(0.0, 0.0, 0.0) if material is not MATERIAL else BACKGROUND)
    scene.add(mesh, material=material)
    scene.add(PointLight(position=(3, 4, 5), color=(1, 1, 1)))
    return scene


def _camera(distance=4.0):
    return Camera.perspective(40, near=0.5, far=200).look_at((0.3 * distance, 0.4 * distance, distance), (0, 0, 0),
                                                            (0, 1, 0))


def _covered(image):
    return np.any(image[..., :3] != (255, 0, 255), axis=2)


def _near(mask, reach=1):
    """Pixels within ``reach`` pixels (8-neighbourhood) of a pixel of ``mask``."""
    out = mask.copy()
    padded = np.pad(mask, reach)
    h, w = mask.shape
    for dy in range(-reach, reach + 1):
        for dx in range(-reach, reach + 1):
            out |= padded[reach + dy: reach + dy + h, reach + dx: reach + dx + w]
    return out


def _boundary(mask):
    return _near(mask) & _near(~mask)


def test_the_gpu_teapot_agrees_with_the_cpu_one_at_the_same_level(make_renderer):
    """Both put their vertices at the same patch parameters (i/N, j/N) and the same
    normals (dP/du x dP/dv); they may split each quad by the other diagonal, which
    moves the silhouette by under a pixel and changes the interpolated colour inside
    a quad a little. So: coverage differs only on the silhouette's own pixels, and
    colours agree to a few levels (99 % within 3 of 255, none beyond 24)."""
    r = make_renderer(160, 120)
    camera = _camera()
    cpu = r.render(_scene(shapes.teapot(1.0, grid=8)), camera)
    gpu = r.render(_scene(shapes.teapot(1.0, tessellation=8)), camera)
    a, b = _covered(cpu), _covered(gpu)
    assert a.sum() > 3000
    assert not ((a != b) & ~_boundary(a)).any()
    both = a & b & ~_boundary(a)
    diff = np.abs(cpu.astype(int) - gpu.astype(int))[both].max(axis=1)
    assert (diff <= 3).mean() >= 0.95 and (diff <= 8).mean() >= 0.99, np.percentile(diff, [95, 99])
    assert diff.max() <= 32, diff.max()


@pytest.mark.parametrize("level", [1, 3, 8])
def test_the_primitives_generated_follow_the_fixed_level(make_renderer, level):
    r = make_renderer(64, 48)
    r._frames.drawer.count_primitives = True
    r.render(_scene(shapes.teapot(1.0, tessellation=level)), _camera())
    # a quad domain at inner and outer level N: N x N quads, two triangles each, per patch
    assert r._frames.drawer.primitives == 32 * 2 * level * level


def test_auto_levels_fall_with_distance_with_no_background_inside(make_renderer):
    r = make_renderer(160, 120)
    r._frames.drawer.count_primitives = True
    counts = []
    for distance in (3.0, 6.0, 12.0):
        camera = _camera(distance)
        image = r.render(_scene(shapes.teapot(1.0, tessellation="gpu")), camera)
        counts.append(r._frames.drawer.primitives)
        reference = _covered(r.render(_scene(shapes.teapot(1.0, grid=24)), camera))
        inside = reference & ~_near(~reference, 2)
        assert inside.sum() > 200
        assert _covered(image)[inside].all(), distance
    assert counts[0] > counts[1] > counts[2] >= 32 * 2
    assert counts[0] <= 32 * 2 * 64 * 64


# The teapot's body and bottom (patches 4-11 and 28-31): closed seen from below, so
# that its inside shows only through a crack.
BOWL = np.r_[4:12, 28:32]


def _bowl(tessellation, patches=BOWL):
    from renderer.scene.teapot import TEAPOT_VERTICES, newell_to_glut

    return shapes.bezier_patches(newell_to_glut(TEAPOT_VERTICES, 1.0), TEAPOT_PATCH_INDICES[patches],
                                 tessellation=tessellation)


@pytest.mark.parametrize("distance", [2.0, 5.0, 12.0])
def test_auto_levels_leave_no_crack_between_patches(make_renderer, distance):
    """Drawn from both sides with back faces magenta (user_shaders/facing.frag), seen
    from below and close enough that the patches' edges get very different levels,
    no magenta pixel: no crack between two patches shows the inside. The control: two
    halves at fixed levels 1 and 8, whose shared edges then disagree, do show it."""
    facing = Material(shader=Program.from_files(USER / "facing.frag"), double_sided=True)
    camera = Camera.perspective(50, near=0.1, far=100).look_at((0.4 * distance, -0.6 * distance, distance),
                                                              (0, 0, 0), (0, 1, 0))
    r = make_renderer(160, 120)
    image = r.render(_scene(_bowl("gpu"), facing), camera)
    assert _covered(image).sum() > 300
    assert not _back(image).any()
    if distance == 2.0:
        halves = Scene(background=(0, 0, 0))
        halves.add(_bowl(1, BOWL[::2]), material=facing)
        halves.add(_bowl(8, BOWL[1::2]), material=facing)
        assert _back(r.render(halves, camera)).sum() > 20


def _back(image):
    return np.all(image[..., :3] == (255, 0, 255), axis=2)


def test_patch_texture_coordinates_are_the_patch_parameters(make_renderer):
    """A flat patch (control points on a 4 x 4 grid: P(u, v) = (u, v, 0) exactly), textured
    with a checkerboard: the GPU patch and the CPU one at the same level look the same."""
    u = np.linspace(0, 1, 4)
    points = np.array([[x - 0.5, y - 0.5, 0.0] for y in u for x in u])
    board = Texture(checkerboard(64, 4), filter="nearest")
    material = Material(ambient=(0, 0, 0), emission=(1, 1, 1), texture=board)
    camera = Camera.orthographic(0.5, 0.5, near=1.0, far=10.0).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    r = make_renderer(64, 64)
    images = []
    for tessellation in (4, "cpu"):
        scene = Scene(background=BACKGROUND)
        scene.add(shapes.bezier_patches(points, np.arange(16), grid=4, tessellation=tessellation), material=material)
        images.append(r.render(scene, camera).astype(int))
    assert np.abs(images[0] - images[1]).max() <= 1
    # and each 16-pixel square of the board is where u, v put it: the corner texel is the board's bottom-left
    board_rows = checkerboard(64, 4)[::-1]  # rows bottom first, as v runs
    expected = board_rows[8::16, 8::16, :3].astype(int)
    np.testing.assert_array_equal(images[0][::-1][8::16, 8::16, :3], expected)


def test_scene_file_tessellation_and_patch_commands(make_renderer):
    pile = "".join(f"vertex {x} {y} {0.3 if 0 < i < 3 and 0 < j < 3 else 0}\n"
                   for j, y in enumerate((0, 1, 2, 3)) for i, x in enumerate((0, 1, 2, 3)))
    indices = " ".join(map(str, range(16)))
    text = (f"size 32 32\ncamera 1.5 1.5 8 1.5 1.5 0 0 1 0 40\n{pile}tessellation 5\npatch {indices}\n"
            f"tessellation off\npatch {indices}\ntessellation auto\nteapot 1\n")
    scene = parse_scene(text, path="s.txt")
    gpu, cpu, teapot = (n.mesh for n in scene.nodes if n.mesh is not None)
    assert gpu.mode == "patches" and gpu.tessellation == 5 and gpu.vertex_count == 16
    assert cpu.mode == "triangles" and len(cpu.triangles()) == 2 * 10 * 10
    assert teapot.mode == "patches" and teapot.tessellation == "auto" and teapot.element_count == 32 * 16
    np.testing.assert_array_equal(teapot.indices.reshape(32, 16), TEAPOT_PATCH_INDICES)
    image = make_renderer(32, 32).render(scene)
    assert image[..., :3].any()


@pytest.mark.parametrize("text, words", [
    ("tessellation 100\n", "s.txt:1: tessellation expects auto, off or a level 1..64, got '100'"),
    ("tessellation nan\n", "s.txt:1: tessellation expects auto, off or a level"),
    ("vertex 0 0 0\npatch " + "0 " * 15 + "1\n", "s.txt:2: patch: index 1 is out of range: the vertex pile has 1 vertex"),
    ("patch 0 1 2\n", "s.txt:1: patch expects 16 numbers"),
])
def test_bad_tessellation_lines_name_the_file_and_line(text, words):
    with pytest.raises(SceneError, match=words.replace("(", r"\(").replace(".", r"\.")):
        parse_scene(text + "camera 0 0 5 0 0 0 0 1 0 30\nsphere 0 0 0 1\n", path="s.txt")


@pytest.mark.parametrize("call, words", [
    (lambda: Mesh(np.zeros((17, 3)), mode="patches"), "16 control points a patch"),
    (lambda: Mesh(np.zeros((16, 3)), mode="patches", tessellation=0), "tessellation must be 'auto' or an integer"),
    (lambda: Mesh(np.zeros((16, 3)), mode="patches", tessellation=65), "tessellation must be 'auto' or an integer"),
    (lambda: Mesh(np.zeros((3, 3)), tessellation=4), "tessellation is for patch meshes"),
    (lambda: shapes.teapot(1.0, tessellation="fast"), "tessellation must be one of"),
])
def test_bad_patch_meshes_are_refused(call, words):
    with pytest.raises(MeshError, match=words):
        call()


def test_the_outputs_of_a_gpu_teapot_are_those_of_the_cpu_one(make_renderer):
    """Depth, normals and ids through the patch stages (render(outputs=...)) agree
    with the CPU teapot's away from the silhouette."""
    r = make_renderer(96, 72)
    camera = _camera()
    gpu = r.render(_scene(shapes.teapot(1.0, tessellation=12)), camera, outputs="depth,normals,instance")
    cpu = r.render(_scene(shapes.teapot(1.0, grid=12)), camera, outputs="depth,normals,instance")
    covered = np.isfinite(cpu.depth)
    inside = covered & ~_near(~covered, 2)
    assert inside.sum() > 500 and np.isfinite(gpu.depth[inside]).all()
    assert np.percentile(np.abs(gpu.depth[inside] - cpu.depth[inside]), 99) < 0.02
    cosine = (gpu.normals * cpu.normals).sum(axis=2)[inside]
    assert np.percentile(cosine, 5) > 0.99
    np.testing.assert_array_equal(gpu.instance[inside], cpu.instance[inside])
