"""Scene factories for the batch tests (``"scene": "batch_scenes:markers"`` in a job):
importable by spawned workers and Dask workers, since the tests' folder is on
``sys.path`` (pytest puts it there; the CLI tests pass it in PYTHONPATH)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from renderer import Material, Scene, shapes
from renderer.math import transforms

RED = (1.0, 0.0, 0.0)
GREEN = (0.0, 1.0, 0.0)
MARKER_RADIUS = 0.08


def markers(offset: float = 1.0) -> Scene:
    """Two small self-lit spheres, red at (+offset, 0, 0) and green at (-offset, 0, 0),
    on black: the bounds' centre is the origin. No camera, no lights."""
    scene = Scene(background=(0, 0, 0))
    for colour, x in ((RED, offset), (GREEN, -offset)):
        scene.add(shapes.sphere(MARKER_RADIUS, 24, 24),
                  material=Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0), emission=colour),
                  matrix=transforms.translate(x, 0.0, 0.0))
    return scene


def gated(index: int = 0, hold_from: int = 0) -> Scene:
    """The :func:`markers` scene, held back in the jobs with ``index >= hold_from``
    while the folder $BATCH_GATE has no file ``open``: such a job first leaves a
    file ``waiting-<index>`` there. A test can so stop a batch at a state it waits
    for (the frames before ``hold_from`` written, every worker inside a frame) and
    interrupt it there, then let the frames in flight finish."""
    gate = os.environ.get("BATCH_GATE")
    if gate and index >= hold_from:
        Path(gate, f"waiting-{index}").touch()
        while not Path(gate, "open").exists():
            time.sleep(0.01)
    return markers()


def crash() -> Scene:
    """Kills the worker process, as a crash in a driver would."""
    os._exit(3)


def raises() -> Scene:
    raise ValueError("this factory always fails")


def not_a_scene():
    return 42
