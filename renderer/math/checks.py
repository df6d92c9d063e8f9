"""Checking the values users pass in, with one message style: every failure is an
:class:`~renderer.errors.ArgumentError` (a ``ValueError``) that names the argument
and says what was expected. Shared by every data class, so that no bare numpy or
``float()`` error reaches a user."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ArgumentError


def _show(value) -> str:
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= 60 else text[:57] + "..."


def numbers(value, name: str, expected: str) -> np.ndarray:
    """``value`` as a flat float64 array, or an error naming ``name``."""
    try:
        return np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be {expected}, got {_show(value)}") from None


def vector(value, name: str, size: int = 3, *, what: str | None = None) -> np.ndarray:
    """A finite float64 vector of ``size`` components."""
    expected = what or f"{size} finite numbers"
    a = numbers(value, name, expected)
    if a.size != size:
        raise ArgumentError(f"{name} must be {expected}, got {a.size} component{'s' * (a.size != 1)}")
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{name} must be finite, got {a.tolist()}")
    return a


def number(value, name: str, expected: str = "a finite number") -> float:
    """A finite float."""
    if isinstance(value, (str, bytes)) or isinstance(value, bool):
        raise ArgumentError(f"{name} must be {expected}, got {_show(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be {expected}, got {_show(value)}") from None
    if not math.isfinite(v):
        raise ArgumentError(f"{name} must be {expected}, got {v}")
    return v


def choice(value, name: str, choices) -> object:
    """One of ``choices``."""
    if value not in choices:
        raise ArgumentError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    return value


def matrix4(value, name: str = "matrix", finite: bool = True) -> np.ndarray:
    """A 4x4 float64 matrix (a fresh array), finite unless ``finite=False``."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be a finite 4x4 matrix, got {_show(value)}") from None
    if a.shape != (4, 4):
        raise ArgumentError(f"{name} must be a finite 4x4 matrix, got shape {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        raise ArgumentError(f"{name} must be a finite 4x4 matrix, got non-finite entries")
    return a
