"""Image-based ambient light as plain data: an equirectangular environment image
shown as the background and lighting :class:`~renderer.PbrMaterial` surfaces
with its diffuse and specular reflection.

The image is prefiltered once, in numpy, when the Environment is made:

* diffuse: the irradiance E(N) = integral of L(l) max(N.l, 0) dl, as nine
  spherical-harmonic coefficients (Ramamoorthi and Hanrahan's), exact for
  environments of low frequency;
* specular: a mipmap chain whose level k holds the image convolved with the GGX
  lobe of roughness k / (levels - 1) (the split-sum approximation, with N = V = R),
  sampled at the reflected direction; the BRDF's scale and bias come from Karis'
  analytic fit (``shaders/include/pbr.glsl``).

Directions: the image's centre is the view down -z, its right half +x, its top
+y (u = 1/2 + atan2(x, -z) / 2 pi, v = 1/2 + asin(y) / pi, v up).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, TextureError
from ..io.images import read_image
from ..math.checks import number
from .texture import Texture

#: Roughness levels of the prefiltered chain (level k: roughness k / (LEVELS - 1)).
LEVELS = 6
BASE_WIDTH = 256  # the chain's base is at most this wide (and half as high), at least 64


class Environment:
    """``source``: a path to an equirectangular image (8-bit images are taken as
    sRGB and linearized) or a float array (H, W, 3), linear radiance (HDR).
    ``intensity`` scales it; ``background``: whether it is drawn behind the scene
    (else the scene's background colour is)."""

    def __init__(self, source, intensity: float = 1.0, background: bool = True, name: str | None = None):
        if isinstance(source, (str, Path)):
            image, _ = read_image(Path(source), "environment image")
            name = name or Path(source).name
            if image.dtype == np.uint8:
                image = srgb_to_linear(image[:, :, :3] / 255.0)
        else:
            image = np.asarray(source)
            if image.dtype == np.uint8:
                image = srgb_to_linear(image / 255.0)
        image = np.asarray(image, np.float64)
        if image.ndim == 2:
            image = image[:, :, None]
        if image.ndim != 3 or image.shape[2] not in (1, 3, 4) or image.shape[0] < 2 or image.shape[1] < 2:
            raise TextureError(f"an environment image must be (H, W, 3), at least 2x2, got shape {image.shape}")
        image = np.repeat(image, 3, axis=2) if image.shape[2] == 1 else image[:, :, :3]
        if not np.all(np.isfinite(image)) or image.min() < 0:
            raise TextureError("an environment image must be finite and not negative")
        self.intensity = number(intensity, "intensity", "a non-negative number")
        if self.intensity < 0:
            raise ArgumentError(f"intensity must not be negative, got {intensity}")
        if not isinstance(background, bool):
            raise ArgumentError(f"background must be True or False, got {background!r}")
        self.background = background
        self.name = name
        width = 1 << max(6, min(int(math.ceil(math.log2(image.shape[1]))), int(math.log2(BASE_WIDTH))))
        base = _resample(image, width)  # a power of two from 64 to BASE_WIDTH wide, as the image allows
        self.sh = irradiance_sh(base)  # (9, 3), of the unscaled image
        wrap = ("repeat", "clamp-to-edge")
        #: the prefiltered chain (level k: roughness k / (LEVELS - 1)), sampled by PbrMaterial surfaces
        self.texture = Texture(base.astype(np.float32), levels=_prefiltered(base), filter="trilinear", wrap=wrap,
                               name=name or "environment")
        #: the image itself, drawn as the background
        self.image = Texture(image.astype(np.float32), filter="trilinear", wrap=wrap, name=name or "environment",
                             downscale=True)

    def __repr__(self) -> str:
        return f"<Environment {self.name or ''} {self.texture.width}x{self.texture.height} x{self.intensity:g}>"


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def directions(height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (H, W, 3) of the texel centres of an equirectangular image
    (top row first) and their solid angles (H, W)."""
    v = 1.0 - (np.arange(height) + 0.5) / height  # top row: v near 1 (+y)
    u = (np.arange(width) + 0.5) / width
    lat = (v - 0.5) * math.pi
    lon = (u - 0.5) * 2 * math.pi
    x = np.cos(lat)[:, None] * np.sin(lon)[None, :]
    y = np.repeat(np.sin(lat)[:, None], width, axis=1)
    z = -np.cos(lat)[:, None] * np.cos(lon)[None, :]
    solid = np.repeat((np.cos(lat) * (math.pi / height) * (2 * math.pi / width))[:, None], width, axis=1)
    return np.stack([x, y, z], axis=-1), solid


def irradiance_sh(image: np.ndarray) -> np.ndarray:
    """The nine spherical-harmonic coefficients (9, 3) of the irradiance of
    ``image`` (Ramamoorthi and Hanrahan 2001), already multiplied by their
    convolution constants: E(n) = sum_k c_k Y_k(n)."""
    d, solid = directions(*image.shape[:2])
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    basis = np.stack([np.full_like(x, 0.282095), 0.488603 * y, 0.488603 * z, 0.488603 * x, 1.092548 * x * y,
                      1.092548 * y * z, 0.315392 * (3 * z * z - 1), 1.092548 * x * z, 0.546274 * (x * x - y * y)])
    coefficients = np.einsum("khw,hwc,hw->kc", basis, image, solid)
    band = np.array([math.pi, *[2 * math.pi / 3] * 3, *[math.pi / 4] * 5])
    return coefficients * band[:, None]


def _resample(image: np.ndarray, width: int) -> np.ndarray:
    """The image at ``width`` x ``width / 2`` (box-filtered down, or repeated up)."""
    h, w = image.shape[:2]
    out_h = width // 2
    rows = (np.arange(out_h)[:, None] * h // out_h + np.arange(max(1, h // out_h))[None, :]).clip(0, h - 1)
    cols = (np.arange(width)[:, None] * w // width + np.arange(max(1, w // width))[None, :]).clip(0, w - 1)
    return image[rows][:, :, cols].mean(axis=(1, 3))


def _prefiltered(base: np.ndarray) -> list[np.ndarray]:
    """Levels 1 .. LEVELS - 1 of the chain: each half the size of the one above,
    the image convolved with the GGX lobe of its roughness about each texel's
    direction (weights D(N.H) max(N.L, 0) dL, normalized; N.H^2 = (1 + R.L) / 2)."""
    levels = []
    for k in range(1, LEVELS):
        width = base.shape[1] >> k
        source = _resample(base, max(16, min(base.shape[1], 256 >> k)))  # finer sources for the narrow lobes
        src_dir, src_solid = directions(*source.shape[:2])
        src_dir = src_dir.reshape(-1, 3).astype(np.float32)
        src = (source.reshape(-1, 3) * src_solid.reshape(-1, 1)).astype(np.float32)
        solid = src_solid.reshape(-1).astype(np.float32)
        out_dir, _ = directions(width // 2, width)
        out_dir = out_dir.reshape(-1, 3).astype(np.float32)
        a2 = np.float32(((k / (LEVELS - 1)) ** 2) ** 2)
        out = np.empty((len(out_dir), 3), np.float32)
        for start in range(0, len(out_dir), 1024):
            cos = out_dir[start:start + 1024] @ src_dir.T  # (n, m): R.L
            k_ = (1 + cos) * (0.5 * (a2 - 1)) + 1  # N.H^2 (a2 - 1) + 1
            w = np.maximum(cos, 0) / (k_ * k_)  # D(N.H) max(N.L, 0), up to the constant a2 / pi
            out[start:start + 1024] = (w @ src) / np.maximum(w @ solid, 1e-30)[:, None]
        levels.append(out.reshape(width // 2, width, 3))
    return levels
