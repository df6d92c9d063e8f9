"""Materials as plain data: the colours of the course's lighting equation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.checks import choice, number, numbers, vector

SHADINGS = ("flat", "gouraud", "phong")
ILLUMINATIONS = ("phong", "blinn-phong", "torrance-sparrow")
POINT_SHAPES = ("square", "round")


def rgb(value, name: str = "colour") -> tuple[float, float, float]:
    """Validate an RGB triple (an RGBA quadruple's alpha is dropped)."""
    a = numbers(value, name, "3 numbers (r g b)")
    if a.size == 4:
        a = a[:3]
    a = vector(a, name, 3, what="3 numbers (r g b)")
    if np.any(a < 0):
        raise ArgumentError(f"{name} must not be negative, got {a.tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


def check_drawing(m, flags) -> None:
    """The fields every material kind shares, checked (and normalized) in place:
    ``double_sided``, the boolean ``flags``, ``point_size``, ``line_width`` and
    ``point_shape``."""
    if m.double_sided is not None and not isinstance(m.double_sided, bool):
        raise ArgumentTypeError(f"double_sided must be True, False or None (decided per mesh), "
                                f"got {m.double_sided!r}")
    for flag in flags:
        if not isinstance(getattr(m, flag), (bool, np.bool_)):
            raise ArgumentTypeError(f"{flag} must be True or False, got {getattr(m, flag)!r}")
        setattr(m, flag, bool(getattr(m, flag)))
    for size in ("point_size", "line_width"):
        v = number(getattr(m, size), size, "a positive number of pixels")
        if v <= 0:
            raise ArgumentError(f"{size} must be a positive number of pixels, got {v}")
        setattr(m, size, v)
    choice(m.point_shape, "point_shape", POINT_SHAPES)


class KeyedOnChange:
    """A material's :meth:`key` worked out once and kept until a field is set
    (the drawer asks every object's material for it every frame): a subclass
    names the computation ``_compute_key``."""

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name != "_key":
            object.__setattr__(self, "_key", None)

    def __getstate__(self):  # a copy in another process works its key out again (it holds ids)
        state = self.__dict__.copy()
        state.pop("_key", None)
        return state

    def key(self) -> tuple:
        """A hashable summary, equal for materials that draw identically; the same
        object while no field was set."""
        key = self.__dict__.get("_key")
        if key is None:
            key = self._key = self._compute_key()
        return key


@dataclass(eq=False)
class Material(KeyedOnChange):
    """What a surface reflects. With lights L_i and attenuation att_i the colour is
    ``I = ambient + emission + sum_i att_i L_i (diffuse max(N.L, 0) + specular max(N.H, 0)^shininess)``.

    ``shading`` chooses where that is evaluated (``flat``, ``gouraud``, ``phong``) and
    ``illumination`` which specular formula (``blinn-phong``, ``phong``,
    ``torrance-sparrow`` with ``roughness``). Defaults follow the course: ambient 0.2,
    everything else black, per-pixel Blinn-Phong.

    ``double_sided``: ``None`` (the default) culls the back faces of closed meshes
    (:attr:`Mesh.closed`), which are never visible, and draws open ones from both
    sides; ``True`` never culls, ``False`` always culls back faces.

    ``unlit=True`` ignores lights: the colour is the vertex colour, else
    ``diffuse`` (times the texture), as point clouds, lines and labels want.
    ``point_size`` (pixels) and ``point_shape`` (``square`` or ``round``, a disc of
    that diameter) apply to point meshes, ``line_width`` (pixels, clamped to the
    GL's range) to line meshes and wireframes; ``wireframe=True`` draws this
    material's triangles as their outlines.
    ``shader``: a :class:`~renderer.scene.program.Program` of your own GLSL files
    (the stages it leaves out are ours). ``edges``: a colour to draw the triangles'
    edges in over the shaded surface (one pass, a geometry shader; ``None``: none),
    ``edge_width`` pixels wide. ``face_normals``: light every triangle with its own
    geometric normal (faceted), whatever normals the mesh has.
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
    double_sided: bool | None = None  # None: cull back faces of closed meshes; True: never; False: always
    unlit: bool = False
    point_size: float = 1.0
    point_shape: str = "square"
    line_width: float = 1.0
    wireframe: bool = False
    shader: object = None  # a renderer.Program: the user's own GLSL
    edges: tuple | None = None  # wireframe colour over the shaded surface (None: no overlay)
    edge_width: float = 1.0  # of the edges, in pixels
    face_normals: bool = False  # light with each triangle's geometric normal
    name: str | None = field(default=None, compare=False)

    def __post_init__(self):
        self.ambient = rgb(self.ambient, "ambient")
        self.diffuse = rgb(self.diffuse, "diffuse")
        self.specular = rgb(self.specular, "specular")
        self.emission = rgb(self.emission, "emission")
        self.shininess = number(self.shininess, "shininess", "a non-negative number")
        if self.shininess < 0:
            raise ArgumentError(f"shininess must be a non-negative number, got {self.shininess}")
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        self.roughness = number(self.roughness, "roughness", "a number in (0, 1]")
        if not (0.0 < self.roughness <= 1.0):
            raise ArgumentError(f"roughness must be in (0, 1], got {self.roughness}")
        if self.texture is not None:
            from .texture import Texture

            if not isinstance(self.texture, Texture):
                raise ArgumentTypeError(f"texture must be a renderer.Texture, got {type(self.texture).__name__}")
        su, sv = vector(self.uv_scale, "uv_scale", 2, what="two finite, non-zero numbers")
        if su == 0 or sv == 0:
            raise ArgumentError(f"uv_scale must be two finite, non-zero numbers, got {self.uv_scale}")
        self.uv_scale = (float(su), float(sv))
        check_drawing(self, ("unlit", "wireframe"))
        if self.shader is not None:
            from .program import Program

            if not isinstance(self.shader, Program):
                raise ArgumentTypeError(f"shader must be a renderer.Program, got {type(self.shader).__name__}")
        if self.edges is not None:
            self.edges = rgb(self.edges, "edges")
        self.edge_width = number(self.edge_width, "edge_width", "a positive number of pixels")
        if not 0.0 < self.edge_width <= 64.0:
            raise ArgumentError(f"edge_width must be a number of pixels in (0, 64], got {self.edge_width}")
        if not isinstance(self.face_normals, bool):
            raise ArgumentTypeError(f"face_normals must be True or False, got {self.face_normals!r}")

    def _compute_key(self) -> tuple:
        return (self.ambient, self.diffuse, self.specular, self.emission, self.shininess,
                self.shading, self.illumination, self.roughness, id(self.texture), self.uv_scale, self.double_sided,
                self.unlit, self.point_size, self.point_shape, self.line_width, self.wireframe,
                id(self.shader), self.edges, self.edge_width, self.face_normals)
