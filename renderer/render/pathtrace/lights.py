"""The path tracer's light tables, in numpy (no GL here): the emissive triangles
with their choice by power, and the environment's sampling distribution. The
layouts are ``shaders/pathtrace.comp``'s (``Emitters``, ``PrimitiveLights``,
``EnvironmentCdf``).

* **Emissive triangles**: every triangle of the scene buffers whose material emits
  (a course material's ``emission``, a glTF material's ``emissive``; not an unlit
  one, whose colour is seen but not sampled) is an area light. Next-event
  estimation chooses one with probability proportional to its power, area times
  the luminance of its emission (twice that for a two-sided one), then a point
  uniformly on it: its density by area is ``p_k / area_k``. An emissive analytic
  sphere (an ellipsoid primitive) is not in the table: paths find it by BSDF
  sampling alone, which is unbiased but noisier.
* **Environment**: texel (row, column) of the image's level 0 (rows bottom first,
  as the GPU texture holds them) is chosen with probability proportional to its
  luminance times its solid angle, ``(2 pi / W) (sin lat1 - sin lat0)`` (the
  equirectangular map's sin theta), then a direction uniformly in solid angle
  within it; the density of a direction is then ``Y(texel) / sum(Y x solid
  angle)``, what ``environment_pdf`` computes from the texel it looks up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..raytrace.buffers import MATERIAL_PBR, MATERIAL_UNLIT, TRIANGLE

#: Rec. 709 luminance weights (pathtrace.comp's luminance()).
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


@dataclass
class LightTables:
    emitters: np.ndarray          # (E, 4, 4) float32 (at least one row)
    emitter_count: int
    primitive_lights: np.ndarray  # (N, 4) float32: area pdf, two-sided
    total_power: float


@dataclass
class EnvironmentTables:
    cdf: np.ndarray   # float32: rows' CDF (H + 1), then each row's CDF over columns (W + 1 each)
    total: float      # sum of luminance x solid angle over the texels (unscaled)
    size: tuple       # (W, H)


def two_sided(material, mesh) -> bool:
    """Whether a surface shows (and so emits from) its back faces: ``double_sided``
    True, or None on a mesh that is not closed (the rasterizer culls only the back
    faces of closed meshes)."""
    ds = getattr(material, "double_sided", None)
    return bool(ds) if ds is not None else not mesh.closed


def light_tables(buffers, drawables) -> LightTables:
    """The emissive triangles of ``buffers`` (the ray tracer's scene buffers, made from
    ``drawables``) and the per-primitive table."""
    prim = buffers.primitives
    n = len(prim)
    meta = prim[:, 3].view(np.int32)
    kinds, mats = meta[:, 0], meta[:, 1]
    block = buffers.materials
    sources = buffers.sources if buffers.sources is not None else np.full(n, -1)
    sided = np.array([two_sided(d.material, d.mesh) for d in drawables] + [True], bool)
    both = sided[sources]  # -1: the last entry (the placeholder triangle)
    per_prim = np.zeros((n, 4), np.float32)
    per_prim[:, 1] = both
    emission = block[mats, 3, :3].astype(np.float64)
    kind = block[mats, 4, 0].astype(np.int32)
    lum = emission @ LUMINANCE
    emissive = (kinds == TRIANGLE) & (kind != MATERIAL_UNLIT) & (lum > 0) & (sources >= 0)
    index = np.nonzero(emissive)[0]
    rows = np.zeros((max(len(index), 1), 4, 4), np.float32)
    total = 0.0
    if len(index):
        e1 = prim[index, 1, :3].astype(np.float64)
        e2 = prim[index, 2, :3].astype(np.float64)
        area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
        power = area * lum[index] * np.where(both[index], 2.0, 1.0)
        keep = power > 0
        index, area, power = index[keep], area[keep], power[keep]
        total = float(power.sum())
        if len(index):
            p = power / total
            cdf = np.cumsum(p)
            cdf[-1] = 1.0
            rows = np.zeros((len(index), 4, 4), np.float32)
            rows[:, 0, :3] = prim[index, 0, :3]
            rows[:, 0, 3] = np.asarray(index, np.int32).view(np.float32)
            rows[:, 1, :3] = prim[index, 1, :3]
            rows[:, 1, 3] = cdf
            rows[:, 2, :3] = prim[index, 2, :3]
            rows[:, 2, 3] = both[index]
            rows[:, 3, :3] = emission[index]
            rows[:, 3, 3] = p / area
            per_prim[index, 0] = p / area
    count = len(index) if total > 0 else 0
    return LightTables(rows, count, per_prim, total)


def gl_rows(image: np.ndarray) -> np.ndarray:
    """An environment image's rows as the GPU texture holds them: bottom row first."""
    return np.asarray(image, np.float64)[::-1, :, :3]


def environment_tables(image: np.ndarray) -> EnvironmentTables:
    """The sampling tables of an equirectangular image (H, W, 3), top row first as
    :class:`~renderer.scene.environment.Environment` keeps it."""
    rows = gl_rows(image)
    h, w = rows.shape[:2]
    lat = (np.arange(h + 1) / h - 0.5) * np.pi  # row r spans lat[r] .. lat[r + 1] (v up)
    solid = (2 * np.pi / w) * np.diff(np.sin(lat))  # (H,)
    y = np.maximum(rows @ LUMINANCE, 0.0)  # (H, W)
    weight = y * solid[:, None]
    row_sums = weight.sum(axis=1)
    total = float(row_sums.sum())
    cdf = np.zeros(h + 1 + h * (w + 1), np.float64)
    if total > 0:
        marginal = np.concatenate([[0.0], np.cumsum(row_sums) / total])
        marginal[-1] = 1.0
        cdf[:h + 1] = marginal
        conditional = np.zeros((h, w + 1))
        safe = np.where(row_sums > 0, row_sums, 1.0)
        conditional[:, 1:] = np.cumsum(weight, axis=1) / safe[:, None]
        conditional[:, -1] = 1.0
        cdf[h + 1:] = conditional.reshape(-1)
    return EnvironmentTables(cdf.astype(np.float32), total, (w, h))


def environment_pdf(tables: EnvironmentTables, image: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """The density (solid angle) with which the tables pick each of ``directions``
    (N, 3): a check of the shader's ``environment_pdf`` in numpy."""
    rows = gl_rows(image)
    w, h = tables.size
    d = np.asarray(directions, np.float64)
    u = 0.5 + np.arctan2(d[:, 0], -d[:, 2]) / (2 * np.pi)
    v = 0.5 + np.arcsin(np.clip(d[:, 1], -1, 1)) / np.pi
    col = np.clip(np.floor(u * w).astype(int), 0, w - 1)
    row = np.clip(np.floor(v * h).astype(int), 0, h - 1)
    return (rows[row, col] @ LUMINANCE) / tables.total
