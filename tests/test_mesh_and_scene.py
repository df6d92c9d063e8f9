"""Meshes, shapes and the scene graph: pure data, no OpenGL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import Camera, DirectionalLight, Material, Mesh, MeshError, Node, PointLight, Scene, shapes, transforms as T
from renderer.scene.mesh import triangles_from, vertex_normals


def test_missing_normals_are_area_weighted_face_normals():
    # Vertex 0 is shared by a big triangle facing +z and a small one facing +x.
    p = [(0, 0, 0), (4, 0, 0), (0, 4, 0), (0, 0, -1), (0, 1, 0)]
    m = Mesh(p, indices=[0, 1, 2, 0, 3, 4])
    big, small = 8.0, 0.5  # triangle areas
    expected = np.array([small, 0, big]) / math.hypot(small, big)
    assert np.allclose(m.normals[0], expected, atol=1e-6)
    assert np.allclose(m.normals[1], [0, 0, 1])


def test_strips_and_fans_unroll_as_opengl_assembles_them():
    assert triangles_from(np.arange(5), "triangle_strip").tolist() == [[0, 1, 2], [2, 1, 3], [2, 3, 4]]
    assert triangles_from(np.arange(5), "triangle_fan").tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
    assert triangles_from(np.arange(7), "triangles").tolist() == [[0, 1, 2], [3, 4, 5]]


def test_strip_normals_are_consistent():
    # a flat strip in z = 0, wound counter-clockwise seen from +z
    p = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 2, 0)]
    m = Mesh(p, mode="triangle_strip")
    assert np.allclose(m.normals, [[0, 0, 1]] * 5)


def test_lines_and_points_get_the_default_normal():
    assert np.allclose(Mesh([(0, 0, 0), (1, 1, 1)], mode="lines").normals, [[0, 0, 1]] * 2)


@pytest.mark.parametrize("kwargs,match", [
    (dict(positions=[(0, 0, np.nan)]), "NaN"),
    (dict(positions=[(0, 0, 0)], indices=[0, 1]), "out of range"),
    (dict(positions=[(0, 0)]), "shape"),
    (dict(positions=np.zeros((0, 3))), "at least one vertex"),
    (dict(positions=[(0, 0, 0)], mode="quads"), "primitive mode"),
    (dict(positions=[(0, 0, 0)], colors=[(1, 1)]), "colors"),
])
def test_bad_mesh_data_is_refused(kwargs, match):
    with pytest.raises(MeshError, match=match):
        Mesh(**kwargs)


def test_mesh_arrays_are_read_only():
    m = shapes.cube()
    with pytest.raises(ValueError):
        m.positions[0, 0] = 5


@pytest.mark.parametrize("mesh,lo,hi", [
    (shapes.cube(2.0), (-1, -1, -1), (1, 1, 1)),
    (shapes.sphere(0.5, 16, 8), (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)),
    (shapes.plane(2, 4), (-1, -2, 0), (1, 2, 0)),
    (shapes.cylinder(0.5, 2.0, 64), (-0.5, -1, -0.5), (0.5, 1, 0.5)),
    (shapes.cone(1.0, 1.0, 64), (-1, -0.5, -1), (1, 0.5, 1)),
    (shapes.torus(1.0, 0.25), (-1.25, -0.25, -1.25), (1.25, 0.25, 1.25)),
    (shapes.teapot(1.0), (-1.5, -0.75, -1.0), (1.72, 0.825, 1.0)),
])
def test_shapes_have_their_documented_size(mesh, lo, hi):
    b = mesh.bounds()
    assert np.allclose(b[0], lo, atol=0.01) and np.allclose(b[1], hi, atol=0.01)


@pytest.mark.parametrize("mesh", [shapes.cube(), shapes.sphere(1, 20, 20), shapes.plane(), shapes.cylinder(),
                                  shapes.cone(), shapes.torus(), shapes.teapot()], ids=lambda m: m.name)
def test_shapes_have_unit_outward_normals_and_ccw_triangles(mesh):
    n = mesh.normals.astype(float)
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    t = mesh.triangles()
    p = mesh.positions.astype(float)
    face = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    agree = np.einsum("ij,ij->i", face, n[t].sum(axis=1)) > 0
    assert agree.mean() > 0.99
    assert mesh.texcoords is not None and mesh.texcoords.min() >= 0 and mesh.texcoords.max() <= 1


def test_sphere_normals_are_radial_and_poles_on_y():
    s = shapes.sphere(2.0, 20, 20)
    assert np.allclose(s.normals * 2.0, s.positions, atol=1e-5)
    assert np.isclose(s.positions[:, 1].max(), 2.0) and np.isclose(s.positions[:, 1].min(), -2.0)


def test_cube_faces_have_per_face_normals():
    c = shapes.cube(1.0)
    assert c.vertex_count == 24
    for axis in range(3):
        on_face = np.isclose(c.positions[:, axis], 0.5)
        # vertices on the +axis face have normal +axis only if they belong to that face
        assert np.sum(np.isclose(c.normals[on_face, axis], 1)) == 4


def test_scene_traversal_composes_parent_and_child():
    scene = Scene()
    parent = Node(matrix=T.translate(1, 0, 0))
    child = parent.add(Node(mesh=shapes.cube(), matrix=T.rotate((0, 0, 1), 90)))
    grandchild = child.add(Node(light=PointLight((1, 0, 0))))
    scene.add(parent)
    worlds = {id(n): w for n, w in scene.traverse()}
    assert np.allclose(worlds[id(child)], T.translate(1, 0, 0) @ T.rotate((0, 0, 1), 90))
    drawables, lights, _ = scene.collect()
    assert len(drawables) == 1 and len(lights) == 1
    assert np.allclose(lights[0].world_homogeneous(), [1, 1, 0, 1])  # (1,0,0) rotated to (0,1,0), then +x
    assert lights[0].light is grandchild.light


def test_scene_add_wraps_plain_objects():
    scene = Scene()
    node = scene.add(shapes.sphere(), matrix=T.scale(2, 2, 2))
    assert node.material is not None  # a default material
    scene.add(DirectionalLight((0, 1, 0)))
    scene.add(Camera.perspective(45))
    d, l, c = scene.collect()
    assert len(d) == len(l) == len(c) == 1
    assert np.allclose(scene.bounds(), [[-2, -2, -2], [2, 2, 2]], atol=1e-6)
    with pytest.raises(TypeError):
        scene.add("teapot")


@pytest.mark.parametrize("build", [
    lambda: Material(diffuse=(-1, 0, 0)),
    lambda: Material(shininess=-2),
    lambda: Material(shading="smooth"),
    lambda: PointLight(attenuation=(0, 0, 0)),
    lambda: DirectionalLight((0, 0, 0)),
    lambda: Camera.perspective(190),
])
def test_bad_plain_data_is_refused(build):
    with pytest.raises(ValueError):
        build()
