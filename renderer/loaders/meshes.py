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
         max_bytes: int | None = None, max_depth: int | None = None, reserve_image=None,
         check_triangles=None, max_triangles: int | None = None) -> Node:
    """A model file as a Node (named after the file) whose subtree holds one Node
    per node of the file (its name and matrix) and one Mesh + material per part
    (per glTF primitive). Parts that bring no material of their own (STL, OBJ
    without MTL) get ``material`` (default: a grey course Material). Any problem
    raises :class:`~renderer.errors.SceneError` naming the file (also when the read
    ``policy`` or ``max_bytes`` refuses the file itself); a file it names that they
    refuse raises :class:`~renderer.errors.FileAccessError`, nodes nested deeper
    than ``max_depth`` a :class:`~renderer.errors.BudgetError`. ``reserve_image(nbytes)``
    is told each glTF image's decoded size before it is decoded (it may raise to
    refuse it; an OBJ's ``map_Kd`` images too, from their headers, before trimesh
    decodes them). A glTF file's triangles (every instance) and vertices are
    counted from its declared sizes before anything is decoded: at most
    ``max_triangles`` (default: the budget's) triangles, and ``check_triangles(n)``
    is told the count and may raise to refuse it; other formats are counted by the
    caller once read (their size is bounded by ``max_bytes``)."""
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
        node = load_gltf(path, data=data, read=read, max_depth=max_depth, reserve=reserve_image,
                         check_triangles=check_triangles, max_triangles=max_triangles)
    else:
        node = _load_trimesh(path, data, material, read, max_depth, reserve_image)
    if not any(True for _ in _meshes(node)):
        raise SceneError("the file has no triangles or points", str(path))
    return node


def _obj_libraries(path: Path, data: bytes, read, reserve_image=None) -> bytes | None:
    """An OBJ's material libraries, every ``mtllib`` line's (one or more names a
    line; a name with spaces where that file exists), read (confined, bounded) and
    joined into one library for trimesh, which reads only the first line's. Each
    library and its ``map_Kd`` images must exist and be readable (trimesh would
    drop them with only a log line); each image is counted with ``reserve_image``
    from its header, before trimesh decodes it. None without a library."""
    from ..io.images import image_header_bytes

    libraries = []
    for line in data.decode("utf-8", errors="replace").splitlines():
        words = line.split(None, 1)
        if len(words) != 2 or words[0] != "mtllib":
            continue
        whole = words[1].strip()
        names = [whole] if os.path.isfile(path.parent / whole) else whole.split()
        for name in names:
            library = path.parent / name
            try:
                text = read(library, "material library")
            except FileAccessError as exc:
                raise SceneError(str(exc), str(path)) from None
            libraries.append(text)
            for entry in text.decode("utf-8", errors="replace").splitlines():
                parts = entry.split()
                if len(parts) >= 2 and parts[0].lower() == "map_kd":
                    image = library.parent / parts[-1]
                    try:
                        pixels = read(image, "texture image")
                    except FileAccessError as exc:
                        raise SceneError(f"{exc} (map_Kd in {library.name})", str(path)) from None
                    if reserve_image is not None:
                        reserve_image(image_header_bytes(pixels, f"texture image {image}"))
    return b"\n".join(libraries) if libraries else None


def _check_stl(path: Path, data: bytes) -> None:
    """A binary STL must hold the triangles its header declares (trimesh would take
    a file whose count lies for ASCII text, and fail on that)."""
    if data[:5].lower() == b"solid" and b"facet" in data[:4096]:
        return  # ASCII
    if len(data) < 84:
        raise SceneError(f"not an STL file: {len(data)} bytes, shorter than a binary STL's header", str(path))
    count = int.from_bytes(data[80:84], "little")
    if len(data) != 84 + 50 * count:
        raise SceneError(f"a binary STL whose header declares {count} triangles ({84 + 50 * count} bytes) but "
                         f"which holds {len(data)} bytes: truncated or corrupt", str(path))


_quiet_trimesh = quiet_trimesh  # trimesh's loggers silenced for a block (renderer.scene.mesh)


def _resolver(folder: Path, read, files: dict | None = None):
    """A trimesh resolver that reads the files a model file names with ``read``
    (confined and bounded); ``files`` holds contents read already, by name."""
    import trimesh.resolvers

    class ConfinedResolver(trimesh.resolvers.Resolver):
        def __init__(self, root: Path):
            self.root = root

        def get(self, name: str) -> bytes:
            key = str(name).strip()
            if files and self.root == folder and key in files:
                return files[key]
            return read(self.root / unquote(key), "file named by the model file")

        def write(self, name, data):
            raise PermissionError("this resolver only reads")

        def namespaced(self, namespace: str):
            return ConfinedResolver(self.root / namespace)

        def keys(self):
            return iter(())

    return ConfinedResolver(folder)


def _load_trimesh(path: Path, data: bytes, material, read, max_depth: int, reserve_image=None) -> Node:
    import trimesh

    files = {}
    if path.suffix.lower() == ".obj":
        library = _obj_libraries(path, data, read, reserve_image)
        first = next((line.split(None, 1)[1].strip() for line in data.decode("utf-8", errors="replace").splitlines()
                      if line.startswith("mtllib") and len(line.split(None, 1)) == 2), None)
        if library is not None and first is not None:
            files[first] = library  # trimesh reads the first mtllib line's name: all of them
    if path.suffix.lower() == ".stl":
        _check_stl(path, data)
    try:
        with _quiet_trimesh():  # trimesh logs tracebacks where it falls back
            # Read unprocessed, so that a vertex that is not finite is seen (processing
            # drops it, and the triangles that use it, without a word), then processed
            # as trimesh.load would have (merging vertices).
            loaded = trimesh.load(trimesh.util.wrap_as_stream(data), file_type=path.suffix.lower().lstrip("."),
                                  resolver=_resolver(path.parent, read, files), process=False)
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
    except ImportError as exc:
        raise SceneError(f"cannot read it: reading it needs the Python package {exc.name or exc}", str(path)) \
            from None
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
