"""Checking an image size against the GL's limits before anything is allocated."""

from __future__ import annotations

import numpy as np

from ..errors import SizeBudgetError, SizeError
from ..scene.budgets import raise_hint


def check_size(width, height, samples, limits: dict | None, max_pixel_samples: int | None = None) -> tuple[int, int, int]:
    """Validate a framebuffer size against the GL's limits, before allocating;
    ``limits=None`` checks only what needs no context (whole, positive numbers, and
    width x height x samples within ``max_pixel_samples``)."""
    for name, v in (("width", width), ("height", height), ("samples", samples)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise SizeError(f"{name} must be an integer, got {v!r}")
    width, height, samples = int(width), int(height), int(samples)
    if width <= 0 or height <= 0:
        raise SizeError(f"image size must be positive, got {width}x{height}")
    if samples < 1:
        raise SizeError(f"samples must be at least 1 (1 turns multisampling off), got {samples}")
    if max_pixel_samples is not None and width * height * samples > max_pixel_samples:
        raise _about_size(SizeBudgetError(
            f"image size {width}x{height} at samples={samples} is {width * height * samples} pixel samples, over "
            f"the budget of {max_pixel_samples}; use fewer samples (--samples) or a smaller size, or "
            + raise_hint("max_pixel_samples")))
    if limits is None:
        return width, height, samples
    max_rb = limits["max_renderbuffer_size"]
    max_vw, max_vh = limits["max_viewport_dims"]
    if width > min(max_rb, max_vw) or height > min(max_rb, max_vh):
        raise _about_size(SizeError(
            f"image size {width}x{height} is beyond this OpenGL's limit of "
            f"{min(max_rb, max_vw)}x{min(max_rb, max_vh)} (GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS)"
        ))
    if samples > 1 and samples > limits["max_samples"]:
        raise SizeError(f"samples={samples} is more than this OpenGL supports (GL_MAX_SAMPLES = {limits['max_samples']})")
    return width, height, samples


def _about_size(exc: SizeError) -> SizeError:
    """Mark an error as one about the image size (so that the command line reports
    it at the scene file's ``size`` line when the size came from there)."""
    exc.about_size = True
    return exc
