"""Materials as plain data: the colours of the course's lighting equation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SHADINGS = ("flat", "gouraud", "phong")
ILLUMINATIONS = ("phong", "blinn-phong", "torrance-sparrow")


def rgb(value, name: str = "colour") -> tuple[float, float, float]:
    """Validate an RGB triple (an RGBA quadruple's alpha is dropped)."""
    a = np.asarray(value, dtype=np.float64).reshape(-1)
    if a.size == 4:
        a = a[:3]
    if a.size != 3:
        raise ValueError(f"{name} must have 3 components (r g b), got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    if np.any(a < 0):
        raise ValueError(f"{name} must not be negative, got {a.tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(eq=False)
class Material:
    """What a surface reflects. With lights L_i and attenuation att_i the colour is
    ``I = ambient + emission + sum_i att_i L_i (diffuse max(N.L, 0) + specular max(N.H, 0)^shininess)``.

    ``shading`` chooses where that is evaluated (``flat``, ``gouraud``, ``phong``) and
    ``illumination`` which specular formula (``blinn-phong``, ``phong``,
    ``torrance-sparrow`` with ``roughness``). Defaults follow the course: ambient 0.2,
    everything else black, per-pixel Blinn-Phong.
    """

    ambient: tuple = (0.2, 0.2, 0.2)
    diffuse: tuple = (0.0, 0.0, 0.0)
    specular: tuple = (0.0, 0.0, 0.0)
    emission: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    shading: str = "phong"
    illumination: str = "blinn-phong"
    roughness: float = 0.5
    texture: object = None  # a renderer.Texture: multiplies ambient, emission and diffuse
    uv_scale: tuple = (1.0, 1.0)  # texture coordinates are multiplied by this (repeats)
    name: str | None = field(default=None, compare=False)

    def __post_init__(self):
        self.ambient = rgb(self.ambient, "ambient")
        self.diffuse = rgb(self.diffuse, "diffuse")
        self.specular = rgb(self.specular, "specular")
        self.emission = rgb(self.emission, "emission")
        self.shininess = float(self.shininess)
        if not math.isfinite(self.shininess) or self.shininess < 0:
            raise ValueError(f"shininess must be a non-negative number, got {self.shininess}")
        if self.shading not in SHADINGS:
            raise ValueError(f"shading must be one of {', '.join(SHADINGS)}, got {self.shading!r}")
        if self.illumination not in ILLUMINATIONS:
            raise ValueError(f"illumination must be one of {', '.join(ILLUMINATIONS)}, got {self.illumination!r}")
        self.roughness = float(self.roughness)
        if not (0.0 < self.roughness <= 1.0):
            raise ValueError(f"roughness must be in (0, 1], got {self.roughness}")
        if self.texture is not None:
            from .texture import Texture

            if not isinstance(self.texture, Texture):
                raise ValueError(f"texture must be a renderer.Texture, got {type(self.texture).__name__}")
        su, sv = (float(v) for v in np.asarray(self.uv_scale, dtype=np.float64).reshape(2))
        if not (math.isfinite(su) and math.isfinite(sv)) or su == 0 or sv == 0:
            raise ValueError(f"uv_scale must be two finite, non-zero numbers, got {self.uv_scale}")
        self.uv_scale = (su, sv)

    def key(self) -> tuple:
        """A hashable summary, equal for materials that draw identically."""
        return (self.ambient, self.diffuse, self.specular, self.emission, self.shininess,
                self.shading, self.illumination, self.roughness, id(self.texture), self.uv_scale)
