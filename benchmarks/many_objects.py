"""A scene factory for ``benchmarks/batch.py``: the 1000-object workload W2 of
``workloads.py`` (1000 separate meshes of 320 triangles), whose frames are mostly
single-threaded work (a draw call per object, llvmpipe's vertex stage), so one
worker leaves a core free. Used as ``"scene": "many_objects:scene"``."""

from __future__ import annotations


def scene():
    from workloads import build, to_renderer_scene

    return to_renderer_scene(build("W2"))[0]
