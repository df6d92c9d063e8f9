"""Material kinds: for each material class, in one place, how every pass and
method treats it (the registry pygfx keeps from material class to the code that
draws it).

A :class:`MaterialKind` says of its materials:

* :meth:`~MaterialKind.color_variant`: the shader variant of the colour pass for a
  mesh and the frame's :class:`~renderer.render.variants.OutputFeatures`;
* :meth:`~MaterialKind.packed`: its uniform data and texture slots
  (:class:`PackedMaterial`: what the GL layer writes and binds, render textures
  included);
* :meth:`~MaterialKind.textures`: every texture it samples (so render textures
  are drawn before the frame that shows them);
* :meth:`~MaterialKind.blends` and :meth:`~MaterialKind.coverage`: whether it is
  blended over what is behind, and how the passes other than colour (depth,
  geometry outputs, shadow maps) cover the same pixels as the colour pass
  (an alpha test, or none);
* :meth:`~MaterialKind.untraced`: the features of one material on one mesh that
  the ray tracer cannot draw (see :mod:`renderer.render.methods`).

The passes' methods take the GPU mesh (``has_texcoords``, ``has_colors``,
``is_points``, ``patches`` ...), :meth:`~MaterialKind.untraced` the scene's
:class:`~renderer.scene.mesh.Mesh`.

:func:`kind_of` finds a material's kind by its class; a new material class is a new
kind registered in :data:`KINDS`, and nothing else asks what class a material is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import ArgumentTypeError
from ..scene.material import Material
from ..scene.pbr_material import PbrMaterial
from ..scene.render_texture import RenderTexture
from .variants import LIGHT_BUCKETS, MeshVariant, OutputFeatures, PbrVariant

_F4 = np.float32


@dataclass(frozen=True)
class PackedMaterial:
    """What the GL layer sets for one material: ``data`` (bytes) written to the
    uniform ``uniform``, ``instance_row`` (its record of the instanced block, or
    None where the kind is never instanced) and ``samplers``, (uniform name,
    texture) pairs bound to texture units 0, 1, ... in order."""

    uniform: str
    data: bytes
    instance_row: bytes | None = None
    samplers: tuple = ()


@dataclass(frozen=True)
class Coverage:
    """How a pass other than colour covers what the colour pass covers for one
    material: ``mode`` ``"opaque"`` (every fragment), ``"mask"`` (fragments whose
    alpha is at least ``cutoff``) or ``"blend"`` (fragments with any alpha: the
    nearest blended surface there); alpha is ``factor`` times the vertex colour's
    alpha (``vertex_alpha``) times the alpha of ``texture`` (a TextureInput, or
    None) at its texture-coordinate set."""

    mode: str = "opaque"
    factor: float = 1.0
    cutoff: float = 0.0
    texture: object = None
    vertex_alpha: bool = False

    @property
    def tested(self) -> bool:
        return self.mode != "opaque"


OPAQUE = Coverage()


def round_points(material, mesh) -> bool:
    """Whether this object is points drawn as discs (every pass draws them so)."""
    return mesh.is_points and material.point_shape == "round"


class MaterialKind:
    """The base of the kinds: see the module docstring."""

    material_type: ClassVar[type]
    name: ClassVar[str]

    def textures(self, m) -> list:
        raise NotImplementedError

    def blends(self, m) -> bool:
        return False

    def coverage(self, m, mesh) -> Coverage:
        return OPAQUE

    def color_variant(self, m, mesh, output: OutputFeatures, options, environment: bool = False):
        """The colour pass's variant; ``environment``: the frame has an Environment."""
        raise NotImplementedError

    def packed(self, m, variant) -> PackedMaterial:
        raise NotImplementedError

    def untraced(self, m, mesh) -> list[str]:
        raise NotImplementedError


def _common_untraced(m, mesh) -> list[str]:
    """What neither kind's material draws under the ray tracer, on any mesh (a
    scene :class:`~renderer.scene.mesh.Mesh`)."""
    out = []
    if mesh.mode == "points":
        out.append("point meshes")
    elif mesh.mode in ("lines", "line_strip", "line_loop"):
        out.append("line meshes")
    if m.wireframe:
        out.append("material wireframe")
    if m.double_sided is False and not mesh.closed:
        out.append("double_sided=False (culled back faces) on an open mesh")
    return out


class CourseKind(MaterialKind):
    """The course's :class:`~renderer.scene.material.Material`: the lighting
    equation's colours, ``shaders/mesh.*`` (or a user's program), four vec4s a
    material (instanced as rows of the InstanceMaterials block)."""

    material_type = Material
    name = "course"

    def textures(self, m: Material) -> list:
        found = [m.texture] if m.texture is not None else []
        if m.shader is not None:
            found += [v for v in m.shader.uniforms.values() if not isinstance(v, (int, float, tuple))]
        return found

    def color_variant(self, m: Material, mesh, output: OutputFeatures, options,
                      environment: bool = False) -> MeshVariant:
        texture = "none"
        if m.texture is not None and mesh.has_texcoords:
            texture = "mirrored" if m.texture.wrap == "mirrored-repeat" else "sampled"
        round_ = round_points(m, mesh)
        patches = getattr(mesh, "patches", False)
        if m.unlit:  # the colour as given, interpolated (or held, with flat shading forced)
            shading = "flat" if options.shading == "flat" else "gouraud"
            unlit_output = OutputFeatures(srgb=output.srgb, hdr=output.hdr, lights=LIGHT_BUCKETS[0])
            return MeshVariant(shading, "blinn-phong", texture, mesh.has_colors, unlit=True,
                               round_points=round_, output=unlit_output)
        surface = getattr(mesh, "has_triangles", True) or patches
        edges = surface and (m.edges is not None or output.edges)
        face_normals = surface and m.face_normals
        program = m.shader
        shading = options.shading or m.shading
        if program is not None or face_normals:
            shading = "phong"  # a user's program, and face normals, get the Phong interface
        user, user_defines = program.key() if program is not None else ((), ())
        return MeshVariant(shading, options.illumination or m.illumination, texture, mesh.has_colors,
                           round_points=round_, patches=patches, edges=edges, face_normals=face_normals,
                           user=user, user_defines=user_defines,
                           texcoords=program is not None and mesh.has_texcoords, output=output)

    def packed(self, m: Material, variant) -> PackedMaterial:
        row = np.array([[*m.ambient, m.shininess], [*m.diffuse, m.roughness], [*m.specular, m.uv_scale[0]],
                        [*m.emission, m.uv_scale[1]]], dtype=_F4).tobytes()
        samplers = (("material_texture", m.texture),) if getattr(variant, "texture", "none") != "none" else ()
        return PackedMaterial("material_data", row, row, samplers)

    def untraced(self, m: Material, mesh) -> list[str]:
        out = _common_untraced(m, mesh)
        if isinstance(m.texture, RenderTexture):
            out.append("material texture (a render texture: the ray tracer does not draw it first)")
        if m.shader is not None:
            out.append("material shader (a user's GLSL program)")
        if m.edges is not None:
            out.append("material edges")
        if m.face_normals:
            out.append("material face_normals")
        if m.shading != "phong":
            out.append(f"material shading {m.shading!r} (the ray tracer shades per pixel)")
        return out


class PbrKind(MaterialKind):
    """glTF's :class:`~renderer.scene.pbr_material.PbrMaterial`:
    ``shaders/pbr.*``, nine vec4s and up to five maps (units 0-4, in the order of
    ``PbrMaterial.TEXTURES``), never instanced; alpha ``mask`` and ``blend``."""

    material_type = PbrMaterial
    name = "pbr"

    def textures(self, m: PbrMaterial) -> list:
        return [t.texture for _, t in m.textures()]

    def blends(self, m: PbrMaterial) -> bool:
        return m.alpha_mode == "blend"

    def coverage(self, m: PbrMaterial, mesh) -> Coverage:
        if m.alpha_mode == "opaque":
            return OPAQUE
        texture = m.base_color_texture
        if texture is not None and not (mesh.has_texcoords if texture.texcoord == 0
                                        else getattr(mesh, "has_texcoords1", False)):
            texture = None  # as the colour pass: a map without its coordinates is left out
        return Coverage(m.alpha_mode, m.base_color[3], m.alpha_cutoff, texture, mesh.has_colors)

    def color_variant(self, m: PbrMaterial, mesh, output: OutputFeatures, options,
                      environment: bool = False) -> PbrVariant:
        return PbrVariant.of(m, mesh, output, environment)

    def packed(self, m: PbrMaterial, variant) -> PackedMaterial:
        data = np.zeros((9, 4), _F4)
        data[0] = m.base_color
        data[1] = (*m.emissive, m.metallic)
        data[2] = (*m.ambient, m.roughness)
        data[3, :3] = (m.normal_scale, m.occlusion_strength, m.alpha_cutoff)
        flat_sets, flat_mirror = data[4:6].reshape(-1), data[6:9].reshape(-1)
        samplers = []
        for k, slot in enumerate(m.TEXTURES):
            t = getattr(m, slot)
            if t is not None:
                flat_sets[k] = t.texcoord
                flat_mirror[2 * k:2 * k + 2] = (t.texture.wrap_s == "mirrored-repeat",
                                                t.texture.wrap_t == "mirrored-repeat")
        maps = getattr(variant, "maps", frozenset())
        for slot in m.TEXTURES:  # units 0-4 in this order, as pbr.frag's samplers are set
            samplers.append((slot.replace("_texture", "_map"), getattr(m, slot).texture if slot in maps else None))
        return PackedMaterial("pbr_data", data.tobytes(), None, tuple(samplers))

    def untraced(self, m: PbrMaterial, mesh) -> list[str]:
        out = _common_untraced(m, mesh)
        for slot, t in m.textures():
            if isinstance(t.texture, RenderTexture):
                out.append(f"PbrMaterial {slot} (a render texture: the ray tracer does not draw it first)")
        return out


#: Material class -> its kind.
KINDS: dict[type, MaterialKind] = {Material: CourseKind(), PbrMaterial: PbrKind()}


def kind_of(material) -> MaterialKind:
    """The kind of a material, by its class (or the nearest registered base class)."""
    kind = KINDS.get(type(material))
    if kind is None:
        for cls, k in KINDS.items():
            if isinstance(material, cls):
                return KINDS.setdefault(type(material), k)
        raise ArgumentTypeError(f"no material kind draws a {type(material).__name__}; "
                                f"materials are {', '.join(c.__name__ for c in KINDS)}")
    return kind
