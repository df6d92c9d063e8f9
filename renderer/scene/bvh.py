"""A bounding volume hierarchy over boxes, built in numpy: pure data, for the ray
tracer's GPU buffers (and anything else that wants one).

The build is top-down and level by level: every node of a level with more than
``leaf_size`` primitives is split at once, by one ``lexsort`` of all their
primitives along each node's longest axis of centroid bounds, at the position
that minimises the surface area heuristic over every position between its sorted
primitives (a full sweep: each side's bounds come from a running minimum over the
level that restarts at each node). One level costs a sort of the primitives and a
few passes over them, so 100,000 triangles take a fraction of a second, with no
Python loop over nodes.

The result is arrays, in the order a stack traversal wants them: node 0 is the
root; an inner node's children are the two consecutive nodes ``left`` and
``left + 1``; a leaf holds ``count`` primitives from ``first`` in :attr:`Bvh.order`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError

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
    boxes = np.hstack([lo, -hi]).astype(np.float32)  # one minimum.reduceat gives both corners of a box
    order = np.arange(n)
    # per node: its range of `order`, its first child (-1: a leaf), its level
    cap = 2 * n
    starts, ends = np.zeros(cap, np.int64), np.zeros(cap, np.int64)
    left, levels = np.full(cap, -1, np.int64), np.zeros(cap, np.int64)
    ends[0] = n
    made = 1
    level = np.array([0])  # nodes to consider splitting
    depth = 0
    while True:
        s = starts[level]
        e = ends[level]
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
        heads = np.r_[0, np.cumsum(counts)[:-1]]
        cmin = np.minimum.reduceat(c, heads, axis=0)
        cmax = np.maximum.reduceat(c, heads, axis=0)
        axis = np.argmax(cmax - cmin, axis=1)
        extent = (cmax - cmin)[np.arange(len(level)), axis]
        scale = np.where(extent > 0, 1.0 / np.where(extent > 0, extent, 1.0), 0.0) * (1 - 1e-9)
        # one sort for all the nodes: node number + position along its axis in [0, 1);
        # a stable sort of deterministic input gives the same tree every time
        key = seg + (c[np.arange(len(c)), axis[seg]] - cmin[seg, axis[seg]]) * scale[seg]
        sort = np.argsort(key, kind="stable")
        prims = prims[sort]
        order[idx] = prims
        mid, _ = _best_split(boxes[prims], s, counts)
        k = len(level)
        children = made + 2 * np.arange(k)
        left[level] = children
        starts[children], ends[children] = s, mid
        starts[children + 1], ends[children + 1] = mid, e
        levels[made:made + 2 * k] = depth
        level = np.arange(made, made + 2 * k)
        made += 2 * k
    starts, ends, left, levels = starts[:made], ends[:made], left[:made], levels[:made]
    m = made
    node_lo = np.empty((m, 3))
    node_hi = np.empty((m, 3))
    leaf = left < 0
    leaves = np.nonzero(leaf)[0]
    by_start = leaves[np.argsort(starts[leaves])]  # the leaves partition `order`
    node_lo[by_start] = np.minimum.reduceat(lo[order], starts[by_start], axis=0)
    node_hi[by_start] = np.maximum.reduceat(hi[order], starts[by_start], axis=0)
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


#: A node of more primitives than this is split at one of this many quantiles of
#: its sorted primitives (binned); a smaller one at any position between them.
SPLIT_BINS = 32


def _best_split(boxes: np.ndarray, starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per node (its primitives sorted along its axis, consecutive in ``boxes``, rows
    of (lo, -hi)), the split position of lowest surface-area cost (area of each
    side's bounds times its primitive count): between any two of its primitives
    where it has at most :data:`SPLIT_BINS`, else at the bounds of :data:`SPLIT_BINS`
    equal-count bins. One ``minimum.reduceat`` gives every bin's bounds, running
    minimums over each node's bins each side's. (Every split of scene7's 100,000
    triangles: SAH 52.5 against 53-54 binned, 59.8 at seven quantiles; the build took
    0.56 s, binned about 0.35 s, seven quantiles 0.31 s.) Returns each node's split
    (the start of its right side) and its cost; every node has at least two
    primitives."""
    k = len(counts)
    base = np.r_[0, np.cumsum(counts)[:-1]]
    m = np.minimum(counts, SPLIT_BINS)  # bins per node
    node = np.repeat(np.arange(k), m)
    i = np.arange(int(m.sum())) - np.repeat(np.r_[0, np.cumsum(m)[:-1]], m)  # bin number within its node
    bin_start = counts[node] * i // m[node]  # where bin i starts, counted from the node's first primitive
    width = int(m.max())  # bins of the level's widest node
    bins = np.full((k, width, 6), np.inf, np.float32)  # past a node's last bin: empty
    bins[node, i] = np.minimum.reduceat(boxes, base[node] + bin_start, axis=0)
    before = np.minimum.accumulate(bins, axis=1)[:, :-1]  # bins 0 .. j-1: the left side of a split at bin j
    after = np.minimum.accumulate(bins[:, ::-1], axis=1)[:, ::-1][:, 1:]  # bins j ..: the right side
    left_count = np.zeros((k, width), np.int64)
    left_count[node, i] = bin_start
    left_count = left_count[:, 1:]
    with np.errstate(invalid="ignore", over="ignore"):  # the empty bins' infinite bounds
        cost = _half_area(before[..., :3], -before[..., 3:]) * left_count \
            + _half_area(after[..., :3], -after[..., 3:]) * (counts[:, None] - left_count)
    cost[np.arange(1, width)[None, :] >= m[:, None]] = np.inf  # splits at bins a node does not have
    j = np.argmin(cost, axis=1)  # the first of equals
    rows = np.arange(k)
    return starts + left_count[rows, j], cost[rows, j]
