"""Several cameras in one image, as a grid of equal cells (row-major, the first
camera top left): the cells of the offscreen :meth:`OffscreenRenderer.render_grid`
and of the viewer's multi-view layout."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ArgumentError


def grid_shape(count: int, columns: int | None = None) -> tuple[int, int]:
    """(rows, columns) for ``count`` cells: ``columns`` given, else as square as
    possible (columns >= rows)."""
    if count < 1:
        raise ArgumentError("a grid needs at least one camera")
    if columns is None:
        columns = math.ceil(math.sqrt(count))
    if isinstance(columns, bool) or not isinstance(columns, int) or columns < 1:
        raise ArgumentError(f"columns must be a whole number >= 1, got {columns!r}")
    columns = min(columns, count)
    return math.ceil(count / columns), columns


def grid_viewports(count: int, width: int, height: int, columns: int | None = None) -> list[tuple]:
    """The GL viewports ``(x, y, w, h)`` (origin bottom left) of ``count`` cells
    splitting a ``width`` x ``height`` framebuffer, row-major from the top left."""
    rows, cols = grid_shape(count, columns)
    xs = [round(c * width / cols) for c in range(cols + 1)]
    ys = [round(r * height / rows) for r in range(rows + 1)]
    cells = []
    for i in range(count):
        r, c = divmod(i, cols)
        top, bottom = ys[r], ys[r + 1]  # from the top
        cells.append((xs[c], height - bottom, xs[c + 1] - xs[c], bottom - top))
    return cells


def tile(images, columns: int | None = None, background=0) -> np.ndarray:
    """Equal-sized images as one grid image, row-major from the top left; unused
    cells are filled with ``background``."""
    images = [np.asarray(im) for im in images]
    rows, cols = grid_shape(len(images), columns)
    h, w = images[0].shape[:2]
    out = np.full((rows * h, cols * w) + images[0].shape[2:], background, dtype=images[0].dtype)
    for i, im in enumerate(images):
        r, c = divmod(i, cols)
        out[r * h:(r + 1) * h, c * w:(c + 1) * w] = im
    return out
