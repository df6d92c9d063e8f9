"""Geometry as plain data: vertex arrays plus a primitive mode.

A :class:`Mesh` holds no OpenGL objects; the renderer uploads it once per context
(one vertex array object per mesh) the first time it is drawn. Its arrays are made
read-only so that the uploaded copy can never go stale.
"""

from __future__ import annotations

import contextlib
import logging
import threading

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
    "patches",
)
TRIANGLE_MODES = ("triangles", "triangle_strip", "triangle_fan")
PATCH_SIZE = 16  # control points of a bicubic Bezier patch
MAX_TESSELLATION = 64  # the least GL_MAX_TESS_GEN_LEVEL that GL 4.0 guarantees
# Objects drawn by one instanced call at most: their materials fill one uniform block
# of 256 x 64 bytes, the 16 KiB that every GL guarantees (GL_MAX_UNIFORM_BLOCK_SIZE).
MAX_INSTANCES = 256


class Mesh:
    """Vertex arrays and a primitive mode.

    positions  (N, 3) float
    normals    (N, 3) float, optional; computed by area-weighted averaging of face
               normals for triangle modes when missing, (0, 0, 1) for points and lines
               (OpenGL's default current normal)
    texcoords  (N, 2) float, optional
    colors     (N, 3) or (N, 4) float in [0, 1], optional (replace the diffuse colour
               of a course Material, multiply a PbrMaterial's base colour)
    tangents   (N, 4) float, optional: xyz the direction of increasing u, w = +-1
               the handedness (bitangent = w cross(normal, tangent)), as glTF's
               TANGENT; used by normal maps
    texcoords1 (N, 2) float, optional: a second set of texture coordinates
    indices    (M,) or (M, k) integers, optional; flattened in order
    mode       one of :data:`PRIMITIVE_MODES`; ``"patches"``: bicubic Bezier patches,
               16 control points each (row by row: ``k % 4`` runs along the patch
               parameter u, ``k // 4`` along v), tessellated on the GPU, their
               normals from the patch derivatives and texture coordinates (u, v)
    closed     whether the mesh bounds a solid, facing out (:attr:`closed`): ``None``
               (the default) decides it from the triangles on first use; a maker
               that knows (the shapes) says so, which costs nothing
    tessellation  for patches: ``"auto"`` (the default: each patch edge split by
               its projected length in pixels, up to :data:`MAX_TESSELLATION`) or
               a fixed level 1 .. 64 (each patch an N x N grid of quads)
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
        tessellation=None,
        closed: bool | None = None,
        tangents=None,
        texcoords1=None,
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
        if closed is not None and not isinstance(closed, bool):
            raise MeshError(f"closed must be True, False or None (decided from the triangles), got {closed!r}")
        self._bounds = self._corners = None
        self._closed = closed if mode in TRIANGLE_MODES else (False if closed is not None else None)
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
        self.tessellation = None
        if mode == "patches":
            if self.element_count % PATCH_SIZE:
                raise MeshError(f"a patch mesh needs {PATCH_SIZE} control points a patch, "
                                f"got {self.element_count} (not a multiple of {PATCH_SIZE})")
            self.tessellation = tessellation_level("auto" if tessellation is None else tessellation)
        elif tessellation is not None:
            raise MeshError(f"tessellation is for patch meshes (mode 'patches'), not {mode!r}")
        self.tangents = None if tangents is None else _array(tangents, "tangents", (4,), np.float32, n)
        self.texcoords1 = None if texcoords1 is None else _array(texcoords1, "texcoords1", (2,), np.float32, n)

    @classmethod
    def from_trimesh(cls, mesh, name: str | None = None, smooth: bool = True) -> "Mesh":
        """A ``trimesh.Trimesh`` as a Mesh: its vertices, faces, vertex normals
        (the file's, or trimesh's area-weighted ones), texture coordinates (when it
        has one pair per vertex) and colours: vertex colours (as PLY files have
        them) and face colours (each face's corners get its colour, so faces no
        longer share vertices). ``smooth=False`` (as pyrender's) gives every face
        its own three vertices with the face's normal (flat shading). Its material
        is not part of a Mesh: see :meth:`renderer.Scene.from_trimesh`. trimesh's
        log messages (a traceback when scipy is missing, after which it computes
        the normals without it) are silenced."""
        import trimesh

        if not isinstance(mesh, trimesh.Trimesh):
            raise MeshError(f"Mesh.from_trimesh expects a trimesh.Trimesh, got {type(mesh).__name__}")
        if not isinstance(smooth, (bool, np.bool_)):
            raise ArgumentTypeError(f"smooth must be True or False, got {type(smooth).__name__}")
        if len(mesh.vertices) == 0 or len(mesh.faces) == 0:
            raise MeshError("the trimesh has no triangles")
        positions = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, np.int64)
        bad = first_bad_vertex(positions)
        if bad is not None:
            raise MeshError(bad_vertex_message(positions, bad))
        with quiet_trimesh():  # trimesh logs a traceback where it falls back (no scipy)
            visual = mesh.visual
            kind = getattr(visual, "kind", None)
            colors = None
            if kind == "vertex":
                colors = np.asarray(visual.vertex_colors, np.float64) / 255.0
            elif kind == "face":
                colors = np.repeat(np.asarray(visual.face_colors, np.float64)[:, None, :] / 255.0, 3, axis=1)
            uv = getattr(visual, "uv", None)
            texcoords = (np.asarray(uv, np.float64) if uv is not None and np.shape(uv) == (len(positions), 2)
                         else None)
            normals = np.asarray(mesh.vertex_normals, dtype=np.float64) if smooth else None
        if normals is not None:
            length = np.linalg.norm(normals, axis=1)
            ok = np.isfinite(length) & (length > 0)
            normals = np.where(ok[:, None], normals / np.where(ok, length, 1.0)[:, None], [0.0, 0.0, 1.0])
        name = name or mesh.metadata.get("name") or None
        if smooth and kind != "face":
            return cls(positions, normals, texcoords, colors, indices=faces, name=name)
        # one vertex per face corner: face colours, or flat normals
        corners = faces.reshape(-1)
        if normals is None:
            p = positions[faces]
            normals = np.repeat(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), 3, axis=0)
            length = np.linalg.norm(normals, axis=1)
            ok = length > 0
            normals = np.where(ok[:, None], normals / np.where(ok, length, 1.0)[:, None], [0.0, 0.0, 1.0])
        else:
            normals = normals[corners]
        if colors is not None:
            colors = colors.reshape(-1, colors.shape[-1]) if kind == "face" else colors[corners]
        return cls(positions[corners], normals, None if texcoords is None else texcoords[corners], colors,
                   name=name)

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def element_count(self) -> int:
        """How many vertices a draw call processes (indices if indexed)."""
        return len(self.indices) if self.indices is not None else len(self.positions)

    def drawn_triangles(self, program=None) -> int:
        """The triangles a draw of this mesh makes, for the triangle budget
        (:func:`drawn_triangles`); ``program``: the user's program it is drawn with."""
        return drawn_triangles(self.mode, self.element_count, self.tessellation, program)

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


def first_bad_vertex(positions) -> int | None:
    """The index of the first vertex with a NaN or infinite coordinate, or None."""
    p = np.asarray(positions)
    if p.size == 0 or np.all(np.isfinite(p)):
        return None
    rows = ~np.all(np.isfinite(p.reshape(len(p), -1)), axis=1)
    return int(np.argmax(rows))


def bad_vertex_message(positions, index: int, where: str = "") -> str:
    """The one message every model format gives for a vertex that is not finite."""
    p = np.asarray(positions, np.float64).reshape(len(positions), -1)
    shown = ", ".join(f"{v:g}" for v in p[index])
    return (f"{where}vertex {index} of {len(p)} is NaN or infinite ({shown}): every position must be a finite "
            f"number; fix or remove that vertex in the file")


_quiet_lock = threading.Lock()
_quiet_depth = 0
_quiet_level = logging.NOTSET


@contextlib.contextmanager
def quiet_trimesh():
    """trimesh's loggers (all children of ``"trimesh"``) silenced for the block:
    it logs a traceback where it falls back (computing normals without scipy) and
    then works, so that is noise to a user."""
    global _quiet_depth, _quiet_level
    log = logging.getLogger("trimesh")
    with _quiet_lock:
        if _quiet_depth == 0:
            _quiet_level = log.level
            log.setLevel(logging.CRITICAL + 1)  # setLevel, unlike assigning .level, clears the loggers' caches
        _quiet_depth += 1
    try:
        yield
    finally:
        with _quiet_lock:
            _quiet_depth -= 1
            if _quiet_depth == 0:
                log.setLevel(_quiet_level)


def tessellation_level(value):
    """``"auto"`` or a fixed tessellation level, an integer 1 .. MAX_TESSELLATION."""
    if value == "auto":
        return "auto"
    if isinstance(value, bool) or not isinstance(value, (int, np.integer, float)) or value != int(value) \
            or not 1 <= value <= MAX_TESSELLATION:
        raise MeshError(f"tessellation must be 'auto' or an integer level 1..{MAX_TESSELLATION}, got {value!r}")
    return int(value)


def _is_closed(positions: np.ndarray, triangles: np.ndarray) -> bool:
    """The test of :attr:`Mesh.closed`, on vertex positions and (T, 3) triangles.
    (trimesh's ``is_watertight`` and ``is_winding_consistent`` answer the same, but
    on a processed copy of the mesh with its caches: several times the memory of
    the arrays for a mesh of millions of triangles, at upload time.) One sort of the
    edges: each edge, as (smaller vertex, larger vertex, direction bit), must occur
    exactly once in each direction."""
    if len(triangles) == 0:
        return False
    # Vertices closer than a millionth of the mesh's size are one (a sphere's seam
    # and poles repeat positions up to rounding).
    lo = positions.min(axis=0).astype(np.float64)
    extent = float((positions.max(axis=0) - lo).max()) or 1.0
    cells = np.rint((positions - lo) * (1e6 / extent)).astype(np.int64)  # each in 0 .. 1e6 < 2**20
    _, merged = np.unique((cells[:, 0] << 40) | (cells[:, 1] << 20) | cells[:, 2], return_inverse=True)
    del cells
    tri = merged.reshape(-1).astype(np.int64)[triangles]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]  # drop degenerate
    if len(tri) < 4:
        return False
    n = int(merged.max()) + 1
    a, b = tri.reshape(-1), np.roll(tri, -1, axis=1).reshape(-1)
    keys = (np.minimum(a, b) * n + np.maximum(a, b)) * 2 + (a > b)
    del a, b, tri
    keys.sort()
    # sorted, a closed and consistently wound mesh gives pairs (2e, 2e + 1): edge e once each way
    if not (np.all(keys[0::2] % 2 == 0) and np.all(keys[1::2] - keys[0::2] == 1)):
        return False
    return _signed_volume(positions, triangles) > 0


def _signed_volume(positions: np.ndarray, triangles: np.ndarray, chunk: int = 1 << 18) -> float:
    """The volume the triangles enclose, positive when they face out (the sum of the
    tetrahedra they make with the origin), in chunks to bound the memory."""
    total = 0.0
    for start in range(0, len(triangles), chunk):
        p = positions[triangles[start:start + chunk]].astype(np.float64)  # (C, 3, 3)
        total += float(np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])))
    return total / 6.0


#: Triangles a patch makes when the CPU tessellates it (``grid`` 10: 10 x 10 quads).
CPU_PATCH_TRIANGLES = 200


def patch_triangles(tessellation, program=None) -> int:
    """Triangles one bicubic patch is drawn as: at a GPU level L, 2 L^2 (an L x L
    grid of quads); ``"auto"``, or a user's program with tessellation stages (whose
    levels are its own), at the most, :data:`MAX_TESSELLATION`; on the CPU
    (``"cpu"``, ``None``) :data:`CPU_PATCH_TRIANGLES`."""
    if program is not None and getattr(program, "tessellates", False):
        tessellation = "auto"
    if tessellation in (None, "cpu", "off"):
        return CPU_PATCH_TRIANGLES
    level = MAX_TESSELLATION if tessellation in ("auto", "gpu") else int(tessellation)
    return 2 * level * level


def drawn_triangles(mode: str, elements: int, tessellation=None, program=None) -> int:
    """The triangles a draw of ``elements`` vertices (or indices) in ``mode`` makes,
    as the triangle budget counts them before anything is built: a list a third of
    them, a strip or fan all but two, patches (16 control points each) at the level
    they are drawn at (:func:`patch_triangles`); points and lines one per three
    vertices. A user's ``program`` with a geometry stage multiplies them by what
    that stage may emit per primitive (:attr:`Program.amplification`)."""
    elements = max(int(elements), 0)
    if mode == "patches":
        count = elements // PATCH_SIZE * patch_triangles(tessellation, program)
    elif mode in ("triangle_strip", "triangle_fan"):
        count = max(elements - 2, 0)
    else:
        count = elements // 3
    return count * int(getattr(program, "amplification", 1) or 1)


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
