"""JSON sidecar files (the camera of a rendered image, and what its ids mean) and
NumPy ``.npy`` arrays, written atomically like the images (a temporary file
beside the target, then a rename)."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from ..errors import RendererError
from .images import _atomic_write


def _plain(value):
    """``value`` with numpy arrays and scalars as lists and numbers, and
    non-finite floats as the strings ``"inf"``, ``"-inf"`` and ``"nan"`` (strict
    JSON has no literal for them)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float):
        if not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return value + 0.0  # no "-0.0"
    return value


def json_text(data: dict) -> str:
    """``data`` as indented, strict JSON text (see :func:`_plain`), each list of
    numbers (a vector, a matrix row) on one line."""
    return _format(_plain(data), "") + "\n"


def _format(value, indent: str) -> str:
    inner = indent + "  "
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_format(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list) and value and not all(isinstance(v, (int, float)) for v in value):
        return "[\n" + ",\n".join(inner + _format(v, inner) for v in value) + "\n" + indent + "]"
    return json.dumps(value, allow_nan=False)


def save_json(path, data: dict) -> Path:
    """Write ``data`` as JSON, atomically."""
    text = json_text(data).encode("utf-8")
    return _atomic_write(path, lambda f: f.write(text))


def load_json(path) -> dict:
    """Read a JSON object from ``path``; a missing or malformed file is a
    :class:`RendererError` naming it."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RendererError(f"JSON file not found: {path}") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RendererError(f"cannot read JSON from {path}: {exc}") from None
    if not isinstance(data, dict):
        raise RendererError(f"{path} must hold a JSON object, got {type(data).__name__}")
    return data


def npy_bytes(array: np.ndarray) -> bytes:
    """An array as the bytes of a NumPy ``.npy`` file (exact dtype and values)."""
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(array), allow_pickle=False)
    return buffer.getvalue()


def save_npy(path, array: np.ndarray) -> Path:
    """Write an array as a NumPy ``.npy`` file (exact dtype and values), atomically."""
    data = npy_bytes(array)
    return _atomic_write(path, lambda f: f.write(data))
