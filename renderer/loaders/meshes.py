"""Model files as scene subtrees: :func:`load` (``renderer.load``) reads glTF 2.0
with :mod:`.gltf` and OBJ (with its MTL materials), PLY (with vertex colours), STL
and the other formats trimesh reads through trimesh, keeping every part apart with
its own material; and :func:`unit_rows`, the normalization of normals that mesh
building shares.

A model file and every file it names (an OBJ's material libraries and images, a
glTF's buffers and images) are read through :func:`renderer.io.files.read_bytes`,
not by trimesh: each must be a regular file of at most ``max_bytes`` inside the
folders of the read policy. The node hierarchy may nest at most ``max_depth`` deep
(checked in one pass over the nodes, before anything walks it recursively).
trimesh's log messages (a traceback when scipy is missing, though it then falls
back and works) are silenced while it reads.
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from ..errors import BudgetError, FileAccessError, MeshFileError, RendererError, SceneError
from ..io.files import ReadPolicy, read_bytes
from ..scene.budgets import DEFAULT_BUDGETS, raise_hint
from ..scene.graph import Node
from ..scene.material import Material
from ..scene.mesh import bad_vertex_message, first_bad_vertex, quiet_trimesh
from ..scene.pbr_material import PbrMaterial
from .gltf import load_gltf

__all__ = ["load", "unit_rows"]

GLTF_SUFFIXES = (".gltf", ".glb")
POINT_SUFFIXES = (".ply",)  # files whose vertices without faces are a point cloud


def load(path, material: Material | PbrMaterial | None = None, *, policy: ReadPolicy | None = None,
         max_bytes: int | None = None, max_depth: int | None = None, reserve_image=None) -> Node:
    """A model file as a Node (named after the file) whose subtree holds one Node
    per node of the file (its name and matrix) and one Mesh + material per part
    (per glTF primitive). Parts that bring no material of their own (STL, OBJ
    without MTL) get ``material`` (default: a grey course Material). Any problem
    raises :class:`~renderer.errors.SceneError` naming the file (also when the read
    ``policy`` or ``max_bytes`` refuses the file itself); a file it names that they
    refuse raises :class:`~renderer.errors.FileAccessError`, nodes nested deeper
    than ``max_depth`` a :class:`~renderer.errors.BudgetError`. ``reserve_image(nbytes)``
    is told each glTF image's decoded size before it is decoded (it may raise to
    refuse it); trimesh decodes the images of other formats itself, within Pillow's
    own limit."""
    path = Path(os.path.abspath(path))
    policy = policy or ReadPolicy()
    max_bytes = DEFAULT_BUDGETS.max_asset_bytes if max_bytes is None else max_bytes
    max_depth = DEFAULT_BUDGETS.max_node_depth if max_depth is None else max_depth

    def read(file: Path, what: str) -> bytes:
        return read_bytes(os.path.abspath(file), what, max_bytes, policy, raise_hint("max_asset_bytes"))

    try:
        data = read(path, "file")
    except FileAccessError as exc:
        problem = "file not found" if exc.problem == "not found" else exc.problem.replace(
            "a directory, not a regular file", "a directory, not a model file")
        raise SceneError(problem, str(path)) from None
    if path.suffix.lower() in GLTF_SUFFIXES:
        node = load_gltf(path, data=data, read=read, max_depth=max_depth, reserve=reserve_image)
    else:
        node = _load_trimesh(path, data, material, read, max_depth)
    if not any(True for _ in _meshes(node)):
        raise SceneError("the file has no triangles or points", str(path))
    return node


def _check_obj_references(path: Path, data: bytes, read) -> None:
    """An OBJ's material libraries and their ``map_Kd`` images must exist and be
    readable (trimesh would drop them with only a log line)."""
    for line in data.decode("utf-8", errors="replace").splitlines():
        words = line.split(None, 1)
        if len(words) != 2 or words[0] != "mtllib":
            continue
        library = path.parent / words[1].strip()
        try:
            text = read(library, "material library").decode("utf-8", errors="replace")
        except FileAccessError as exc:
            raise SceneError(str(exc), str(path)) from None
        for entry in text.splitlines():
            parts = entry.split()
            if len(parts) >= 2 and parts[0].lower() == "map_kd":
                image = library.parent / parts[-1]
                try:
                    read(image, "texture image")
                except FileAccessError as exc:
                    raise SceneError(f"{exc} (map_Kd in {library.name})", str(path)) from None


_quiet_trimesh = quiet_trimesh  # trimesh's loggers silenced for a block (renderer.scene.mesh)


def _resolver(folder: Path, read):
    """A trimesh resolver that reads the files a model file names with ``read``
    (confined and bounded)."""
    import trimesh.resolvers

    class ConfinedResolver(trimesh.resolvers.Resolver):
        def __init__(self, root: Path):
            self.root = root

        def get(self, name: str) -> bytes:
            return read(self.root / unquote(str(name).strip()), "file named by the model file")

        def write(self, name, data):
            raise PermissionError("this resolver only reads")

        def namespaced(self, namespace: str):
            return ConfinedResolver(self.root / namespace)

        def keys(self):
            return iter(())

    return ConfinedResolver(folder)


def _load_trimesh(path: Path, data: bytes, material, read, max_depth: int) -> Node:
    import trimesh

    if path.suffix.lower() == ".obj":
        _check_obj_references(path, data, read)
    try:
        with _quiet_trimesh():  # trimesh logs tracebacks where it falls back
            # Read unprocessed, so that a vertex that is not finite is seen (processing
            # drops it, and the triangles that use it, without a word), then processed
            # as trimesh.load would have (merging vertices).
            loaded = trimesh.load(trimesh.util.wrap_as_stream(data), file_type=path.suffix.lower().lstrip("."),
                                  resolver=_resolver(path.parent, read), process=False)
            geometries = list(loaded.geometry.items()) if isinstance(loaded, trimesh.Scene) else [(None, loaded)]
            for name, geom in geometries:
                vertices = getattr(geom, "vertices", None)
                bad = None if vertices is None else first_bad_vertex(np.asarray(vertices))
                if bad is not None:
                    where = f"{name}: " if name is not None and len(geometries) > 1 else ""
                    raise MeshFileError(bad_vertex_message(vertices, bad, where), str(path))
                if isinstance(geom, trimesh.Trimesh):
                    geom.process()
                elif isinstance(geom, trimesh.PointCloud) and path.suffix.lower() not in POINT_SUFFIXES:
                    raise SceneError(f"the file has no triangles, only points (point clouds are read from "
                                     f"{', '.join(POINT_SUFFIXES)} files)", str(path))
            if isinstance(loaded, trimesh.Scene):
                check_depth(loaded.graph.transforms.edge_data, loaded.graph.base_frame, max_depth)
            node = Node.from_trimesh(loaded, material)
    except (BudgetError, FileAccessError, SceneError):
        raise
    except RendererError as exc:
        raise SceneError(str(exc), str(path)) from None
    except Exception as exc:
        raise SceneError(f"cannot read it: {type(exc).__name__}: {exc}", str(path)) from None
    if node.name is None:
        node.name = path.stem
    return node


def check_depth(edges, root, max_depth: int) -> None:
    """Refuse a node hierarchy (``edges``: (parent, child) pairs) that nests deeper
    than ``max_depth`` below ``root``: one pass, linear in the number of nodes."""
    children: dict = {}
    for parent, child in edges:
        children.setdefault(parent, []).append(child)
    stack, seen = [(root, 0)], {root}
    while stack:
        node, depth = stack.pop()
        if depth > max_depth:
            raise BudgetError(f"the model file's nodes nest more than {max_depth} deep (the budget); "
                              + raise_hint("max_node_depth"))
        for child in children.get(node, ()):
            if child not in seen:
                seen.add(child)
                stack.append((child, depth + 1))


def _meshes(node: Node):
    stack = [node]
    while stack:
        n = stack.pop()
        if n.mesh is not None:
            yield n.mesh
        stack.extend(n.children)


def unit_rows(v: np.ndarray, fallback) -> np.ndarray:
    """Rows of ``v`` normalized; rows of zero (or non-finite) length replaced by ``fallback``."""
    length = np.linalg.norm(v, axis=1)
    ok = np.isfinite(length) & (length > 0)
    out = np.empty_like(v)
    out[:] = fallback
    out[ok] = v[ok] / length[ok, None]
    return out
