"""Lights as plain data. A light sits on a :class:`~renderer.scene.Node` (or directly
in a :class:`~renderer.scene.Scene`) and is transformed by the model-view in effect
there, exactly like geometry: positions as points (w = 1), directions as vectors (w = 0).

Units, the course's (OpenGL's fixed pipeline): what a light gives is
``color x intensity`` (:attr:`radiance`), an RGB factor with no physical unit: a
white diffuse surface facing a light of radiance (1, 1, 1), unattenuated, is lit
to white (I = L D max(N.L, 0)). ``intensity`` (default 1) is only a factor on
``color``, for code written for pyrender or glTF, whose intensities are
physical (lux for directional lights, candela for point and spot lights, with
inverse-square falloff): such an intensity I is about ``intensity=I / pi`` here,
with ``attenuation=(0, 0, 1)`` for point and spot lights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError
from ..math.checks import number, numbers, vector
from .material import rgb


def _floats3(v, name) -> tuple[float, float, float]:
    return tuple(float(x) for x in vector(v, name))


def _intensity(value) -> float:
    v = number(value, "intensity", "a non-negative number (a factor on the colour)")
    if v < 0:
        raise ArgumentError(f"intensity must not be negative (it is a factor on the colour), got {value}")
    return v


class _Radiance:
    @property
    def radiance(self) -> tuple[float, float, float]:
        """What the light gives: ``color`` x ``intensity``."""
        return tuple(c * self.intensity for c in self.color)


@dataclass(eq=False)
class PointLight(_Radiance):
    """A light at ``position`` whose contribution, ``color`` x ``intensity``, is
    scaled by ``1 / (kc + kl d + kq d^2)`` with ``attenuation = (kc, kl, kq)`` and
    ``d`` the distance to the lit point (default (1, 0, 0): no falloff)."""

    position: tuple = (0.0, 0.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    intensity: float = 1.0

    def __post_init__(self):
        self.position = _floats3(self.position, "position")
        self.color = rgb(self.color, "color")
        self.intensity = _intensity(self.intensity)
        expected = "3 non-negative numbers (constant, linear, quadratic), not all zero"
        att = numbers(self.attenuation, "attenuation", expected)
        if att.size != 3 or not np.all(np.isfinite(att)) or np.any(att < 0) or not np.any(att > 0):
            raise ArgumentError(
                "attenuation must be 3 non-negative numbers (constant, linear, quadratic), "
                f"not all zero; got {np.asarray(self.attenuation).tolist()}"
            )
        self.attenuation = (float(att[0]), float(att[1]), float(att[2]))

    def homogeneous(self) -> np.ndarray:
        return np.array([*self.position, 1.0])


@dataclass(eq=False)
class DirectionalLight(_Radiance):
    """A light infinitely far away; ``direction`` points from the scene *toward* the
    light (OpenGL's w = 0 position). Never attenuated; it gives ``color`` x
    ``intensity``."""

    direction: tuple = (0.0, 0.0, 1.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self):
        self.direction = _floats3(self.direction, "direction")
        if math.hypot(*self.direction) == 0.0:
            raise ArgumentError("a directional light's direction must not be the zero vector")
        self.color = rgb(self.color, "color")
        self.intensity = _intensity(self.intensity)

    @property
    def attenuation(self) -> tuple:
        return (1.0, 0.0, 0.0)

    def homogeneous(self) -> np.ndarray:
        return np.array([*self.direction, 0.0])


@dataclass(eq=False)
class SpotLight(_Radiance):
    """A point light limited to a cone, as OpenGL defines it: with ``L`` the unit
    vector from the light to the lit point and ``D`` the unit ``direction``, points
    with ``L.D < cos(cutoff)`` get nothing, the others are scaled by
    ``max(L.D, 0)^exponent`` and attenuated like a point light. ``cutoff`` is in
    degrees, in [0, 90] (180 makes it a point light). It gives ``color`` x
    ``intensity``."""

    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    cutoff: float = 30.0
    exponent: float = 0.0
    color: tuple = (1.0, 1.0, 1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    intensity: float = 1.0

    def __post_init__(self):
        base = PointLight(self.position, self.color, self.attenuation, self.intensity)
        self.position, self.color, self.attenuation = base.position, base.color, base.attenuation
        self.intensity = base.intensity
        self.direction = _floats3(self.direction, "direction")
        if math.hypot(*self.direction) == 0.0:
            raise ArgumentError("a spot light's direction must not be the zero vector")
        self.cutoff = number(self.cutoff, "cutoff", "a number of degrees in [0, 90], or 180")
        if not (0.0 <= self.cutoff <= 90.0 or self.cutoff == 180.0):
            raise ArgumentError(f"spot cutoff must be in [0, 90] degrees or 180, got {self.cutoff}")
        self.exponent = number(self.exponent, "exponent", "a number in [0, 128]")
        if not (0.0 <= self.exponent <= 128.0):
            raise ArgumentError(f"spot exponent must be in [0, 128] (as in OpenGL), got {self.exponent}")

    def homogeneous(self) -> np.ndarray:
        return np.array([*self.position, 1.0])

    def homogeneous_direction(self) -> np.ndarray:
        return np.array([*self.direction, 0.0])


Light = PointLight | DirectionalLight | SpotLight

#: The most lights one scene may hold (the size of the shaders' light arrays).
MAX_LIGHTS = 64
