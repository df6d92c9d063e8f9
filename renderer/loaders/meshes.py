"""Mesh files (OBJ, PLY, STL, glTF and the other formats trimesh reads) as renderer
Meshes, and :func:`unit_rows`, the normalization of normals that mesh building shares.

A mesh file and every file it names (an OBJ's material library and images, a glTF's
buffers and images) are read by this module, not by trimesh: each must be a regular
file of at most ``max_bytes`` inside the folders of the read policy. The node
hierarchy is combined in one pass over its nodes (trimesh's own lookup of a node's
transform takes time cubic in the depth) and may nest at most ``max_depth`` deep.
trimesh's log messages (a traceback when scipy is missing, though it then falls back
and works) are silenced while it reads; its failures still reach the caller as
exceptions.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from ..errors import BudgetError, SceneError
from ..io.files import ReadPolicy, read_bytes
from ..scene.budgets import DEFAULT_BUDGETS, raise_hint
from ..scene.mesh import Mesh

__all__ = ["load_mesh", "unit_rows"]

_quiet_lock = threading.Lock()
_quiet_depth = 0
_quiet_level = logging.NOTSET


@contextlib.contextmanager
def _quiet_trimesh():
    """trimesh's loggers (all children of ``"trimesh"``) silenced for the block."""
    global _quiet_depth, _quiet_level
    log = logging.getLogger("trimesh")
    with _quiet_lock:
        if _quiet_depth == 0:
            _quiet_level = log.level
            log.setLevel(logging.CRITICAL + 1)
        _quiet_depth += 1
    try:
        yield
    finally:
        with _quiet_lock:
            _quiet_depth -= 1
            if _quiet_depth == 0:
                log.setLevel(_quiet_level)


def _resolver(folder: Path, policy: ReadPolicy, max_bytes: int):
    """A trimesh resolver that reads the files a mesh file names through
    :func:`~renderer.io.files.read_bytes` (confined and bounded)."""
    import trimesh.resolvers

    class ConfinedResolver(trimesh.resolvers.Resolver):
        def __init__(self, root: Path):
            self.root = root

        def get(self, name: str) -> bytes:
            path = self.root / unquote(str(name).strip())
            return read_bytes(os.path.abspath(path), "file named by the mesh file", max_bytes, policy,
                              raise_hint("max_asset_bytes"))

        def write(self, name, data):
            raise PermissionError("this resolver only reads")

        def namespaced(self, namespace: str):
            return ConfinedResolver(self.root / namespace)

        def keys(self):
            return iter(())

    return ConfinedResolver(folder)


def load_mesh(path, policy: ReadPolicy | None = None, max_bytes: int | None = None,
              max_depth: int | None = None) -> tuple[Mesh, np.ndarray | None]:
    """A mesh file as one Mesh, and the base-colour image (an (h, w, 3 or 4) uint8
    array) of its first part, or None.

    A file's several parts are merged, each placed by the file's own node
    transforms; the normals are the file's (trimesh computes them where it has
    none); texture coordinates are kept when every part has them. A file with no
    triangles raises :class:`~renderer.errors.SceneError`, nodes nested deeper than
    ``max_depth`` a :class:`~renderer.errors.BudgetError`, a file that cannot be
    read (see the module's docstring) a :class:`~renderer.errors.FileAccessError`;
    trimesh's own errors pass through."""
    import trimesh

    path = Path(os.path.abspath(path))
    policy = policy or ReadPolicy()
    max_bytes = DEFAULT_BUDGETS.max_asset_bytes if max_bytes is None else max_bytes
    max_depth = DEFAULT_BUDGETS.max_node_depth if max_depth is None else max_depth
    data = read_bytes(path, "file", max_bytes, policy, raise_hint("max_asset_bytes"))
    with _quiet_trimesh():
        loaded = trimesh.load(trimesh.util.wrap_as_stream(data), file_type=path.suffix.lower().lstrip("."),
                              resolver=_resolver(path.parent, policy, max_bytes))
        parts = []
        if isinstance(loaded, trimesh.Trimesh):
            parts.append(loaded)
        elif isinstance(loaded, trimesh.Scene):
            for transform, geom_name in _placed_geometry(loaded.graph, max_depth):
                geom = loaded.geometry.get(geom_name)
                if isinstance(geom, trimesh.Trimesh):
                    g = geom.copy()
                    g.apply_transform(transform)
                    parts.append(g)
        parts = [p for p in parts if len(p.faces) and len(p.vertices)]
    if not parts:
        raise SceneError("the file has no triangles")
    positions, normals, uvs, indices = [], [], [], []
    offset = 0
    for p in parts:
        positions.append(np.asarray(p.vertices, dtype=np.float64))
        with _quiet_trimesh():
            normals.append(np.asarray(p.vertex_normals, dtype=np.float64))  # the file's, if it has them
        uv = getattr(p.visual, "uv", None)
        uvs.append(None if uv is None or np.shape(uv) != (len(p.vertices), 2) else np.asarray(uv, np.float64))
        indices.append(np.asarray(p.faces, dtype=np.int64) + offset)
        offset += len(p.vertices)
    texcoords = np.concatenate(uvs) if all(u is not None for u in uvs) else None
    mesh = Mesh(np.concatenate(positions), unit_rows(np.concatenate(normals), (0.0, 0.0, 1.0)), texcoords,
                indices=np.concatenate(indices), name=path.stem)
    return mesh, _base_color_image(parts[0])


def _placed_geometry(graph, max_depth: int) -> list[tuple[np.ndarray, str]]:
    """(world transform, geometry name) of every node of a trimesh scene graph that
    has geometry, in the graph's order: one pass down from the base frame, each
    node's transform its parent's times its edge's (linear in the node count)."""
    forest = graph.transforms
    children = forest.children
    worlds: dict = {}
    stack = [(graph.base_frame, np.eye(4), 0)]
    while stack:
        node, world, depth = stack.pop()
        if depth > max_depth:
            raise BudgetError(f"the mesh file's nodes nest more than {max_depth} deep (the budget); "
                              + raise_hint("max_node_depth"))
        worlds[node] = world
        for child in children.get(node, ()):
            if child in worlds:
                continue
            edge = forest.edge_data.get((node, child), {})
            matrix = edge.get("matrix")
            stack.append((child, world if matrix is None else world @ np.asarray(matrix, np.float64), depth + 1))
    placed = []
    for node in graph.nodes_geometry:
        geometry = forest.node_data.get(node, {}).get("geometry")
        if node in worlds and geometry is not None:
            placed.append((worlds[node], geometry))
    return placed


def unit_rows(v: np.ndarray, fallback) -> np.ndarray:
    """Rows of ``v`` normalized; rows of zero (or non-finite) length replaced by ``fallback``."""
    length = np.linalg.norm(v, axis=1)
    ok = np.isfinite(length) & (length > 0)
    out = np.empty_like(v)
    out[:] = fallback
    out[ok] = v[ok] / length[ok, None]
    return out


def _base_color_image(part) -> np.ndarray | None:
    """The base-colour image of a trimesh part (OBJ map_Kd, glTF baseColorTexture)."""
    material = getattr(part.visual, "material", None)
    image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)
    if image is None:
        return None
    try:
        return np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    except Exception:
        return None
