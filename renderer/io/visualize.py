"""Pictures of data to look at: depth, normals and labels as 8-bit images, several
images side by side, PNG bytes for notebooks (:class:`Picture`, :func:`show`).
Nothing here needs IPython: Jupyter calls ``_repr_png_`` by itself."""

from __future__ import annotations

import io
import sys

import numpy as np

from ..errors import RendererError
from .images import to_uint8


def png_bytes(image) -> bytes:
    """An (H, W[, C]) image (uint8, or float in [0, 1]) as PNG file bytes."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(to_uint8(image))).save(buffer, format="PNG")
    return buffer.getvalue()


def depth_picture(depth: np.ndarray) -> np.ndarray:
    """Depth (inf = nothing) as grey, near bright and far dark, black where nothing was drawn."""
    d = np.asarray(depth, dtype=np.float64)
    finite = np.isfinite(d)
    out = np.zeros(d.shape, np.uint8)
    if finite.any():
        lo, hi = d[finite].min(), d[finite].max()
        scale = (hi - lo) or 1.0
        out[finite] = np.round(255.0 - 215.0 * (d[finite] - lo) / scale).astype(np.uint8)
    return out


def normals_picture(normals: np.ndarray) -> np.ndarray:
    """Unit normals as colours (n + 1) / 2; black where the normal is zero."""
    n = np.asarray(normals, dtype=np.float64)
    out = np.round((n + 1.0) * 127.5).clip(0, 255).astype(np.uint8)
    out[~np.any(n != 0, axis=-1)] = 0
    return out


def label_colors(labels: np.ndarray) -> np.ndarray:
    """A distinct, stable colour per integer label (hues by the golden ratio), (N, 3) uint8."""
    labels = np.asarray(labels, dtype=np.int64)
    hue = (labels * 0.618033988749895 + 0.1) % 1.0
    h6 = hue * 6.0
    x = 1.0 - np.abs(h6 % 2.0 - 1.0)
    sector = h6.astype(int) % 6
    rgb = np.zeros(labels.shape + (3,))
    table = [(1, x, 0), (x, 1, 0), (0, 1, x), (0, x, 1), (x, 0, 1), (1, 0, x)]
    for s, (r, g, b) in enumerate(table):
        m = sector == s
        for c, v in enumerate((r, g, b)):
            rgb[..., c][m] = (v[m] if isinstance(v, np.ndarray) else v)
    return np.round(40 + 215 * rgb).astype(np.uint8)


def label_picture(labels: np.ndarray) -> np.ndarray:
    """Integer labels (ids, classes) in distinct colours; black for negative ones (background)."""
    labels = np.asarray(labels)
    out = np.zeros(labels.shape + (3,), np.uint8)
    drawn = labels >= 0
    if drawn.any():
        values, inverse = np.unique(labels[drawn], return_inverse=True)
        out[drawn] = label_colors(values)[inverse]
    return out


def picture_of(data) -> np.ndarray:
    """Any array a render gives back as a picture to look at: uint8 images and float
    images in [0, 1] as they are; integer ids and classes (int32, any signed or
    wide integers) in :func:`label_picture`'s stable colours; depth (a float (H, W)
    with ``inf`` for the background, or any value outside [0, 1]; or uint16, as in
    a depth PNG, 0 for no data) as :func:`depth_picture`'s grey; normals (float
    (H, W, 3) with negative components) as :func:`normals_picture`'s colours;
    booleans (masks) black and white."""
    a = np.asarray(data)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.dtype == np.bool_:
        return a.astype(np.uint8) * 255
    if a.dtype == np.uint8:
        return a
    if a.ndim == 2 and a.dtype == np.uint16:
        return depth_picture(np.where(a > 0, a.astype(np.float64), np.inf))
    if np.issubdtype(a.dtype, np.integer):
        if a.ndim != 2:
            raise RendererError(f"integer data to show must be (H, W) labels, got shape {a.shape}")
        return label_picture(a)
    if np.issubdtype(a.dtype, np.floating) and a.size:
        finite = np.isfinite(a)
        if a.ndim == 2 and (not finite.all() or a.min() < 0.0 or a.max() > 1.0):
            return depth_picture(a)
        if a.ndim == 3 and a.shape[2] == 3 and finite.all() and a.min() < 0.0:
            return normals_picture(a)
    return a


def strip(images, gap: int = 4) -> np.ndarray:
    """Images (any of grey, RGB, RGBA; same height) side by side as one RGB image, ``gap`` pixels apart."""
    rgb = []
    for im in images:
        a = to_uint8(picture_of(im))
        if a.ndim == 2:
            a = np.repeat(a[:, :, None], 3, axis=2)
        rgb.append(a[:, :, :3])
    h = max(a.shape[0] for a in rgb)
    w = sum(a.shape[1] for a in rgb) + gap * (len(rgb) - 1)
    out = np.full((h, w, 3), 255, np.uint8)
    x = 0
    for a in rgb:
        out[:a.shape[0], x:x + a.shape[1]] = a
        x += a.shape[1] + gap
    return out


class Picture:
    """An image that notebooks show (``_repr_png_``): the last expression of a
    Jupyter cell, or ``IPython.display.display(picture)``."""

    def __init__(self, image):
        self.image = np.asarray(image)
        to_uint8(self.image)  # fails now, not when shown, for an array that is no image

    def _repr_png_(self) -> bytes:
        return png_bytes(self.image)

    def __repr__(self) -> str:
        return f"<Picture {self.image.shape[1]}x{self.image.shape[0]}>"


def show(*images):
    """Show images (arrays, or anything with ``_repr_png_`` such as a
    :class:`~renderer.render.outputs.RenderResult`) in a notebook; several are put
    side by side. Each array is shown as :func:`picture_of` makes it: colour as it
    is, instance ids and classes in stable colours, depth as grey (near bright),
    normals as (n + 1) / 2. Returns the :class:`Picture` (so it is also shown when it is the
    cell's last expression). Uses IPython's ``display`` only when IPython is
    already running; it is not a dependency."""
    if not images:
        raise RendererError("show() needs at least one image")
    parts = []
    for im in images:
        if hasattr(im, "images"):  # a RenderResult: each of its outputs
            parts.extend(im.images().values())
        else:
            parts.append(im)
    picture = Picture(picture_of(parts[0]) if len(parts) == 1 else strip(parts))
    ipython = sys.modules.get("IPython")
    if ipython is not None and getattr(ipython, "get_ipython", lambda: None)() is not None:
        from IPython.display import display

        display(picture)
        return None
    return picture
