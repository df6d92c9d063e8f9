"""Textures as plain data: an image (and optionally its mipmap levels) plus how to
sample it. The renderer uploads a texture once per context, the first time a
material that uses it is drawn, and shares it between materials.

Texture coordinate (0, 0) is the image's bottom-left corner and (1, 1) its top-right,
as in OBJ and OpenGL practice; images are given top row first, as files store them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TextureError
from ..io.images import read_image
from .budgets import DEFAULT_BUDGETS, raise_hint

#: Filters, by name; the ones that sample mipmaps are in :data:`MIPMAP_FILTERS`.
#: (The GL layer, ``renderer.gl.gpu_texture``, says which GL filters each one means.)
FILTERS = ("nearest", "linear", "nearest-mipmap", "trilinear", "anisotropic")
MIPMAP_FILTERS = frozenset(("nearest-mipmap", "trilinear", "anisotropic"))
WRAPS = ("repeat", "mirrored-repeat", "clamp-to-edge")


class Texture:
    """An image to map onto surfaces.

    ``source``: a path to an image file (anything Pillow reads) or an array
    (H, W), (H, W, 1|3|4) of uint8 or float32. ``levels``: optional list of arrays,
    the mipmap levels below the base (each half the size of the one before, down to
    any level); without it mipmaps are generated on upload (``glGenerateMipmap``)
    for the filters that use them. ``filter``: one of :data:`FILTERS`; ``wrap``: one
    of :data:`WRAPS`, or a pair of them (along u, along v). ``srgb``: whether the colours are sRGB-encoded (sampled through
    an sRGB format so lighting sees linear values); ``None`` decides from the file
    (a PNG's sRGB or gAMA chunk, or an sRGB ICC profile) and is False for arrays.
    ``downscale``: shrink an image larger than the GL's maximum texture size
    instead of refusing it. ``origin``: where the texture comes from (``"scene.txt:4"``),
    for the messages of errors found later, at upload. A path is read as a regular
    file of at most ``Budgets.max_asset_bytes``.
    """

    def __init__(self, source, *, levels=None, filter: str = "trilinear", wrap: str = "repeat",
                 srgb: bool | None = None, downscale: bool = False, anisotropy: float | None = None,
                 name: str | None = None, origin: str | None = None):
        self.filter, (self.wrap_s, self.wrap_t) = check_sampling(filter, wrap)  # wraps along u and along v
        self.wrap = self.wrap_s if self.wrap_s == self.wrap_t else (self.wrap_s, self.wrap_t)
        self.downscale = bool(downscale)
        self.anisotropy = anisotropy
        self.path = None
        self.origin = origin
        file_srgb = False
        if isinstance(source, (str, Path)):
            self.path = Path(source)
            image, file_srgb = read_image(self.path, "texture image", max_file_bytes=DEFAULT_BUDGETS.max_asset_bytes,
                                          hint=raise_hint("max_asset_bytes"))
            name = name or self.path.name
        else:
            image = source
        self.name = name
        self.image = _as_texture_array(image, "texture image")
        self.srgb = bool(file_srgb) if srgb is None else bool(srgb)
        if self.srgb and self.image.dtype != np.uint8:
            raise TextureError("an sRGB texture must be 8-bit (uint8); float data is always linear")
        self.levels = None
        if levels is not None:
            self.levels = [_as_texture_array(level, f"mipmap level {i + 1}") for i, level in enumerate(levels)]
            self._check_levels()

    @property
    def width(self) -> int:
        return self.image.shape[1]

    @property
    def height(self) -> int:
        return self.image.shape[0]

    @property
    def uses_mipmaps(self) -> bool:
        return self.filter in MIPMAP_FILTERS

    def _check_levels(self) -> None:
        h, w = self.image.shape[:2]
        for i, level in enumerate(self.levels, start=1):
            h, w = max(1, h // 2), max(1, w // 2)
            if level.shape[:2] != (h, w):
                raise TextureError(f"mipmap level {i} must be {w}x{h} (half of the level above), got "
                                   f"{level.shape[1]}x{level.shape[0]}")
            if level.shape[2:] != self.image.shape[2:] or level.dtype != self.image.dtype:
                raise TextureError(f"mipmap level {i} must have the base image's channels and type")

    def __repr__(self) -> str:
        return (f"<Texture {self.name or ''} {self.width}x{self.height}x{self.image.shape[2]} "
                f"{self.filter} {self.wrap}{' srgb' if self.srgb else ''}>")


def check_sampling(filter: str, wrap) -> tuple[str, tuple[str, str]]:
    """A texture's filter (one of :data:`FILTERS`) and its wrap modes along u and v
    (each one of :data:`WRAPS`; one mode for both, or a pair)."""
    if filter not in FILTERS:
        raise TextureError(f"unknown texture filter {filter!r}; use one of {', '.join(FILTERS)}")
    pair = tuple(wrap) if isinstance(wrap, (tuple, list)) and len(wrap) == 2 else (wrap, wrap)
    for w in pair:
        if w not in WRAPS:
            raise TextureError(f"unknown texture wrap mode {w!r}; use one of {', '.join(WRAPS)}")
    return filter, pair


def checkerboard(size: int = 256, squares: int = 8, color_a=(1.0, 1.0, 1.0), color_b=(0.1, 0.1, 0.1)) -> np.ndarray:
    """A ``size`` x ``size`` RGB uint8 checkerboard of ``squares`` x ``squares``
    squares, ``color_a`` in the bottom-left corner."""
    if size < 1 or squares < 1:
        raise TextureError("checkerboard size and squares must be positive")
    idx = (np.arange(size) * squares // size)
    check = (idx[:, None] + idx[None, :]) % 2  # rows from the top
    check = check[::-1] if squares % 2 == 0 else check  # keep color_a at the bottom-left
    a = np.round(np.asarray(color_a, float) * 255).astype(np.uint8)
    b = np.round(np.asarray(color_b, float) * 255).astype(np.uint8)
    out = np.where(check[:, :, None] == 0, a, b)
    return np.ascontiguousarray(out)


def _as_texture_array(image, what: str) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 3, 4):
        raise TextureError(f"{what} must be (H, W) or (H, W, 1|3|4), got shape {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise TextureError(f"{what} is empty ({a.shape[1]}x{a.shape[0]})")
    if a.dtype == np.uint8:
        pass
    elif np.issubdtype(a.dtype, np.floating):
        a = a.astype(np.float32)
        if not np.all(np.isfinite(a)):
            raise TextureError(f"{what} contains NaN or infinity")
    else:
        raise TextureError(f"{what} must be uint8 or float32, got {a.dtype}")
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a
