"""Geometry as plain data: vertex arrays plus a primitive mode.

A :class:`Mesh` holds no OpenGL objects; the renderer uploads it once per context
(one vertex array object per mesh) the first time it is drawn. Its arrays are made
read-only so that the uploaded copy can never go stale.
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentTypeError, MeshError
from .analytic import ANALYTIC_SHAPES, Sphere

PRIMITIVE_MODES = (
    "points",
    "lines",
    "line_strip",
    "line_loop",
    "triangles",
    "triangle_strip",
    "triangle_fan",
)
TRIANGLE_MODES = ("triangles", "triangle_strip", "triangle_fan")


class Mesh:
    """Vertex arrays and a primitive mode.

    positions  (N, 3) float
    normals    (N, 3) float, optional; computed by area-weighted averaging of face
               normals for triangle modes when missing, (0, 0, 1) for points and lines
               (OpenGL's default current normal)
    texcoords  (N, 2) float, optional
    colors     (N, 3) or (N, 4) float in [0, 1], optional (replace the diffuse colour)
    indices    (M,) or (M, k) integers, optional; flattened in order
    mode       one of :data:`PRIMITIVE_MODES`
    analytic   an exact shape the triangles tessellate (a :class:`~renderer.scene.analytic.Sphere`
               in the mesh's coordinates), or None: the rasterizer draws the triangles, the
               ray tracer intersects the shape instead
    """

    def __init__(
        self,
        positions,
        normals=None,
        texcoords=None,
        colors=None,
        indices=None,
        mode: str = "triangles",
        name: str | None = None,
        analytic: Sphere | None = None,
    ):
        if mode not in PRIMITIVE_MODES:
            raise MeshError(f"unknown primitive mode {mode!r}; expected one of {', '.join(PRIMITIVE_MODES)}")
        self.mode = mode
        self.name = name
        if analytic is not None and not isinstance(analytic, ANALYTIC_SHAPES):
            raise ArgumentTypeError(f"analytic must be a renderer.scene.analytic.Sphere or None, "
                                    f"got {type(analytic).__name__}")
        self.analytic = analytic
        self._bounds = self._corners = self._closed = None
        self.positions = _array(positions, "positions", (3,), np.float32)
        n = len(self.positions)
        if n == 0:
            raise MeshError("a mesh needs at least one vertex")
        self.indices = None
        if indices is not None:
            idx = np.asarray(indices)
            if idx.size and not np.issubdtype(idx.dtype, np.integer):
                if not np.all(np.equal(np.mod(idx, 1), 0)):
                    raise MeshError("indices must be integers")
            idx = idx.astype(np.int64).reshape(-1)
            if idx.size == 0:
                raise MeshError("indices are empty: the mesh has nothing to draw")
            if idx.min() < 0 or idx.max() >= n:
                raise MeshError(f"index out of range: indices must be in 0..{n - 1}, got {idx.min()}..{idx.max()}")
            self.indices = _freeze(idx.astype(np.uint32))
        self.texcoords = None if texcoords is None else _array(texcoords, "texcoords", (2,), np.float32, n)
        self.colors = None
        if colors is not None:
            c = np.asarray(colors, dtype=np.float32)
            if c.ndim != 2 or c.shape[0] != n or c.shape[1] not in (3, 4):
                raise MeshError(f"colors must have shape ({n}, 3) or ({n}, 4), got {c.shape}")
            if c.shape[1] == 3:
                c = np.hstack([c, np.ones((n, 1), np.float32)])
            self.colors = _freeze(_finite(c, "colors"))
        if normals is None:
            if mode in TRIANGLE_MODES:
                normals = vertex_normals(self.positions, self.triangles())
            else:
                normals = np.tile(np.float32([0, 0, 1]), (n, 1))
        self.normals = _array(normals, "normals", (3,), np.float32, n)

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def element_count(self) -> int:
        """How many vertices a draw call processes (indices if indexed)."""
        return len(self.indices) if self.indices is not None else len(self.positions)

    def triangles(self) -> np.ndarray:
        """The mesh as a (T, 3) array of vertex indices (triangle modes only), with
        strips and fans unrolled in OpenGL's order."""
        if self.mode not in TRIANGLE_MODES:
            raise MeshError(f"mesh mode {self.mode!r} has no triangles")
        order = self.indices.astype(np.int64) if self.indices is not None else np.arange(len(self.positions))
        return triangles_from(order, self.mode)

    def bounds(self) -> np.ndarray:
        """Axis-aligned bounds as a (2, 3) array: minimum row, maximum row (computed
        once: the arrays are read-only)."""
        if self._bounds is None:
            used = self.positions if self.indices is None else self.positions[self.indices]
            self._bounds = np.vstack([used.min(axis=0), used.max(axis=0)]).astype(np.float64)
            self._bounds.setflags(write=False)
        return self._bounds

    @property
    def closed(self) -> bool:
        """Whether the mesh bounds a solid and faces out of it, so that its back
        faces can never be seen from outside: a triangle mode, every edge shared by
        exactly two triangles that run along it in opposite directions once
        vertices at the same position are merged (watertight and consistently
        wound), and a positive signed volume (counter-clockwise seen from outside).
        Decided once; the renderer culls the back faces of closed meshes."""
        if self._closed is None:
            self._closed = self.mode in TRIANGLE_MODES and _is_closed(self.positions, self.triangles())
        return self._closed

    def corners(self) -> np.ndarray:
        """The eight corners of :meth:`bounds` as homogeneous points, (8, 4)."""
        if self._corners is None:
            lo, hi = self.bounds()
            self._corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                      for z in (lo[2], hi[2])])
            self._corners.setflags(write=False)
        return self._corners

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return f"<Mesh{label} {self.mode} vertices={self.vertex_count} elements={self.element_count}>"


def _is_closed(positions: np.ndarray, triangles: np.ndarray) -> bool:
    """The test of :attr:`Mesh.closed`, on vertex positions and (T, 3) triangles.
    (trimesh's ``is_watertight`` and ``is_winding_consistent`` answer the same, but
    on a processed copy of the mesh with its caches: several times the memory of
    the arrays for a mesh of millions of triangles, at upload time.)"""
    if len(triangles) == 0:
        return False
    # Vertices closer than a millionth of the mesh's size are one (a sphere's seam
    # and poles repeat positions up to rounding).
    p64 = positions.astype(np.float64)
    lo = p64.min(axis=0)
    extent = float((p64.max(axis=0) - lo).max()) or 1.0
    cells = np.rint((p64 - lo) * (1e6 / extent)).astype(np.int64)  # each in 0 .. 1e6 < 2**20
    _, merged = np.unique((cells[:, 0] << 40) | (cells[:, 1] << 20) | cells[:, 2], return_inverse=True)
    tri = merged.reshape(-1)[triangles]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]  # drop degenerate
    if len(tri) < 4:
        return False
    n = np.int64(merged.max() + 1)
    a = tri.reshape(-1).astype(np.int64)
    b = tri[:, [1, 2, 0]].reshape(-1).astype(np.int64)
    edges = np.sort(a * n + b)
    if np.any(edges[1:] == edges[:-1]):
        return False  # a directed edge used twice: inconsistent winding or more than two faces
    if not np.array_equal(edges, np.sort(b * n + a)):
        return False  # an edge without its opposite: a hole (boundary edge)
    x, y, z = p64.T
    i, j, k = triangles.T
    volume = (x[i] * (y[j] * z[k] - z[j] * y[k]) + y[i] * (z[j] * x[k] - x[j] * z[k])
              + z[i] * (x[j] * y[k] - y[j] * x[k])).sum() / 6.0  # sum of the tetrahedra on the origin
    return bool(volume > 0)


def triangles_from(order: np.ndarray, mode: str) -> np.ndarray:
    """Unroll an element order into independent triangles as OpenGL assembles them."""
    order = np.asarray(order, dtype=np.int64)
    if mode == "triangles":
        k = len(order) // 3 * 3
        return order[:k].reshape(-1, 3)
    if len(order) < 3:
        return np.zeros((0, 3), np.int64)
    if mode == "triangle_strip":
        i = np.arange(len(order) - 2)
        a, b, c = order[i], order[i + 1], order[i + 2]
        odd = (i % 2) == 1  # odd triangles are (i+1, i, i+2) to keep the winding
        a2 = np.where(odd, b, a)
        b2 = np.where(odd, a, b)
        return np.stack([a2, b2, c], axis=1)
    if mode == "triangle_fan":
        i = np.arange(1, len(order) - 1)
        return np.stack([np.full_like(i, order[0]), order[i], order[i + 1]], axis=1)
    raise MeshError(f"mode {mode!r} has no triangles")


def vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Per-vertex normals: the sum of the (area-weighted, i.e. unnormalized cross
    product) normals of the faces around each vertex, normalized. Vertices on no face,
    or whose faces cancel, get (0, 0, 1)."""
    p = np.asarray(positions, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    acc = np.zeros_like(p)
    if len(t):
        fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
        for k in range(3):
            np.add.at(acc, t[:, k], fn)
    length = np.linalg.norm(acc, axis=1)
    ok = length > 1e-20
    out = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    out[ok] = acc[ok] / length[ok, None]
    return out.astype(np.float32)


def _array(values, name, tail, dtype, count=None) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise MeshError(f"{name} must be numeric: {exc}") from None
    if a.ndim == 1 and a.size % tail[0] == 0:
        a = a.reshape(-1, tail[0])
    if a.ndim != 2 or a.shape[1:] != tail:
        raise MeshError(f"{name} must have shape (N, {tail[0]}), got {a.shape}")
    if count is not None and len(a) != count:
        raise MeshError(f"{name} has {len(a)} rows but the mesh has {count} vertices")
    return _freeze(_finite(np.ascontiguousarray(a), name))


def _finite(a: np.ndarray, name: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        bad = int(np.argwhere(~np.isfinite(a))[0][0])
        raise MeshError(f"{name} contain NaN or infinity (first at vertex {bad})")
    return a


def _freeze(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a
