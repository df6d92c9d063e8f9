"""The path tracer's render options, checked before anything is drawn."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import ArgumentError, ArgumentTypeError

DEFAULT_SPP = 64
DEFAULT_MAX_BOUNCES = 8
MAX_SPP = 1 << 20
MAX_BOUNCES = 1024


def _whole(value, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise ArgumentTypeError(f"{name} must be a whole number, got {value!r}")
    v = int(value.__index__())
    if not low <= v <= high:
        raise ArgumentError(f"{name} must be in [{low}, {high}], got {v}")
    return v


@dataclass(frozen=True)
class PathOptions:
    """``spp``: samples per pixel (with ``time_limit``: at most that many; ``None``:
    :data:`DEFAULT_SPP`, or no bound under a time limit); ``seed``: the noise (the
    same seed on the same machine gives the same bytes), a whole number in [0, 2^32);
    ``max_bounces``: scattering events a path may have (1: direct light only, 0:
    emitters seen directly); ``time_limit``: seconds after which no further pass is
    started (progressive: the image is the passes finished, at least one);
    ``denoise``: Intel Open Image Denoise on the radiance, fed the albedo and normals."""

    spp: int | None = None
    seed: int = 0
    max_bounces: int = DEFAULT_MAX_BOUNCES
    time_limit: float | None = None
    denoise: bool = False

    def __post_init__(self):
        if self.spp is not None:
            object.__setattr__(self, "spp", _whole(self.spp, "spp", 1, MAX_SPP))
        object.__setattr__(self, "seed", _whole(self.seed, "seed", 0, 2**32 - 1))
        object.__setattr__(self, "max_bounces", _whole(self.max_bounces, "max_bounces", 0, MAX_BOUNCES))
        if self.time_limit is not None:
            if isinstance(self.time_limit, bool) or not isinstance(self.time_limit, (int, float)):
                raise ArgumentTypeError(f"time_limit must be a number of seconds, got {self.time_limit!r}")
            if not (math.isfinite(self.time_limit) and self.time_limit > 0):
                raise ArgumentError(f"time_limit must be a positive number of seconds, got {self.time_limit!r}")
        if not isinstance(self.denoise, bool):
            raise ArgumentTypeError(f"denoise must be True or False, got {self.denoise!r}")

    @property
    def passes(self) -> int:
        """The most passes (samples per pixel) to run."""
        if self.spp is not None:
            return self.spp
        return MAX_SPP if self.time_limit is not None else DEFAULT_SPP
