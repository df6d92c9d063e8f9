"""The matrices against the OpenGL/GLU reference pages' formulas, written out here by
hand, and against pyrr (an independent, row-major implementation)."""

from __future__ import annotations

import math

import numpy as np
import pyrr
import pytest

from renderer import MatrixStack, MatrixStackError, transforms as T


def test_translate_scale_are_the_gl_matrices():
    assert np.array_equal(T.translate(1, 2, 3), [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    assert np.array_equal(T.scale(2, 3, 4), np.diag([2, 3, 4, 1]))
    p = T.translate(1, 2, 3) @ [1, 1, 1, 1]
    assert np.allclose(p, [2, 3, 4, 1])


@pytest.mark.parametrize("axis,deg,vec,expected", [
    ((0, 0, 1), 90, (1, 0, 0), (0, 1, 0)),   # counter-clockwise about +z
    ((1, 0, 0), 90, (0, 1, 0), (0, 0, 1)),
    ((0, 1, 0), 90, (0, 0, 1), (1, 0, 0)),
    ((0, 0, 5), 180, (1, 2, 0), (-1, -2, 0)),  # axis is normalized
    ((1, 1, 1), 120, (1, 0, 0), (0, 1, 0)),    # cyclic permutation of the axes
])
def test_rotate_direction(axis, deg, vec, expected):
    assert np.allclose(T.rotate(axis, deg)[:3, :3] @ vec, expected, atol=1e-12)


def test_rotate_matches_glrotate_formula_and_pyrr():
    axis = np.array([0.3, -0.5, 0.8])
    x, y, z = axis / np.linalg.norm(axis)
    a = math.radians(37.0)
    c, s = math.cos(a), math.sin(a)
    # The glRotate reference page's matrix, verbatim.
    gl = np.array([
        [x * x * (1 - c) + c, x * y * (1 - c) - z * s, x * z * (1 - c) + y * s, 0],
        [y * x * (1 - c) + z * s, y * y * (1 - c) + c, y * z * (1 - c) - x * s, 0],
        [x * z * (1 - c) - y * s, y * z * (1 - c) + x * s, z * z * (1 - c) + c, 0],
        [0, 0, 0, 1],
    ])
    m = T.rotate(axis, 37.0)
    assert np.allclose(m, gl, atol=1e-15)
    assert np.allclose(m, pyrr.matrix44.create_from_axis_rotation(axis / np.linalg.norm(axis), a).T, atol=1e-12)


def test_look_at_is_glulookat():
    eye, center, up = np.array([1.0, 2.0, 5.0]), np.array([0.0, 0.5, 0.0]), np.array([0.1, 1.0, 0.2])
    f = (center - eye) / np.linalg.norm(center - eye)
    s = np.cross(f, up / np.linalg.norm(up))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    M = np.eye(4)
    M[0, :3], M[1, :3], M[2, :3] = s, u, -f
    expected = M @ T.translate(*(-eye))
    m = T.look_at(eye, center, up)
    assert np.allclose(m, expected, atol=1e-14)
    assert np.allclose(m, pyrr.matrix44.create_look_at(eye, center, up).T, atol=1e-12)
    # The eye goes to the origin and the centre onto the -z axis.
    assert np.allclose(m @ [*eye, 1], [0, 0, 0, 1], atol=1e-12)
    c = m @ [*center, 1]
    assert np.allclose(c[:2], 0, atol=1e-12) and c[2] < 0


def test_look_at_up_need_not_be_orthogonal():
    a = T.look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    b = T.look_at((0, 0, 5), (0, 0, 0), (0, 1, -3))
    assert np.allclose(a, b)


@pytest.mark.parametrize("eye,center,up", [((1, 1, 1), (1, 1, 1), (0, 1, 0)), ((0, 0, 5), (0, 0, 0), (0, 0, 1)),
                                           ((0, 0, 5), (0, 0, 0), (0, 0, 0))])
def test_look_at_degenerate(eye, center, up):
    with pytest.raises(ValueError):
        T.look_at(eye, center, up)


def test_perspective_is_gluperspective():
    fovy, aspect, n, f = 30.0, 1.5, 0.1, 99.0
    ff = 1.0 / math.tan(math.radians(fovy) / 2)
    expected = np.array([[ff / aspect, 0, 0, 0], [0, ff, 0, 0],
                         [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)], [0, 0, -1, 0]])
    m = T.perspective(fovy, aspect, n, f)
    assert np.allclose(m, expected)
    assert np.allclose(m, pyrr.matrix44.create_perspective_projection(fovy, aspect, n, f).T)
    # The near plane maps to z_ndc = -1 and the far plane to +1.
    for z, zn in ((-n, -1.0), (-f, 1.0)):
        c = m @ [0, 0, z, 1]
        assert c[2] / c[3] == pytest.approx(zn)


@pytest.mark.parametrize("bad", [(0, 1, 0.1, 10), (180, 1, 0.1, 10), (45, 0, 0.1, 10), (45, 1, 0, 10), (45, 1, 1, 1)])
def test_perspective_rejects_bad_parameters(bad):
    with pytest.raises(ValueError):
        T.perspective(*bad)


def test_ortho_and_frustum_are_the_gl_matrices():
    l, r, b, t, n, f = -2.0, 3.0, -1.0, 4.0, 0.5, 20.0
    o = np.array([[2 / (r - l), 0, 0, -(r + l) / (r - l)], [0, 2 / (t - b), 0, -(t + b) / (t - b)],
                  [0, 0, -2 / (f - n), -(f + n) / (f - n)], [0, 0, 0, 1]])
    assert np.allclose(T.ortho(l, r, b, t, n, f), o)
    assert np.allclose(T.ortho(l, r, b, t, n, f), pyrr.matrix44.create_orthogonal_projection(l, r, b, t, n, f).T)
    fr = np.array([[2 * n / (r - l), 0, (r + l) / (r - l), 0], [0, 2 * n / (t - b), (t + b) / (t - b), 0],
                   [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)], [0, 0, -1, 0]])
    assert np.allclose(T.frustum(l, r, b, t, n, f), fr)
    # A symmetric frustum is the perspective of the same field of view.
    top = 0.1 * math.tan(math.radians(25))
    assert np.allclose(T.frustum(-top * 2, top * 2, -top, top, 0.1, 50), T.perspective(50, 2, 0.1, 50))


def test_viewport_maps_ndc_corners_to_pixel_edges():
    vp = T.viewport(10, 20, 640, 480)
    assert np.allclose(vp @ [-1, -1, -1, 1], [10, 20, 0, 1])
    assert np.allclose(vp @ [1, 1, 1, 1], [650, 500, 1, 1])
    assert np.allclose(vp @ [0, 0, 0, 1], [330, 260, 0.5, 1])


def test_normal_matrix_keeps_normals_perpendicular_under_non_uniform_scale():
    m = T.rotate((0, 0, 1), 30) @ T.scale(4, 1, 1)
    tangent = np.array([1.0, -1.0, 0.0])  # on the plane x + y = 0, normal (1, 1, 0)
    normal = np.array([1.0, 1.0, 0.0])
    t2 = m[:3, :3] @ tangent
    n2 = T.normal_matrix(m) @ normal
    assert abs(np.dot(t2, n2)) < 1e-12
    assert not abs(np.dot(t2, m[:3, :3] @ normal)) < 1e-3  # the plain matrix would be wrong
    assert np.allclose(T.normal_matrix(m), np.linalg.inv(m[:3, :3]).T)


def test_project_chain():
    model = T.translate(0, 0, -5)
    view = np.eye(4)
    proj = T.perspective(90, 1, 1, 10)
    p = T.project([1, 0, 0], model, view, proj, (0, 0, 100, 100))
    assert np.allclose(p.eye, [1, 0, -5, 1])
    assert np.allclose(p.clip[3], 5)  # w_clip = -z_eye
    assert np.allclose(p.ndc[:2], [0.2, 0])
    assert np.allclose(p.window[:2], [60, 50])
    many = T.project(np.zeros((7, 3)), model, view, proj, T.viewport(0, 0, 100, 100))
    assert many.window.shape == (7, 3)


def test_matrix_stack_right_multiplies():
    s = MatrixStack()
    s.translate(1, 0, 0)
    s.rotate((0, 0, 1), 90)
    # Last given, first applied: rotate (1,0,0) to (0,1,0), then translate.
    assert np.allclose(s.top @ [1, 0, 0, 1], [1, 1, 0, 1])
    s.push()
    s.scale(2, 2, 2)
    assert np.allclose(s.top, T.translate(1, 0, 0) @ T.rotate((0, 0, 1), 90) @ T.scale(2, 2, 2))
    s.pop()
    assert np.allclose(s.top, T.translate(1, 0, 0) @ T.rotate((0, 0, 1), 90))
    s.load(T.scale(3, 3, 3)).mult(T.translate(1, 1, 1))
    assert np.allclose(s.top @ [0, 0, 0, 1], [3, 3, 3, 1])
    top = s.top
    top[0, 0] = 99  # top is a copy
    assert s.top[0, 0] == 3
    with pytest.raises(MatrixStackError):
        s.pop()
    assert len(s) == 1
