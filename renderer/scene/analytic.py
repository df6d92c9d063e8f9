"""Analytic shapes a mesh stands for: what a ray tracer intersects exactly where
the rasterizer draws the tessellation.

A :class:`Sphere` sits in the mesh's own coordinates, so it is placed (and, under
a non-uniform scale, made an ellipsoid) by the node's world matrix, exactly like
the mesh's vertices: the course's HW3 ``sphere x y z r`` under its transform.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ArgumentError
from ..math.checks import number, vector


@dataclass(frozen=True)
class Sphere:
    """The sphere of ``radius`` about ``center``, in the coordinates of the mesh
    that carries it."""

    center: tuple = (0.0, 0.0, 0.0)
    radius: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "center", tuple(float(v) for v in vector(self.center, "center")))
        r = number(self.radius, "radius", "a positive number")
        if r <= 0:
            raise ArgumentError(f"radius must be a positive number, got {r}")
        object.__setattr__(self, "radius", r)


#: The analytic shapes a Mesh may carry.
ANALYTIC_SHAPES = (Sphere,)
