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


def axis_cameras(scene, aspect: float, margin: float = 1.1) -> list:
    """Orthographic views of the whole scene along three world axes (front: down
    -z, top: down -y, side: down -x), each fitted to the scene's bounds with
    ``margin`` for an image of ``aspect`` (width / height): the fixed cells of the
    viewer's multi-view layout."""
    from ..scene.camera import Camera

    bounds = scene.bounds()
    if bounds is None:
        bounds = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    lo, hi = bounds
    centre = (lo + hi) / 2.0
    half = np.maximum((hi - lo) / 2.0, 1e-6) * margin
    depth = float(np.linalg.norm(half)) * 2.0 + 1.0
    cameras = []
    # (direction toward the eye, up, the two axes spanning the image)
    for toward, up, (a, b) in (((0, 0, 1), (0, 1, 0), (0, 1)), ((0, 1, 0), (0, 0, -1), (0, 2)),
                               ((1, 0, 0), (0, 1, 0), (2, 1))):
        xmag = max(half[a], half[b] * aspect)
        eye = centre + np.asarray(toward, float) * depth
        cam = Camera.orthographic(xmag, xmag / aspect, near=0.0, far=2.0 * depth)
        cameras.append(cam.look_at(eye, centre, up))
    return cameras
