"""Tests for renderer.scene.teapot (Newell's Utah teapot, pure numpy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer.scene import teapot as tp

from conftest import course_file

OBJ_PATH = Path(__file__).resolve().parents[1].parent / "shared" / "cse167x" / "hw2" / "teapot.obj"


# --------------------------------------------------------------------------- helpers

def glut_matrix(size: float) -> np.ndarray:
    """Rx(270 deg) * S(0.5 size) * T(0, 0, -1.5) as a 4x4 matrix, built from scratch."""
    a = np.radians(270.0)
    rx = np.eye(4)
    rx[1:3, 1:3] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    s = np.diag([0.5 * size, 0.5 * size, 0.5 * size, 1.0])
    t = np.eye(4)
    t[2, 3] = -1.5
    return rx @ s @ t


def to_glut(points: np.ndarray, size: float = 1.0) -> np.ndarray:
    m = glut_matrix(size)
    p = np.asarray(points, dtype=np.float64)
    return p @ m[:3, :3].T + m[:3, 3]


def de_casteljau(cp4x4: np.ndarray, u: float, v: float) -> np.ndarray:
    """Independent patch evaluation: u runs along the columns (index % 4), v along the rows."""

    def curve(pts, t):
        pts = np.array(pts, dtype=np.float64)
        while len(pts) > 1:
            pts = (1 - t) * pts[:-1] + t * pts[1:]
        return pts[0]

    rows = [curve(cp4x4[i], u) for i in range(4)]
    return curve(rows, v)


def read_obj_vertices(path: Path) -> np.ndarray:
    verts = [
        [float(x) for x in line.split()[1:4]]
        for line in path.read_text().splitlines()
        if line.startswith("v ")
    ]
    return np.array(verts, dtype=np.float64)


def nearest_samples(query: np.ndarray, samples: np.ndarray, radius: float, k: int = 4):
    """Indices of the k nearest samples (and the nearest distance) for each
    query point, searching only samples within `radius` in y (slab culling
    keeps this cheap).  Queries with nothing within the slab get distance inf."""
    order = np.argsort(samples[:, 1])
    ys = samples[order, 1]
    near = np.zeros((len(query), k), dtype=np.int64)
    dist = np.full(len(query), np.inf)
    width = 0.025
    bins = np.floor(query[:, 1] / width).astype(np.int64)
    for b in np.unique(bins):
        qi = np.flatnonzero(bins == b)
        lo = np.searchsorted(ys, b * width - radius)
        hi = np.searchsorted(ys, (b + 1) * width + radius)
        cand = order[lo:hi]
        if len(cand) < k:
            continue
        d2 = ((query[qi, None, :] - samples[None, cand, :]) ** 2).sum(-1)
        part = np.argpartition(d2, k - 1, axis=1)[:, :k]
        near[qi] = cand[part]
        dist[qi] = np.sqrt(d2.min(axis=1))
    return near, dist


@pytest.fixture(scope="module")
def mesh10():
    return tp.tessellate_teapot(1.0, 10)


@pytest.fixture(scope="module")
def mesh24():
    return tp.tessellate_teapot(1.0, 24)


# --------------------------------------------------------------------------- control data

def test_control_data_counts():
    assert tp.TEAPOT_VERTICES.shape == (306, 3)
    assert tp.TEAPOT_PATCH_INDICES.shape == (32, 16)
    idx = tp.TEAPOT_PATCH_INDICES
    assert idx.min() == 0 and idx.max() == 305  # zero-based
    # The four famous unused points of the data set: (0, -0.002, 3.15),
    # (0.002, 0, 3.15), (-0.002, 0, 3.15), (0, 0.002, 3.15).
    unused = sorted(set(range(306)) - set(idx.ravel().tolist()))
    assert unused == [204, 205, 215, 222]
    np.testing.assert_allclose(
        tp.TEAPOT_VERTICES[unused],
        [[0, -0.002, 3.15], [0.002, 0, 3.15], [-0.002, 0, 3.15], [0, 0.002, 3.15]],
    )


def test_teapot_patches_shape_and_frame():
    cp = tp.teapot_patches()
    assert cp.shape == (32, 4, 4, 3) and cp.dtype == np.float64
    np.testing.assert_array_equal(cp.reshape(32, 16, 3), tp.TEAPOT_VERTICES[tp.TEAPOT_PATCH_INDICES])
    # Returns a copy.
    cp[0, 0, 0] = 99.0
    assert tp.teapot_patches()[0, 0, 0, 0] == 1.4
    cp = tp.teapot_patches()
    # Newell's frame: z up from 0 (bottom pole) to 3.15 (lid knob pole).
    assert cp[..., 2].min() == 0.0 and cp[..., 2].max() == 3.15
    np.testing.assert_array_equal(cp[0, 0, 0], [1.4, 0.0, 2.4])  # first rim point
    np.testing.assert_array_equal(cp[20, 0], [[0, 0, 3.15]] * 4)  # lid pole row
    np.testing.assert_array_equal(cp[28, 0], [[0, 0, 0]] * 4)  # bottom pole row
    # Handle toward -x, spout toward +x.
    assert cp[12:16, ..., 0].max() < -1.4 and cp[12:16, ..., 0].min() == -3.0
    assert cp[16:20, ..., 0].min() == 1.7 and cp[16:20, ..., 0].max() == 3.525


def _rot_z(p, deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    q = p.copy()
    q[..., 0] = c * p[..., 0] - s * p[..., 1]
    q[..., 1] = s * p[..., 0] + c * p[..., 1]
    return q


def test_control_data_symmetry():
    """Typo guard: the surfaces of revolution repeat in four quadrants, the
    handle and spout are mirror-symmetric in y."""
    cp = tp.teapot_patches()
    for first in (0, 4, 8, 20, 24, 28):  # rim, upper body, lower body, knob, lid, bottom
        for k in range(1, 4):
            ok = any(np.allclose(_rot_z(cp[first], sgn * 90 * k), cp[first + k], atol=1e-12) for sgn in (1, -1))
            assert ok, (first, k)
    mirror = np.array([1.0, -1.0, 1.0])
    for first in (12, 14, 16, 18):  # handle, spout, spout tip
        np.testing.assert_allclose(cp[first][:, ::-1] * mirror, cp[first + 1], atol=1e-12)
    # The revolution profiles use the usual 0.56 "circle" handle ratio
    # (the lid knob's 0.45/0.8 is a known quirk of the original data).
    for p in (0, 4, 8, 24, 28):
        row = cp[p, 1] if p == 28 else cp[p, 0]
        r_end = np.hypot(row[[0, 3], 0], row[[0, 3], 1])
        assert r_end[0] == pytest.approx(r_end[1], rel=1e-12)
        mid = np.abs(row[1:3, :2])
        np.testing.assert_allclose(mid.max(axis=1), r_end[0], rtol=1e-12)
        np.testing.assert_allclose(mid.min(axis=1) / r_end[0], 0.56, rtol=1e-3)


def test_bezier_corner_and_center_interpolation():
    g = 4
    pos, nrm, uv, ind = tp.tessellate_teapot(1.0, g)
    n = (g + 1) ** 2
    assert pos.shape == (32 * n, 3)
    cp = tp.teapot_patches()
    for p in range(32):
        block_pos = pos[p * n:(p + 1) * n].astype(np.float64)
        block_uv = uv[p * n:(p + 1) * n].astype(np.float64)
        for (u, v), (i, j) in {(0, 0): (0, 0), (1, 0): (0, 3), (0, 1): (3, 0), (1, 1): (3, 3)}.items():
            k = np.flatnonzero(np.all(block_uv == (u, v), axis=1))
            assert len(k) == 1
            np.testing.assert_allclose(block_pos[k[0]], to_glut(cp[p, i, j]), atol=1e-6)
        # Interior point via de Casteljau (checks the u/v convention).
        for u, v in ((0.5, 0.5), (0.25, 0.75)):
            k = np.flatnonzero(np.all(np.abs(block_uv - (u, v)) < 1e-6, axis=1))
            assert len(k) == 1
            np.testing.assert_allclose(block_pos[k[0]], to_glut(de_casteljau(cp[p], u, v)), atol=1e-5)


# --------------------------------------------------------------------------- tessellation

def test_output_types_and_counts(mesh10):
    pos, nrm, uv, ind = mesh10
    g = 10
    n_vert = 32 * (g + 1) ** 2
    assert pos.shape == (n_vert, 3) and pos.dtype == np.float32
    assert nrm.shape == (n_vert, 3) and nrm.dtype == np.float32
    assert uv.shape == (n_vert, 2) and uv.dtype == np.float32
    assert ind.ndim == 2 and ind.shape[1] == 3 and ind.dtype == np.uint32
    assert ind.max() < n_vert
    assert uv.min() == 0.0 and uv.max() == 1.0
    # 2 g^2 triangles per patch, minus the g zero-area ones along the pole row
    # of each of the 8 pole patches (4 lid knob + 4 bottom).
    assert len(ind) == 32 * 2 * g * g - 8 * g


def test_bounding_box_matches_glut(mesh10):
    pos, *_ = mesh10
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    # Height: base pole z=0 and knob pole z=3.15 lie on the surface
    # -> y = 0.5 * (z - 1.5) in [-0.75, 0.825].
    assert lo[1] == pytest.approx(-0.75, abs=1e-3)
    assert hi[1] == pytest.approx(0.825, abs=1e-3)
    # Depth: body radius 2.0 at the on-curve ring z=0.9 -> z_out = -0.5 y in [-1, 1].
    assert lo[2] == pytest.approx(-1.0, abs=1e-3)
    assert hi[2] == pytest.approx(1.0, abs=1e-3)
    # Width: handle back is the on-curve corner (-3, 0, 1.8) -> -1.5.
    assert lo[0] == pytest.approx(-1.5, abs=1e-3)
    # Spout tip: x along the symmetric edge of the tip patch is the cubic
    # Bezier with x-controls (3.3, 3.525, 3.45, 3.2); its maximum:
    c = np.array([3.3, 3.525, 3.45, 3.2])
    d = 3 * np.diff(c)  # derivative as a quadratic Bezier
    quad = [d[0] - 2 * d[1] + d[2], 2 * (d[1] - d[0]), d[0]]  # power basis, highest first
    roots = [r.real for r in np.roots(quad) if abs(r.imag) < 1e-12 and 0 <= r.real <= 1]
    bern = lambda t: ((1 - t) ** 3 * c[0] + 3 * t * (1 - t) ** 2 * c[1]
                      + 3 * t * t * (1 - t) * c[2] + t ** 3 * c[3])
    x_max = 0.5 * max(bern(t) for t in roots + [0.0, 1.0])
    assert 1.7 < x_max < 1.73
    assert hi[0] == pytest.approx(x_max, abs=1e-3)
    assert hi[0] <= x_max + 1e-6


def test_size_scales_positions_only():
    p1, n1, t1, i1 = tp.tessellate_teapot(1.0, 3)
    p2, n2, t2, i2 = tp.tessellate_teapot(2.5, 3)
    np.testing.assert_allclose(p2, 2.5 * p1, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(n1, n2)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(i1, i2)
    with pytest.raises(ValueError):
        tp.tessellate_teapot(0.0)
    with pytest.raises(ValueError):
        tp.tessellate_teapot(1.0, 0)


def test_normals_unit_finite(mesh10):
    pos, nrm, uv, ind = mesh10
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(nrm))
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5)
    # Poles: lid knob top points up, bottom centre points down.
    top = np.isclose(pos[:, 1], 0.825, atol=1e-6) & (np.hypot(pos[:, 0], pos[:, 2]) < 1e-6)
    bottom = np.isclose(pos[:, 1], -0.75, atol=1e-6) & (np.hypot(pos[:, 0], pos[:, 2]) < 1e-6)
    assert top.sum() >= 4 and bottom.sum() >= 4
    np.testing.assert_allclose(nrm[top], [[0, 1, 0]] * int(top.sum()), atol=1e-4)
    np.testing.assert_allclose(nrm[bottom], [[0, -1, 0]] * int(bottom.sum()), atol=1e-4)


def test_no_degenerate_triangles_and_winding(mesh10):
    pos, nrm, uv, ind = mesh10
    a, b, c = (pos[ind[:, k]].astype(np.float64) for k in range(3))
    face = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(face, axis=1)
    assert area.min() > 1e-9
    vn = nrm[ind].astype(np.float64).sum(axis=1)
    agree = np.einsum("ij,ij->i", face, vn) > 0
    assert agree.mean() > 0.99


def test_normals_consistent_across_patch_seams(mesh10):
    """Coincident seam vertices of neighbouring patches share the same normal
    (so every patch is oriented like its neighbours).  The only exception is
    where the handle's lower end touches the body at Newell (-2, 0, 0.9)."""
    pos, nrm, *_ = mesh10
    g = 10
    patch = np.repeat(np.arange(32), (g + 1) ** 2)
    key = np.round(pos.astype(np.float64), 5)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    special = to_glut([-2.0, 0.0, 0.9])
    checked = 0
    for grp in np.flatnonzero(counts > 1):
        members = np.flatnonzero(inv == grp)
        if len(set(patch[members])) < 2:
            continue  # pole: same patch
        if np.allclose(pos[members[0]], special, atol=1e-5):
            continue
        dots = nrm[members] @ nrm[members].T
        assert dots.min() > 0.99, pos[members[0]]
        checked += 1
    assert checked > 300


def test_normals_point_outward(mesh10):
    pos, nrm, *_ = mesh10
    g = 10
    n = (g + 1) ** 2
    P = pos.reshape(32, g + 1, g + 1, 3).astype(np.float64)
    N = nrm.reshape(32, g + 1, g + 1, 3).astype(np.float64)
    # Body (convex in profile): normals point away from the y axis.
    radial = P[4:12] * [1, 0, 1]
    assert np.all(np.einsum("...c,...c", N[4:12], radial) > 0)
    # Lid: normals have a non-negative up component.
    assert np.all(N[24:28, ..., 1] > -1e-6)
    # Bottom: normals point down (horizontal, outward at the rim).
    assert np.all(N[28:32, ..., 1] < 1e-6)
    assert np.all(np.einsum("...c,...c", N[28:32], P[28:32] * [1, 0, 1]) > -1e-6)
    # Handle and spout tubes: each lattice row is a half cross-section whose two
    # end points lie on the symmetry plane; their midpoint is inside the tube.
    for p in range(12, 18):
        centre = 0.5 * (P[p, :, :1] + P[p, :, -1:])
        assert np.all(np.einsum("...c,...c", N[p], P[p] - centre) > 0), p


# --------------------------------------------------------------------------- course mesh

def test_matches_course_obj(mesh24):
    if not OBJ_PATH.is_file():
        course_file("hw2/teapot.obj")  # skips, or fails with RENDERER_REQUIRE_COURSE_DATA=1
    obj = read_obj_vertices(OBJ_PATH)
    assert len(obj) > 1000
    pos, nrm, *_ = mesh24
    P = pos.astype(np.float64)
    N = nrm.astype(np.float64)
    lo, hi = P.min(axis=0), P.max(axis=0)
    olo, ohi = obj.min(axis=0), obj.max(axis=0)
    height = ohi[1] - olo[1]

    # Uniform scale from the exact extents (height and depth), translation from
    # the base (y), the handle back (x) and the symmetry plane (z).
    scale = height / (hi[1] - lo[1])
    assert (ohi[2] - olo[2]) / (hi[2] - lo[2]) == pytest.approx(scale, rel=1e-4)
    offset = np.array([olo[0] - scale * lo[0], olo[1] - scale * lo[1],
                       0.5 * (olo[2] + ohi[2]) - scale * 0.5 * (lo[2] + hi[2])])
    # Expected: OBJ = 0.63813 * glut(1.0) + (0, 0.75 * 0.63813, 0).
    assert scale == pytest.approx(0.63813, abs=2e-5)
    np.testing.assert_allclose(offset, [0.0, 0.75 * scale, 0.0], atol=2e-5)
    # Spout reaches about as far (the OBJ is a coarser tessellation).
    assert ohi[0] == pytest.approx(scale * hi[0] + offset[0], abs=0.01 * height)

    Q = P * scale + offset
    near, nearest = nearest_samples(obj, Q, radius=0.04 * height)
    # Distance to our surface ~ distance to the tangent plane at the nearest samples.
    plane = np.abs(np.einsum("ikc,ikc->ik", obj[:, None, :] - Q[near], N[near])).min(axis=1)

    assert np.median(nearest) < 1e-4 * height  # most OBJ vertices coincide with ours
    assert np.all(nearest < 0.035 * height)
    # The OBJ has a few extra hole-filling vertices (a ring closing the gap
    # between lid and rim, and a cap over the spout opening) that are not on
    # Newell's surface; they sit at most ~3% of the height away.
    assert np.mean(plane < 0.01 * height) > 0.985
    assert np.all(plane < 0.035 * height)
