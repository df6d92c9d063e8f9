"""Tangent frames for normal maps, where a file gives none.

:func:`generate_tangents` accumulates, per vertex, each face's direction of
increasing u (and of increasing v, for the handedness), weighted by the face's
angle at the vertex as MikkTSpace weights them, then orthogonalizes against the
vertex normal (Gram-Schmidt). For meshes whose faces around a vertex share one
texture mapping (no mirrored seams through a vertex) this is the frame MikkTSpace
gives; MikkTSpace's splitting of vertices at mirror seams is not done (a vertex on
such a seam gets the average frame)."""

from __future__ import annotations

import numpy as np


def generate_tangents(positions, normals, texcoords, triangles) -> np.ndarray:
    """(N, 4) float32 tangents: xyz along increasing u, orthogonal to the normal;
    w = +1 or -1 such that ``w * cross(normal, tangent)`` points along increasing
    v. Texture coordinates here have v up (the renderer's convention: (0, 0) is
    the image's bottom-left). Vertices on no face with usable texture
    coordinates get any tangent orthogonal to their normal, with w = 1."""
    p = np.asarray(positions, np.float64)
    n = np.asarray(normals, np.float64)
    uv = np.asarray(texcoords, np.float64)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    tan = np.zeros_like(p)
    bit = np.zeros_like(p)
    if len(t):
        p0, p1, p2 = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
        e1, e2 = p1 - p0, p2 - p0
        d1, d2 = uv[t[:, 1]] - uv[t[:, 0]], uv[t[:, 2]] - uv[t[:, 0]]
        det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
        ok = np.abs(det) > 1e-20
        r = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
        face_t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
        face_b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
        corners = [(p0, p1, p2), (p1, p2, p0), (p2, p0, p1)]
        for k, (a, b, c) in enumerate(corners):
            u, v = b - a, c - a
            cos = np.einsum("ij,ij->i", u, v) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-30)
            angle = np.arccos(np.clip(cos, -1.0, 1.0))[:, None]
            np.add.at(tan, t[:, k], face_t * angle)
            np.add.at(bit, t[:, k], face_b * angle)
    tan -= n * np.einsum("ij,ij->i", tan, n)[:, None]
    length = np.linalg.norm(tan, axis=1)
    bad = ~(length > 1e-12)
    if bad.any():  # any direction orthogonal to the normal
        helper = np.where(np.abs(n[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        fallback = np.cross(n[bad], helper)
        fallback -= n[bad] * np.einsum("ij,ij->i", fallback, n[bad])[:, None]
        tan[bad] = fallback
        length[bad] = np.maximum(np.linalg.norm(fallback, axis=1), 1e-30)
    tan /= length[:, None]
    w = np.where(np.einsum("ij,ij->i", np.cross(n, tan), bit) < 0.0, -1.0, 1.0)
    return np.hstack([tan, w[:, None]]).astype(np.float32)
