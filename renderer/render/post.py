"""Passes over the rendered image (post-processing), as plain data.

A chain is a list of effects run in order after the scene pass: each reads the
image so far (linear and unclamped, so that exposure and tone mapping see values
above 1) and, where it needs them, the surfaces' eye-space normals and depth, and
writes the next image. ``OffscreenRenderer.render(scene, camera, post=[...])`` runs
a chain on a frame and ``OffscreenRenderer.post_process(image, [...])`` on any image;
the GL side is :mod:`renderer.gl.post`.

An effect is a sequence of :class:`Step`\\ s: a fragment shader over the image
(``{"vertex": "post.vert", "fragment": ...}``, a full-screen triangle) or a compute
shader (``{"compute": ...}``, one invocation per pixel, writing image unit 0), with
its defines and uniforms. Built-ins: :class:`ToneMap` (exposure and a tone curve),
:class:`FXAA`, :class:`Outline` (depth and normal discontinuities), :class:`Blur`
(separable Gaussian, two compute steps) and :class:`UserPass` (your own fragment
shader, which includes ``post.glsl``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.checks import choice, number
from ..scene.material import rgb
from ..scene.program import uniform_value

FULL_SCREEN = "post.vert"
TONE_CURVES = ("clamp", "reinhard", "aces")
MAX_BLUR_RADIUS = 32


@dataclass(frozen=True)
class Step:
    """One shader run over the image: ``stages`` (a fragment program over a
    full-screen triangle, or a compute program), ``defines`` and ``uniforms``."""

    stages: tuple
    defines: tuple = ()
    uniforms: tuple = ()

    @property
    def compute(self) -> bool:
        return dict(self.stages).keys() == {"compute"}


def _fragment(name: str, defines: dict | None = None, **uniforms) -> Step:
    return Step((("vertex", FULL_SCREEN), ("fragment", name)), tuple(sorted((defines or {}).items())),
                tuple(uniforms.items()))


@dataclass(frozen=True)
class ToneMap:
    """``c' = curve(exposure * c)``: ``clamp`` (min(c, 1)), ``reinhard`` (c / (1 + c))
    or ``aces`` (Narkowicz's fit of the ACES filmic curve)."""

    exposure: float = 1.0
    curve: str = "reinhard"
    needs_surface = False

    def __post_init__(self):
        exposure = number(self.exposure, "exposure", "a positive number")
        if exposure <= 0:
            raise ArgumentError(f"exposure must be a positive number, got {exposure}")
        object.__setattr__(self, "exposure", exposure)
        choice(self.curve, "curve", TONE_CURVES)

    def steps(self) -> list[Step]:
        return [_fragment("post_tonemap.frag", {"TONEMAP": f"TONEMAP_{self.curve.upper()}"}, exposure=self.exposure)]


@dataclass(frozen=True)
class FXAA:
    """Fast approximate antialiasing (Lottes' FXAA 3.11, console variant): blends
    along high-contrast edges, leaves flat regions as they are."""

    needs_surface = False

    def steps(self) -> list[Step]:
        return [_fragment("post_fxaa.frag")]


@dataclass(frozen=True)
class Outline:
    """Outlines where the surfaces are discontinuous: a pixel whose depth differs
    from a neighbour's ``width`` pixels away (left, right, up, down) by more than
    ``depth_threshold`` times the nearer depth, or whose normal turns by more than
    ``normal_degrees`` from it, takes ``color``."""

    color: tuple = (0.0, 0.0, 0.0)
    depth_threshold: float = 0.05
    normal_degrees: float = 45.0
    width: int = 1
    needs_surface = True

    def __post_init__(self):
        object.__setattr__(self, "color", rgb(self.color, "color"))
        threshold = number(self.depth_threshold, "depth_threshold", "a positive number")
        if threshold <= 0:
            raise ArgumentError(f"depth_threshold must be a positive number, got {threshold}")
        object.__setattr__(self, "depth_threshold", threshold)
        degrees = number(self.normal_degrees, "normal_degrees", "an angle in degrees, 0 to 180")
        if not 0 <= degrees <= 180:
            raise ArgumentError(f"normal_degrees must be an angle in degrees, 0 to 180, got {degrees}")
        object.__setattr__(self, "normal_degrees", degrees)
        if isinstance(self.width, bool) or not isinstance(self.width, (int, np.integer)) or not 1 <= self.width <= 16:
            raise ArgumentError(f"width must be a whole number of pixels, 1 to 16, got {self.width!r}")

    def steps(self) -> list[Step]:
        return [_fragment("post_outline.frag", depth_threshold=self.depth_threshold,
                          normal_cosine=math.cos(math.radians(self.normal_degrees)), outline_color=self.color,
                          width=int(self.width))]


@dataclass(frozen=True)
class Blur:
    """A Gaussian blur of ``radius`` pixels (weights ``exp(-k^2 / (2 sigma^2))`` for
    ``|k| <= radius``, normalized; ``sigma`` defaults to radius / 2), separable: a
    horizontal then a vertical compute pass, the image clamped at its borders."""

    radius: int = 2
    sigma: float | None = None
    needs_surface = False

    def __post_init__(self):
        r = self.radius
        if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or not 1 <= r <= MAX_BLUR_RADIUS:
            raise ArgumentError(f"radius must be a whole number of pixels, 1 to {MAX_BLUR_RADIUS}, got {r!r}")
        if self.sigma is not None:
            sigma = number(self.sigma, "sigma", "a positive number")
            if sigma <= 0:
                raise ArgumentError(f"sigma must be a positive number, got {sigma}")
            object.__setattr__(self, "sigma", sigma)

    def weights(self) -> np.ndarray:
        """The weights for offsets 0 .. radius (both sides use them), normalized."""
        sigma = self.sigma if self.sigma is not None else self.radius / 2.0
        k = np.arange(self.radius + 1, dtype=np.float64)
        w = np.exp(-k * k / (2.0 * sigma * sigma))
        return w / (w[0] + 2.0 * w[1:].sum())

    def steps(self) -> list[Step]:
        w = np.zeros(MAX_BLUR_RADIUS + 1)
        w[: self.radius + 1] = self.weights()
        common = (("radius", int(self.radius)), ("weights", tuple(float(x) for x in w)))
        defines = (("MAX_RADIUS", MAX_BLUR_RADIUS),)
        return [Step((("compute", "post_blur.comp"),), defines, (("direction", (1, 0)), *common)),
                Step((("compute", "post_blur.comp"),), defines, (("direction", (0, 1)), *common))]


@dataclass(frozen=True)
class UserPass:
    """Your own pass: a fragment shader file that ``#include "post.glsl"`` (which
    declares ``image``, ``surface``, ``resolution``, ``uv`` and ``frag_color``) with
    ``uniforms`` of its own; ``needs_surface=True`` fills ``surface`` (normals and
    depth) for it."""

    path: str
    uniforms: dict = field(default_factory=dict)
    needs_surface: bool = False

    def __post_init__(self):
        if not isinstance(self.path, (str, os.PathLike)):
            raise ArgumentTypeError(f"path must be a path to a GLSL fragment shader, got {type(self.path).__name__}")
        resolved = Path(os.path.abspath(Path(os.fspath(self.path)).expanduser()))
        if not resolved.is_file():
            raise ArgumentError(f"post pass shader: file not found: {os.fspath(self.path)}")
        object.__setattr__(self, "path", str(resolved))
        # read once, now, with its includes (bounded as a Program's files are); the GL
        # layer compiles this text and reads nothing of the user's
        from ..scene.budgets import DEFAULT_BUDGETS, raise_hint
        from ..scene.glsl import own_include, read_glsl

        object.__setattr__(self, "_source", read_glsl(
            resolved, what="post pass shader", search=(own_include(),), max_bytes=DEFAULT_BUDGETS.max_shader_bytes,
            hint=raise_hint("max_shader_bytes")))
        object.__setattr__(self, "uniforms", {k: uniform_value(k, v) for k, v in dict(self.uniforms).items()})
        if any(not isinstance(v, (int, float, tuple)) for v in self.uniforms.values()):
            raise ArgumentTypeError("a post pass's uniforms are numbers, vectors or matrices (no textures)")

    def __hash__(self):
        return hash((self.path, tuple(self.uniforms)))

    def steps(self) -> list[Step]:
        return [Step((("vertex", FULL_SCREEN), ("fragment", self._source)), (), tuple(self.uniforms.items()))]


EFFECTS = (ToneMap, FXAA, Outline, Blur, UserPass)


def check_chain(post) -> list:
    """A post-processing chain: a list (or tuple) of effects, or one effect."""
    if post is None:
        return []
    if isinstance(post, EFFECTS):
        post = [post]
    if not isinstance(post, (list, tuple)):
        raise ArgumentTypeError(f"post must be a list of effects (ToneMap, FXAA, Outline, Blur, UserPass), "
                                f"got {type(post).__name__}")
    for i, effect in enumerate(post):
        if not isinstance(effect, EFFECTS):
            raise ArgumentTypeError(f"post[{i}] must be an effect (ToneMap, FXAA, Outline, Blur, UserPass), "
                                    f"got {type(effect).__name__}")
    return list(post)


def parse_chain(spec: str) -> list:
    """A chain from its text, as the command line's ``--post`` takes it: effects
    separated by commas, each a name with ``:``-separated arguments: ``tonemap[:EXPOSURE[:CURVE]]``,
    ``fxaa``, ``outline[:DEPTH_THRESHOLD[:NORMAL_DEGREES]]``, ``blur[:RADIUS[:SIGMA]]``, or
    the path of a fragment shader file (a user pass)."""
    chain = []
    for item in (part.strip() for part in spec.split(",")):
        if not item:
            raise ArgumentError(f"post: an empty effect in {spec!r}")
        name, *args = item.split(":")
        maker = _NAMED.get(name.lower())
        if maker is None:
            if name.endswith(".frag"):
                chain.append(UserPass(item))
                continue
            raise ArgumentError(f"post: unknown effect {name!r}; use tonemap, fxaa, outline, blur or a .frag file")
        try:
            chain.append(maker(*args))
        except TypeError:
            raise ArgumentError(f"post: too many arguments for {name!r}: {item!r}") from None
        except ArgumentError as exc:
            message = str(exc)
            raise ArgumentError(message if message.startswith("post:") else f"post: {item}: {message}") from None
    return chain


def _float(text: str, what: str) -> float:
    """A finite number as the scene files write them (ASCII decimal and exponent
    forms: no ``1_0``, ``inf`` or ``nan``)."""
    from ..loaders.scene_file.tokens import parse_number

    value = parse_number(text.strip(" \t"))
    if value is None:
        raise ArgumentError(f"post: {what} must be a number, got {text!r}")
    if not math.isfinite(value):
        raise ArgumentError(f"post: {what} must be a finite number, got {text!r}")
    return value


def _int(text: str, what: str) -> int:
    value = _float(text, what)
    if value != int(value):
        raise ArgumentError(f"post: {what} must be a whole number, got {text!r}")
    return int(value)


_NAMED = {
    "tonemap": lambda exposure="1", curve="reinhard": ToneMap(_float(exposure, "exposure"), curve),
    "fxaa": lambda: FXAA(),
    "outline": lambda depth="0.05", degrees="45": Outline(depth_threshold=_float(depth, "depth_threshold"),
                                                          normal_degrees=_float(degrees, "normal_degrees")),
    "blur": lambda radius="2", sigma=None: Blur(_int(radius, "radius"), None if sigma is None else _float(sigma, "sigma")),
}


def encode(linear: np.ndarray, srgb: bool = False) -> np.ndarray:
    """The chain's float result as the uint8 image the renderer returns: clamped to
    [0, 1], sRGB-encoded where asked, rounded."""
    c = np.clip(linear, 0.0, 1.0)
    if srgb:
        rgb_part = c[..., :3]
        c = c.copy()
        c[..., :3] = np.where(rgb_part <= 0.0031308, 12.92 * rgb_part,
                              1.055 * np.power(rgb_part, 1.0 / 2.4) - 0.055)
    return np.floor(c * 255.0 + 0.5).astype(np.uint8)
