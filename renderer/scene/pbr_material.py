"""The glTF 2.0 metallic-roughness material as plain data: a material kind beside
the course's :class:`~renderer.scene.material.Material`, lit by the same point,
directional and spot lights, evaluated per fragment (Phong shading).

With base colour b (factor x texture x vertex colour), metallic m, roughness r
(alpha = r^2), and for each light L_i with attenuation att_i, the colour is

    I = ambient * b * occlusion + emissive
        + sum_i att_i L_i pi f(L_i, V) max(N.L_i, 0)

where f is the BRDF of the glTF 2.0 specification (appendix B):

    f = (1 - m) [(1 - F_d) b / pi + F_d D V_s] + m F_m D V_s
    F_d = 0.04 + 0.96 (1 - V.H)^5,  F_m = b + (1 - b) (1 - V.H)^5

D the GGX distribution and V_s the height-correlated Smith visibility, the same
functions the course's ``torrance-sparrow`` illumination uses
(``shaders/include/brdf.glsl``). The factor pi is the course's convention for a
light's colour: a white light head-on on a white Lambertian surface gives 1, as the
course's ``diffuse`` does; so a dielectric of base colour b lights like a course
material with ``diffuse = b`` (minus the few per cent of Fresnel reflection) and a
metal like ``torrance-sparrow`` with ``specular = b``. ``ambient`` is the course's
constant ambient light, scaled by the base colour and the occlusion texture
(glTF's occlusion only darkens indirect light, and this is the only indirect light
there is).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.checks import choice, number, numbers, vector
from .material import KeyedOnChange, check_drawing, rgb

ALPHA_MODES = ("opaque", "mask", "blend")


@dataclass(frozen=True)
class TextureInput:
    """A texture as a material input: which :class:`~renderer.Texture` and which
    set of texture coordinates (0: ``Mesh.texcoords``, 1: ``Mesh.texcoords1``)."""

    texture: object
    texcoord: int = 0

    def __post_init__(self):
        from .texture import Texture

        if not isinstance(self.texture, Texture):
            raise ArgumentTypeError(f"texture must be a renderer.Texture, got {type(self.texture).__name__}")
        if self.texcoord not in (0, 1):
            raise ArgumentError(f"texcoord must be 0 or 1 (the mesh's texcoords or texcoords1), got {self.texcoord!r}")


def _texture_input(value, name: str) -> TextureInput | None:
    if value is None or isinstance(value, TextureInput):
        return value
    from .texture import Texture

    if isinstance(value, Texture):
        return TextureInput(value)
    raise ArgumentTypeError(f"{name} must be a renderer.Texture, a TextureInput or None, got {type(value).__name__}")


def _unit(value, name: str) -> float:
    v = number(value, name, "a number in [0, 1]")
    if not 0.0 <= v <= 1.0:
        raise ArgumentError(f"{name} must be in [0, 1], got {v}")
    return v


@dataclass(eq=False)
class PbrMaterial(KeyedOnChange):
    """glTF 2.0's ``pbrMetallicRoughness`` material (defaults are the
    specification's: white, metallic 1, roughness 1, opaque).

    ``base_color``: linear RGBA (an RGB triple has alpha 1), multiplied by
    ``base_color_texture`` (sampled as sRGB) and the mesh's vertex colours.
    ``metallic`` and ``roughness`` are multiplied by the blue and green channels of
    ``metallic_roughness_texture``. ``normal_texture``: a tangent-space normal map
    (x scaled by ``normal_scale``), with the mesh's tangents or, without them, a
    frame from the texture coordinates' screen derivatives. ``occlusion_texture``
    (red channel, mixed in by ``occlusion_strength``) darkens the ambient term.
    ``emissive`` (linear RGB, already multiplied by any emissive strength) times
    ``emissive_texture`` (sRGB) is added. ``alpha_mode``: ``opaque`` (alpha
    ignored), ``mask`` (fragments with alpha below ``alpha_cutoff`` are discarded,
    the rest are opaque) or ``blend`` (blended over what is behind, drawn after the
    opaque objects, back to front, without depth writes). ``double_sided`` as for
    :class:`~renderer.Material`; back faces of double-sided surfaces are lit with
    the normal turned toward the viewer. Textures are :class:`~renderer.Texture`
    or :class:`TextureInput` (to choose a texture-coordinate set). ``point_size``,
    ``point_shape``, ``line_width`` and ``wireframe`` are those of
    :class:`~renderer.Material`.
    """

    unlit = False  # always lit (see Material.unlit for the course's unlit colours)

    base_color: tuple = (1.0, 1.0, 1.0, 1.0)
    metallic: float = 1.0
    roughness: float = 1.0
    base_color_texture: object = None
    metallic_roughness_texture: object = None
    normal_texture: object = None
    normal_scale: float = 1.0
    occlusion_texture: object = None
    occlusion_strength: float = 1.0
    emissive: tuple = (0.0, 0.0, 0.0)
    emissive_texture: object = None
    alpha_mode: str = "opaque"
    alpha_cutoff: float = 0.5
    double_sided: bool | None = None
    ambient: tuple = (0.0, 0.0, 0.0)
    point_size: float = 1.0
    point_shape: str = "square"
    line_width: float = 1.0
    wireframe: bool = False
    name: str | None = field(default=None, compare=False)

    #: The slots that may hold a texture, in the order the GL layer binds them.
    TEXTURES = ("base_color_texture", "metallic_roughness_texture", "normal_texture", "occlusion_texture",
                "emissive_texture")

    def __post_init__(self):
        c = numbers(self.base_color, "base_color", "3 or 4 numbers (r g b [a])")
        if c.size == 3:
            c = np.append(c, 1.0)
        c = vector(c, "base_color", 4, what="3 or 4 numbers (r g b [a])")
        if np.any(c < 0) or c[3] > 1:
            raise ArgumentError(f"base_color must not be negative, and its alpha at most 1, got {c.tolist()}")
        self.base_color = tuple(float(x) for x in c)
        self.metallic = _unit(self.metallic, "metallic")
        self.roughness = _unit(self.roughness, "roughness")
        self.normal_scale = number(self.normal_scale, "normal_scale")
        self.occlusion_strength = _unit(self.occlusion_strength, "occlusion_strength")
        self.emissive = rgb(self.emissive, "emissive")
        self.ambient = rgb(self.ambient, "ambient")
        choice(self.alpha_mode, "alpha_mode", ALPHA_MODES)
        self.alpha_cutoff = number(self.alpha_cutoff, "alpha_cutoff", "a non-negative number")
        if self.alpha_cutoff < 0:
            raise ArgumentError(f"alpha_cutoff must be a non-negative number, got {self.alpha_cutoff}")
        for slot in self.TEXTURES:
            setattr(self, slot, _texture_input(getattr(self, slot), slot))
        check_drawing(self, ("wireframe",))

    @property
    def blended(self) -> bool:
        """Whether the material is blended over what is behind it (drawn late, sorted)."""
        return self.alpha_mode == "blend"

    def textures(self) -> list[tuple[str, TextureInput]]:
        """The slots that hold a texture, with it."""
        return [(slot, getattr(self, slot)) for slot in self.TEXTURES if getattr(self, slot) is not None]

    def _compute_key(self) -> tuple:
        textures = tuple((id(t.texture), t.texcoord) if t is not None else None
                         for t in (getattr(self, s) for s in self.TEXTURES))
        return (self.base_color, self.metallic, self.roughness, self.normal_scale, self.occlusion_strength,
                self.emissive, self.alpha_mode, self.alpha_cutoff, self.double_sided, self.ambient, textures,
                self.point_size, self.point_shape, self.line_width, self.wireframe)
