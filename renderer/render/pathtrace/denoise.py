"""Denoising a path-traced frame with Intel Open Image Denoise, through the
optional ``pyoidn`` package (``pip install 'cse167-renderer[denoise]'``)."""

from __future__ import annotations

import numpy as np

from ...errors import RendererError

EXTRA = "pip install 'cse167-renderer[denoise]'"


class DenoiserMissing(RendererError):
    """denoise=True without the pyoidn package."""


def denoise(radiance: np.ndarray, albedo: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The radiance (H, W, 3) float32, linear HDR, denoised by OIDN's ``RT`` filter
    fed the albedo (clamped to [0, 1]) and the normals (unit, world space)."""
    try:
        import pyoidn
    except ImportError:
        raise DenoiserMissing(f"denoise=True needs Intel Open Image Denoise's Python package pyoidn, the "
                              f"'denoise' extra: {EXTRA}") from None
    color = np.ascontiguousarray(np.maximum(radiance, 0.0), np.float32)
    aux_albedo = np.ascontiguousarray(np.clip(albedo, 0.0, 1.0), np.float32)
    aux_normal = np.ascontiguousarray(np.clip(normals, -1.0, 1.0), np.float32)
    return np.asarray(pyoidn.denoise(color, aux_albedo, aux_normal, hdr=True), np.float32)
