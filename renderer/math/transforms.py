"""The matrices of OpenGL and GLU, as pure numpy.

Convention: column vectors, ``p' = M @ p``, 4x4 ``float64`` arrays. Every function
builds exactly the matrix that the OpenGL 2.1 / GLU 1.3 reference pages define for
the call it is named after (``glTranslate``, ``glRotate``, ``glScale``, ``gluLookAt``,
``gluPerspective``, ``glOrtho``, ``glFrustum``, ``glViewport``), so a product of them
reads in the same order as the calls in a C program: the last matrix given is the
first applied to a vertex.

Nothing here needs an OpenGL context.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import ArgumentError
from .checks import vector

__all__ = [
    "identity",
    "translate",
    "rotate",
    "scale",
    "look_at",
    "perspective",
    "ortho",
    "frustum",
    "viewport",
    "normal_matrix",
    "project",
    "Projection",
]


def _finite(*values: float) -> None:
    for v in values:
        if not math.isfinite(v):
            raise ArgumentError(f"matrix parameters must be finite, got {v}")


def identity() -> np.ndarray:
    """The 4x4 identity."""
    return np.eye(4)


def translate(x: float, y: float, z: float) -> np.ndarray:
    """``glTranslate(x, y, z)``."""
    _finite(x, y, z)
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scale(x: float, y: float, z: float) -> np.ndarray:
    """``glScale(x, y, z)``."""
    _finite(x, y, z)
    return np.diag([float(x), float(y), float(z), 1.0])


def rotate(axis, degrees: float) -> np.ndarray:
    """``glRotate(degrees, x, y, z)``: counter-clockwise about ``axis`` (normalized here)
    when looking from the tip of the axis towards the origin."""
    a = vector(axis, "rotation axis")
    n = np.linalg.norm(a)
    if n == 0.0:
        raise ArgumentError("rotation axis must not be the zero vector")
    _finite(degrees)
    x, y, z = a / n
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    k = 1.0 - c
    m = np.eye(4)
    m[:3, :3] = (
        (x * x * k + c, x * y * k - z * s, x * z * k + y * s),
        (y * x * k + z * s, y * y * k + c, y * z * k - x * s),
        (x * z * k - y * s, y * z * k + x * s, z * z * k + c),
    )
    return m


def look_at(eye, center, up) -> np.ndarray:
    """``gluLookAt``: the view matrix of an eye at ``eye`` looking at ``center``.

    ``up`` need not be orthogonal to the view direction, only not parallel to it.
    """
    eye = vector(eye, "eye")
    center = vector(center, "center")
    up = vector(up, "up")
    f = center - eye
    fn = np.linalg.norm(f)
    if fn == 0.0:
        raise ArgumentError("look_at: eye and center are the same point")
    un = np.linalg.norm(up)
    if un == 0.0:
        raise ArgumentError("look_at: up vector is the zero vector")
    f = f / fn
    s = np.cross(f, up / un)
    sn = np.linalg.norm(s)
    if sn < 1e-12:
        raise ArgumentError("look_at: up vector is parallel to the viewing direction")
    s = s / sn
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3] = s
    m[1, :3] = u
    m[2, :3] = -f
    return m @ translate(-eye[0], -eye[1], -eye[2])


def perspective(fovy_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """``gluPerspective``: ``fovy_degrees`` is the vertical field of view."""
    _finite(fovy_degrees, aspect, near, far)
    if not 0.0 < fovy_degrees < 180.0:
        raise ArgumentError(f"perspective: fovy must be in (0, 180) degrees, got {fovy_degrees}")
    if aspect <= 0.0:
        raise ArgumentError(f"perspective: aspect must be positive, got {aspect}")
    if near <= 0.0 or far <= 0.0 or near == far:
        raise ArgumentError(f"perspective: need 0 < near != far, got near={near}, far={far}")
    f = 1.0 / math.tan(math.radians(fovy_degrees) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def ortho(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """``glOrtho``."""
    _finite(left, right, bottom, top, near, far)
    if left == right or bottom == top or near == far:
        raise ArgumentError("ortho: left/right, bottom/top and near/far must differ")
    m = np.eye(4)
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    return m


def frustum(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """``glFrustum``."""
    _finite(left, right, bottom, top, near, far)
    if near <= 0.0 or far <= 0.0 or near == far:
        raise ArgumentError(f"frustum: need 0 < near != far, got near={near}, far={far}")
    if left == right or bottom == top:
        raise ArgumentError("frustum: left/right and bottom/top must differ")
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * near / (right - left)
    m[1, 1] = 2.0 * near / (top - bottom)
    m[0, 2] = (right + left) / (right - left)
    m[1, 2] = (top + bottom) / (top - bottom)
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def viewport(x: float, y: float, width: float, height: float, near: float = 0.0, far: float = 1.0) -> np.ndarray:
    """The map ``glViewport(x, y, w, h)`` with ``glDepthRange(near, far)`` applies to
    normalized device coordinates: ``xw = (xd + 1) w/2 + x``, ``yw = (yd + 1) h/2 + y``,
    ``zw = (far - near)/2 zd + (far + near)/2``. Window ``y`` counts up from the bottom row."""
    _finite(x, y, width, height, near, far)
    m = np.eye(4)
    m[0, 0] = width / 2.0
    m[1, 1] = height / 2.0
    m[2, 2] = (far - near) / 2.0
    m[0, 3] = x + width / 2.0
    m[1, 3] = y + height / 2.0
    m[2, 3] = (far + near) / 2.0
    return m


def normal_matrix(m) -> np.ndarray:
    """The matrix that transforms normals for ``m``: the inverse transpose of its upper
    3x3 block (returned as 3x3)."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape not in ((4, 4), (3, 3)):
        raise ArgumentError(f"normal_matrix expects a 4x4 or 3x3 matrix, got shape {a.shape}")
    upper = a[:3, :3]
    try:
        return np.linalg.inv(upper).T
    except np.linalg.LinAlgError:
        raise ArgumentError("normal_matrix: matrix is singular (a scale of zero?)") from None


class Projection(NamedTuple):
    """Every stage of the vertex pipeline for a set of points (each ``(N, 4)`` or
    ``(N, 3)``): eye and clip coordinates are homogeneous, NDC and window are not."""

    eye: np.ndarray
    clip: np.ndarray
    ndc: np.ndarray
    window: np.ndarray


def project(points, model, view, proj, viewport_) -> Projection:
    """Run points through the pipeline the course teaches:
    object -> (model) world -> (view) eye -> (projection) clip -> (divide by w) NDC ->
    (viewport) window.

    ``points`` is ``(3,)`` or ``(N, 3)`` (or homogeneous ``(N, 4)``); ``viewport_`` is
    ``(x, y, width, height)`` or a 4x4 matrix from :func:`viewport`. Window ``y`` counts
    from the bottom of the framebuffer, as in OpenGL; pixel ``(i, j)`` covers
    ``[i, i+1) x [j, j+1)`` and has its centre at ``(i + 0.5, j + 0.5)``.
    """
    p = np.asarray(points, dtype=np.float64)
    single = p.ndim == 1
    p = np.atleast_2d(p)
    if p.shape[1] == 3:
        p = np.hstack([p, np.ones((p.shape[0], 1))])
    elif p.shape[1] != 4:
        raise ArgumentError(f"points must have 3 or 4 components, got {p.shape[1]}")
    vp = np.asarray(viewport_, dtype=np.float64)
    if vp.shape == (4,):
        vp = viewport(*vp)
    elif vp.shape != (4, 4):
        raise ArgumentError("viewport must be (x, y, width, height) or a 4x4 matrix")
    eye = p @ (np.asarray(view, float) @ np.asarray(model, float)).T
    clip = eye @ np.asarray(proj, float).T
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :3] / clip[:, 3:4]
    window = (np.hstack([ndc, np.ones((ndc.shape[0], 1))]) @ vp.T)[:, :3]
    if single:
        return Projection(eye[0], clip[0], ndc[0], window[0])
    return Projection(eye, clip, ndc, window)
