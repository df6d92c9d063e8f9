"""A bounding volume hierarchy over boxes, built in numpy: pure data, for the ray
tracer's GPU buffers (and anything else that wants one).

The build is top-down and level by level: every node of a level with more than
``leaf_size`` primitives is split at once, by one ``lexsort`` of all their
primitives along each node's longest axis of centroid bounds, at the position
that minimises the surface area heuristic over a few candidate positions (the
median and evenly spaced quantiles between). One level costs a sort of the
primitives, so 100,000 triangles take a fraction of a second, with no Python
loop over nodes.

The result is arrays, in the order a stack traversal wants them: node 0 is the
root; an inner node's children are the two consecutive nodes ``left`` and
``left + 1``; a leaf holds ``count`` primitives from ``first`` in :attr:`Bvh.order`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError

#: Candidate split positions within a node's sorted primitives, as fractions.
SPLIT_FRACTIONS = (0.5, 0.125, 0.25, 0.375, 0.625, 0.75, 0.875)


@dataclass(frozen=True)
class Bvh:
    """``lo``/``hi`` (M, 3) node bounds; ``left`` (M,) the first child of an inner
    node (-1 for a leaf); ``first``/``count`` (M,) a leaf's primitives (count 0
    for an inner node); ``order`` (N,) primitive indices in leaf order; ``depth``
    the longest root-to-leaf path, in edges."""

    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    first: np.ndarray
    count: np.ndarray
    order: np.ndarray
    depth: int

    @property
    def node_count(self) -> int:
        return len(self.lo)


def _half_area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    e = np.maximum(hi - lo, 0.0)
    return e[..., 0] * e[..., 1] + e[..., 1] * e[..., 2] + e[..., 2] * e[..., 0]


def build_bvh(lo, hi, leaf_size: int = 4) -> Bvh:
    """A BVH over the boxes ``lo``/``hi`` (N, 3) (each primitive's bounds)."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if lo.ndim != 2 or lo.shape[1:] != (3,) or lo.shape != hi.shape:
        raise ArgumentError(f"lo and hi must be two (N, 3) arrays of the same shape, got {lo.shape} and {hi.shape}")
    if len(lo) == 0:
        raise ArgumentError("a BVH needs at least one primitive")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ArgumentError("primitive bounds must be finite")
    if int(leaf_size) != leaf_size or leaf_size < 1:
        raise ArgumentError(f"leaf_size must be a whole number >= 1, got {leaf_size}")
    n = len(lo)
    centroid = 0.5 * (lo + hi)
    order = np.arange(n)
    # per node (grown as nodes are made): its range of `order`, its first child
    starts, ends, left, levels = [0], [n], [-1], [0]
    level = np.array([0])  # nodes to consider splitting
    depth = 0
    while True:
        s = np.array(starts)[level]
        e = np.array(ends)[level]
        split = (e - s) > leaf_size
        level, s, e = level[split], s[split], e[split]
        if len(level) == 0:
            break
        depth += 1
        counts = e - s
        # primitives of the nodes being split, with their node's position in `level`
        seg = np.repeat(np.arange(len(level)), counts)
        idx = _ranges(s, counts)
        prims = order[idx]
        c = centroid[prims]
        cmin = np.minimum.reduceat(c, np.r_[0, np.cumsum(counts)[:-1]], axis=0)
        cmax = np.maximum.reduceat(c, np.r_[0, np.cumsum(counts)[:-1]], axis=0)
        axis = np.argmax(cmax - cmin, axis=1)
        extent = (cmax - cmin)[np.arange(len(level)), axis]
        scale = np.where(extent > 0, 1.0 / np.where(extent > 0, extent, 1.0), 0.0) * (1 - 1e-9)
        # one sort for all the nodes: node number + position along its axis in [0, 1);
        # a stable sort of deterministic input gives the same tree every time
        key = seg + (c[np.arange(len(c)), axis[seg]] - cmin[seg, axis[seg]]) * scale[seg]
        sort = np.argsort(key, kind="stable")
        prims = prims[sort]
        order[idx] = prims
        mid = _best_split(lo[prims], hi[prims], s, counts)
        first_child = len(starts) + 2 * np.arange(len(level))
        for node, child in zip(level.tolist(), first_child.tolist()):
            left[node] = child
        starts += np.stack([s, mid], axis=1).reshape(-1).tolist()
        ends += np.stack([mid, e], axis=1).reshape(-1).tolist()
        left += [-1] * (2 * len(level))
        levels += [depth] * (2 * len(level))
        level = np.arange(len(starts) - 2 * len(level), len(starts))
    starts, ends, left = np.array(starts), np.array(ends), np.array(left)
    m = len(starts)
    node_lo = np.empty((m, 3))
    node_hi = np.empty((m, 3))
    leaf = left < 0
    leaves = np.nonzero(leaf)[0]
    by_start = leaves[np.argsort(starts[leaves])]  # the leaves partition `order`
    node_lo[by_start] = np.minimum.reduceat(lo[order], starts[by_start], axis=0)
    node_hi[by_start] = np.maximum.reduceat(hi[order], starts[by_start], axis=0)
    levels = np.array(levels)
    for lev in range(depth - 1, -1, -1):  # children are one level below their parents
        inner = np.nonzero(~leaf & (levels == lev))[0]
        a = left[inner]
        node_lo[inner] = np.minimum(node_lo[a], node_lo[a + 1])
        node_hi[inner] = np.maximum(node_hi[a], node_hi[a + 1])
    count = np.where(leaf, ends - starts, 0)
    first = np.where(leaf, starts, 0)
    return Bvh(node_lo, node_hi, left, first, count, order, depth)


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenated ``arange(start, start + count)`` for every pair, vectorized."""
    total = int(counts.sum())
    offsets = np.repeat(starts - np.r_[0, np.cumsum(counts)[:-1]], counts)
    return np.arange(total) + offsets


def _best_split(lo: np.ndarray, hi: np.ndarray, starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Per node (its primitives sorted along its axis, consecutive in ``lo``/``hi``),
    the split position among :data:`SPLIT_FRACTIONS` of lowest surface-area cost
    (area of each side's bounds times its primitive count)."""
    base = np.r_[0, np.cumsum(counts)[:-1]]
    best_cost = np.full(len(counts), np.inf)
    best = starts + counts // 2
    for f in SPLIT_FRACTIONS:
        k = np.clip(np.round(counts * f).astype(np.int64), 1, counts - 1)  # left side size
        # bounds of [base, base + k) and [base + k, base + count): reduceat over interleaved cuts
        cuts = np.stack([base, base + k], axis=1).reshape(-1)
        lmin = np.minimum.reduceat(lo, cuts, axis=0)
        lmax = np.maximum.reduceat(hi, cuts, axis=0)
        left_area = _half_area(lmin[0::2], lmax[0::2])
        # the right side runs to the next node's base (reduceat's segments end at the next cut)
        right_area = _half_area(lmin[1::2], lmax[1::2])
        cost = left_area * k + right_area * (counts - k)
        better = cost < best_cost
        best_cost[better] = cost[better]
        best[better] = (starts + k)[better]
    return best
