"""Model files as scene subtrees: :func:`load` (``renderer.load``) reads glTF 2.0
with :mod:`.gltf` and OBJ (with its MTL materials), PLY (with vertex colours), STL
and the other formats trimesh reads through trimesh, keeping every part apart with
its own material; and :func:`unit_rows`, the normalization of normals that mesh
building shares."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..errors import RendererError, SceneError
from ..scene.graph import Node
from ..scene.material import Material
from ..scene.pbr_material import PbrMaterial
from .gltf import load_gltf

__all__ = ["load", "unit_rows"]

GLTF_SUFFIXES = (".gltf", ".glb")


def load(path, material: Material | PbrMaterial | None = None) -> Node:
    """A model file as a Node (named after the file) whose subtree holds one Node
    per node of the file (its name and matrix) and one Mesh + material per part
    (per glTF primitive). Parts that bring no material of their own (STL, OBJ
    without MTL) get ``material`` (default: a grey course Material). Any problem
    raises :class:`~renderer.errors.SceneError` naming the file."""
    path = Path(path)
    if not path.is_file():
        what = "is a directory, not a model file" if path.is_dir() else "not a regular file" if path.exists() \
            else "file not found"
        raise SceneError(what, str(path))
    if path.suffix.lower() in GLTF_SUFFIXES:
        node = load_gltf(path)
    else:
        node = _load_trimesh(path, material)
    if not any(True for _ in _meshes(node)):
        raise SceneError("the file has no triangles", str(path))
    return node


def _check_obj_references(path: Path) -> None:
    """An OBJ's material libraries and their ``map_Kd`` images must exist (trimesh
    would drop them with only a log line)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise SceneError(f"cannot read it: {exc}", str(path)) from None
    for line in text.splitlines():
        words = line.split(None, 1)
        if len(words) != 2 or words[0] != "mtllib":
            continue
        library = path.parent / words[1].strip()
        if not library.is_file():
            raise SceneError(f"material library not found: {library}", str(path))
        for entry in library.read_text(encoding="utf-8", errors="replace").splitlines():
            parts = entry.split()
            if len(parts) >= 2 and parts[0].lower() == "map_kd":
                image = library.parent / parts[-1]
                if not image.is_file():
                    raise SceneError(f"texture image not found: {image} (map_Kd in {library.name})", str(path))


def _load_trimesh(path: Path, material) -> Node:
    import trimesh

    if path.suffix.lower() == ".obj":
        _check_obj_references(path)

    log = logging.getLogger("trimesh")
    level, log.level = log.level, logging.CRITICAL + 1  # trimesh logs tracebacks where it falls back
    try:
        loaded = trimesh.load(str(path))
        node = Node.from_trimesh(loaded, material)
    except RendererError as exc:
        raise SceneError(str(exc), str(path)) from None
    except Exception as exc:
        raise SceneError(f"cannot read it: {type(exc).__name__}: {exc}", str(path)) from None
    finally:
        log.level = level
    if node.name is None:
        node.name = path.stem
    return node


def _meshes(node: Node):
    if node.mesh is not None:
        yield node.mesh
    for child in node.children:
        yield from _meshes(child)


def unit_rows(v: np.ndarray, fallback) -> np.ndarray:
    """Rows of ``v`` normalized; rows of zero (or non-finite) length replaced by ``fallback``."""
    length = np.linalg.norm(v, axis=1)
    ok = np.isfinite(length) & (length > 0)
    out = np.empty_like(v)
    out[:] = fallback
    out[ok] = v[ok] / length[ok, None]
    return out
