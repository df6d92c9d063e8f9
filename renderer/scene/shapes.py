"""Shapes with correct normals and texture coordinates, as :class:`~renderer.mesh.Mesh`.

Conventions: every shape is centred on the origin; shapes with an axis (sphere poles,
cylinder, cone, torus) use +y, the OpenGL "up"; texture coordinate (0, 0) is the
bottom-left of the image. Triangles are wound counter-clockwise seen from outside.
"""

from __future__ import annotations

import math

import numpy as np

from .analytic import Sphere
from .mesh import Mesh, MeshError

__all__ = ["cube", "sphere", "plane", "cylinder", "cone", "torus", "teapot", "bezier_patches"]

#: The ``tessellation`` words of :func:`teapot` and :func:`bezier_patches`.
TESSELLATIONS = ("cpu", "off", "gpu", "auto")


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise MeshError(f"{name} must be a positive number, got {value}")
    return value


def _count(name: str, value: int, minimum: int) -> int:
    if int(value) != value or value < minimum:
        raise MeshError(f"{name} must be an integer >= {minimum}, got {value}")
    return int(value)


def cube(size: float = 1.0) -> Mesh:
    """An axis-aligned cube of edge ``size`` (as ``glutSolidCube``), 24 vertices so
    each face has its own normal and a full 0..1 texture square."""
    h = _positive("cube size", size) / 2.0
    # (normal, u axis, v axis): u x v = normal, so corners go counter-clockwise.
    faces = [
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
        ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
        ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    pos, nrm, uv, idx = [], [], [], []
    for n, u, v in faces:
        n, u, v = (np.array(a, float) for a in (n, u, v))
        base = len(pos)
        for su, sv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            pos.append(h * (n + (2 * su - 1) * u + (2 * sv - 1) * v))
            nrm.append(n)
            uv.append((su, sv))
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return Mesh(pos, nrm, uv, indices=idx, name="cube", closed=True)


def sphere(radius: float = 1.0, slices: int = 20, stacks: int = 20) -> Mesh:
    """A UV sphere: ``slices`` around the +y axis, ``stacks`` from pole to pole
    (poles on +-y). u runs with longitude, v from the south pole (0) to the north (1).
    The mesh carries the exact sphere (``mesh.analytic``), which the ray tracer
    intersects instead of the triangles."""
    r = _positive("sphere radius", radius)
    slices = _count("sphere slices", slices, 3)
    stacks = _count("sphere stacks", stacks, 2)
    u = np.linspace(0.0, 1.0, slices + 1)
    v = np.linspace(0.0, 1.0, stacks + 1)
    uu, vv = np.meshgrid(u, v)  # rows: stacks, columns: slices
    theta = uu * 2.0 * math.pi  # longitude
    phi = vv * math.pi  # from the south pole
    n = np.stack([np.sin(phi) * np.sin(theta), -np.cos(phi), np.sin(phi) * np.cos(theta)], axis=-1)
    pos = (r * n).reshape(-1, 3)
    idx = _grid_indices(stacks, slices)
    return Mesh(pos, n.reshape(-1, 3), np.stack([uu, vv], -1).reshape(-1, 2), indices=_drop_degenerate(pos, idx), name="sphere",
                closed=True, analytic=Sphere((0.0, 0.0, 0.0), r))


def plane(width: float = 1.0, height: float = 1.0, segments: int = 1) -> Mesh:
    """A ``width`` x ``height`` rectangle in the xy plane facing +z, split into
    ``segments`` x ``segments`` quads."""
    w = _positive("plane width", width)
    h = _positive("plane height", height)
    s = _count("plane segments", segments, 1)
    t = np.linspace(0.0, 1.0, s + 1)
    uu, vv = np.meshgrid(t, t)
    pos = np.stack([(uu - 0.5) * w, (vv - 0.5) * h, np.zeros_like(uu)], -1).reshape(-1, 3)
    nrm = np.tile([0.0, 0.0, 1.0], (len(pos), 1))
    return Mesh(pos, nrm, np.stack([uu, vv], -1).reshape(-1, 2), indices=_grid_indices(s, s), name="plane", closed=False)


def cylinder(radius: float = 0.5, height: float = 1.0, slices: int = 32, caps: bool = True) -> Mesh:
    """A cylinder about the y axis from y = -height/2 to +height/2, with flat caps."""
    r = _positive("cylinder radius", radius)
    return _lathe([r, r], height, slices, caps=(caps, caps), name="cylinder")


def cone(radius: float = 0.5, height: float = 1.0, slices: int = 32, cap: bool = True) -> Mesh:
    """A cone about the y axis: base of ``radius`` at y = -height/2, apex at +height/2."""
    r = _positive("cone radius", radius)
    return _lathe([r, 0.0], height, slices, caps=(cap, False), name="cone")


def torus(major_radius: float = 1.0, minor_radius: float = 0.25, rings: int = 48, sides: int = 24) -> Mesh:
    """A torus around the y axis: a tube of ``minor_radius`` swept around a circle of
    ``major_radius`` in the xz plane."""
    R = _positive("torus major radius", major_radius)
    r = _positive("torus minor radius", minor_radius)
    rings = _count("torus rings", rings, 3)
    sides = _count("torus sides", sides, 3)
    u = np.linspace(0.0, 1.0, rings + 1)
    v = np.linspace(0.0, 1.0, sides + 1)
    uu, vv = np.meshgrid(u, v)
    theta = uu * 2 * math.pi  # around the y axis
    phi = vv * 2 * math.pi  # around the tube, starting outward, going up
    ring_dir = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], -1)
    n = np.cos(phi)[..., None] * ring_dir + np.sin(phi)[..., None] * np.array([0.0, 1.0, 0.0])
    pos = R * ring_dir + r * n
    # rows run around the tube (phi), columns around the axis (theta): with theta
    # increasing, (d/dtheta) x (d/dphi) points outward.
    idx = _grid_indices(sides, rings)
    return Mesh(pos.reshape(-1, 3), n.reshape(-1, 3), np.stack([uu, vv], -1).reshape(-1, 2), indices=idx, name="torus", closed=True)


def teapot(size: float = 1.0, grid: int = 10, tessellation="cpu") -> Mesh:
    """The Utah teapot from Newell's 32 Bezier patches, placed and sized as
    ``glutSolidTeapot(size)`` (y up, spout towards +x).

    ``tessellation``: ``"cpu"`` (or ``"off"``, the default) tessellates it here, each
    patch a ``grid`` x ``grid`` lattice; ``"gpu"`` (or ``"auto"``) gives a patch mesh
    (306 control points, 32 patches) that the GPU tessellates with a level per patch
    edge from its length on screen; an integer N gives the same at the fixed level N
    (each patch N x N quads, as ``grid=N`` on the CPU)."""
    from .teapot import TEAPOT_PATCH_INDICES, TEAPOT_VERTICES, newell_to_glut, tessellate_teapot

    s = _positive("teapot size", size)
    level = _gpu_level(tessellation)
    if level is not None:
        return Mesh(newell_to_glut(TEAPOT_VERTICES, s), indices=TEAPOT_PATCH_INDICES, mode="patches",
                    tessellation=level, name="teapot")
    g = _count("teapot grid", grid, 1)
    pos, nrm, uv, idx = tessellate_teapot(s, g)
    return Mesh(pos, nrm, uv, indices=idx, name="teapot")


def bezier_patches(control_points, indices=None, grid: int = 10, tessellation="cpu", name: str = "patches") -> Mesh:
    """Bicubic Bezier patches: ``control_points`` (N, 3) and ``indices`` (P, 16) into
    them (or, without indices, (P, 16, 3) or (P, 4, 4, 3) points), 16 a patch row by
    row (``k % 4`` along u, ``k // 4`` along v). ``tessellation`` as for
    :func:`teapot`: ``"cpu"`` a mesh of triangles here (``grid`` x ``grid`` quads a
    patch, normals from the derivatives, texture coordinates (u, v)), ``"gpu"`` /
    ``"auto"`` / N a patch mesh the GPU tessellates."""
    from .teapot import tessellate_patches

    level = _gpu_level(tessellation)
    points = np.asarray(control_points, dtype=np.float64)
    if indices is None:
        if points.ndim < 2 or points.shape[-1] != 3 or points.size % 48:
            raise MeshError(f"control_points must be (P, 16, 3) or (P, 4, 4, 3) without indices, got {points.shape}")
        points = points.reshape(-1, 3)
        indices = np.arange(len(points))
    idx = np.asarray(indices)
    if idx.size == 0 or idx.size % 16:
        raise MeshError(f"patch indices must be 16 a patch, got {idx.size}")
    if level is not None:
        return Mesh(points, indices=idx, mode="patches", tessellation=level, name=name)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise MeshError(f"control_points must be finite (N, 3), got {points.shape}")
    idx = idx.astype(np.int64).reshape(-1, 16)
    if idx.min() < 0 or idx.max() >= len(points):
        raise MeshError(f"patch index out of range: indices must be in 0..{len(points) - 1}")
    pos, nrm, uv, tri = tessellate_patches(points[idx].reshape(-1, 4, 4, 3), _count("grid", grid, 1))
    return Mesh(pos, nrm, uv, indices=tri, name=name)


def _gpu_level(tessellation):
    """None for CPU tessellation, else the patch mesh's level ("auto" or N)."""
    if isinstance(tessellation, str):
        if tessellation not in TESSELLATIONS:
            raise MeshError(f"tessellation must be one of {', '.join(TESSELLATIONS)} or a level 1..64, "
                            f"got {tessellation!r}")
        return None if tessellation in ("cpu", "off") else "auto"
    from .mesh import tessellation_level

    return tessellation_level(tessellation)


def _grid_indices(rows: int, cols: int) -> np.ndarray:
    """Two counter-clockwise triangles per cell of a (rows+1) x (cols+1) vertex grid
    laid out row-major, where the column index is the first surface parameter."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).reshape(-1)
    b = a + 1
    d = a + cols + 1
    e = d + 1
    return np.stack([a, b, e, a, e, d], axis=1).reshape(-1, 3)


def _drop_degenerate(pos: np.ndarray, tri: np.ndarray) -> np.ndarray:
    p = np.asarray(pos)
    area = np.linalg.norm(np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]), axis=1)
    return tri[area > 1e-12 * max(1.0, float(np.abs(p).max()) ** 2)]


def _lathe(radii, height, slices, caps, name) -> Mesh:
    """Side of a solid of revolution from bottom radius radii[0] to top radii[1]."""
    h = _positive(f"{name} height", height)
    slices = _count(f"{name} slices", slices, 3)
    r0, r1 = radii
    theta = np.linspace(0.0, 2 * math.pi, slices + 1)
    sx, sz = np.sin(theta), np.cos(theta)
    slope = (r0 - r1) / h  # outward normal tilts up when the radius shrinks
    nlen = math.sqrt(1.0 + slope * slope)
    pos, nrm, uv, idx = [], [], [], []
    for k, (y, r) in enumerate(((-h / 2, r0), (h / 2, r1))):
        for i in range(slices + 1):
            pos.append((r * sx[i], y, r * sz[i]))
            nrm.append((sx[i] / nlen, slope / nlen, sz[i] / nlen))
            uv.append((i / slices, k))
    for i in range(slices):
        a, b, d, e = i, i + 1, i + slices + 1, i + slices + 2
        if r1 > 0:  # a quad: two triangles
            idx += [(a, b, e), (a, e, d)]
        else:  # the top row is the apex: one triangle
            idx.append((a, b, e))
    if r1 == 0:  # apex normals: average of the two adjacent side directions
        for i in range(slices + 1):
            mid = theta[i] - math.pi / slices if i > 0 else theta[i] + math.pi / slices
            nrm[slices + 1 + i] = (math.sin(mid) / nlen, slope / nlen, math.cos(mid) / nlen)
    for (y, r, facing), on in zip(((-h / 2, r0, -1.0), (h / 2, r1, 1.0)), caps):
        if not on or r == 0:
            continue
        centre = len(pos)
        pos.append((0.0, y, 0.0))
        nrm.append((0.0, facing, 0.0))
        uv.append((0.5, 0.5))
        for i in range(slices + 1):
            pos.append((r * sx[i], y, r * sz[i]))
            nrm.append((0.0, facing, 0.0))
            uv.append((0.5 + 0.5 * sx[i], 0.5 + 0.5 * sz[i] * -facing))
        for i in range(slices):
            a, b = centre + 1 + i, centre + 2 + i
            idx.append((centre, a, b) if facing > 0 else (centre, b, a))
    closed = bool(caps[0] or radii[0] == 0) and bool(caps[1] or radii[1] == 0)
    return Mesh(pos, nrm, uv, indices=idx, name=name, closed=closed)
