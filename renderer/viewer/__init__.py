"""The interactive viewer: a window drawn by the same passes as offscreen images.

:class:`Viewer` (``viewer.py``) is the window and its loop, :mod:`.keys` the key
table, :mod:`.state` what the keys change; the camera controls it uses are
:mod:`renderer.controls`."""

from __future__ import annotations

from ..controls.orbit import OrbitCamera, trackball_point, trackball_rotation
from .keys import keys_help
from .state import ViewState

__all__ = ["Viewer", "OrbitCamera", "ViewState", "keys_help", "trackball_point", "trackball_rotation"]


def __getattr__(name: str):
    if name == "Viewer":  # loads GLFW: only when a window is wanted
        from .viewer import Viewer

        return Viewer
    raise AttributeError(f"module 'renderer.viewer' has no attribute {name!r}")
