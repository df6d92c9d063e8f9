"""Mesh files (OBJ, PLY, STL, glTF and the other formats trimesh reads) as renderer
Meshes, and :func:`unit_rows`, the normalization of normals that mesh building shares."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..scene.mesh import Mesh

__all__ = ["load_mesh", "unit_rows"]


def load_mesh(path) -> tuple[Mesh, np.ndarray | None]:
    """A mesh file as one Mesh, and the base-colour image (an (h, w, 3 or 4) uint8
    array) of its first part, or None.

    A file's several parts are merged, each placed by the file's own node
    transforms; the normals are the file's (trimesh computes them where it has
    none); texture coordinates are kept when every part has them. A file with no
    triangles raises :class:`~renderer.errors.SceneError`; trimesh's own errors pass
    through."""
    import trimesh

    path = Path(path)
    loaded = trimesh.load(str(path))
    parts = []
    if isinstance(loaded, trimesh.Trimesh):
        parts.append(loaded)
    elif isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, geom_name = loaded.graph[node]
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
        normals.append(np.asarray(p.vertex_normals, dtype=np.float64))  # the file's, if it has them
        uv = getattr(p.visual, "uv", None)
        uvs.append(None if uv is None or np.shape(uv) != (len(p.vertices), 2) else np.asarray(uv, np.float64))
        indices.append(np.asarray(p.faces, dtype=np.int64) + offset)
        offset += len(p.vertices)
    texcoords = np.concatenate(uvs) if all(u is not None for u in uvs) else None
    mesh = Mesh(np.concatenate(positions), unit_rows(np.concatenate(normals), (0.0, 0.0, 1.0)), texcoords,
                indices=np.concatenate(indices), name=path.stem)
    return mesh, _base_color_image(parts[0])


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
