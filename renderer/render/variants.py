"""Shader variant keys: which program draws an object, as typed, frozen data.

A variant key names its program's stages (shader files) and turns its fields into
the ``#define`` block the shaders are compiled with (:meth:`defines`); the GL layer's
program library caches one program per key. ``companions()`` are compiled with it;
``instancing()`` is the key of the same program drawing many objects that share a
mesh in one instanced call (matrices and material per instance). Features are compiled in rather than
branched on at run time, so a program does only the work its materials need.
Symbolic values (``SHADING_PHONG``) are the names the shaders define
(``shaders/include/material.glsl``), so no Python ordering has to match them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from ..math.checks import choice
from ..scene.light import MAX_LIGHTS
from ..scene.material import ILLUMINATIONS, SHADINGS
from ..scene.mesh import MAX_INSTANCES
from ..scene.pbr_material import ALPHA_MODES, PbrMaterial

TEXTURE_MODES = ("none", "sampled", "mirrored")
COVERAGES = ("opaque", "mask", "blend")  # shaders/include/coverage.glsl  # mirrored: mirrored repeat, folded in the shader
# Light capacities a program is compiled for: a loop over an array the size of the
# scene's lights costs llvmpipe less than one over MAX_LIGHTS (about 10 % of a frame
# with 2 lights), and all of them are compiled together.
LIGHT_BUCKETS = (2, 8, MAX_LIGHTS)


def light_bucket(count: int) -> int:
    """The smallest light capacity that holds ``count`` lights."""
    return next(b for b in LIGHT_BUCKETS if b >= count)


#: The stages that draw a patch mesh (bicubic Bezier patches tessellated on the GPU).
PATCH_STAGES = {"vertex": "bezier.vert", "tess_control": "bezier.tesc", "tess_evaluation": "bezier.tese"}
#: Our geometry stage between the vertex (or tessellation) stages and mesh.frag:
#: edges drawn over the surface, and face normals.
SURFACE_GEOMETRY = "surface.geom"


def _vertex_stages(patches: bool) -> dict:
    return dict(PATCH_STAGES) if patches else {"vertex": "mesh.vert"}


def _symbol(prefix: str, word: str) -> str:
    return f"{prefix}_{word.upper().replace('-', '_')}"


@dataclass(frozen=True)
class OutputFeatures:
    """What every colour variant of a frame shares, whatever its material kind:
    sRGB or HDR output, shadow maps, the light array's capacity (one of
    LIGHT_BUCKETS), spot-light code, and the edges the ``edges`` option draws over
    every surface. One :meth:`defines` for all of them, so no variant can forget an
    option."""

    srgb: bool = False
    hdr: bool = False  # unclamped and unencoded: passes over the image follow
    shadows: bool = False  # shadow maps (shaders/include/shadows.glsl)
    lights: int = MAX_LIGHTS
    spot: bool = False
    edges: bool = False  # the edges render option (a material's own edges are its surface's)

    def __post_init__(self):
        choice(self.lights, "lights", LIGHT_BUCKETS)

    def defines(self) -> dict:
        return {
            "MAX_LIGHTS": self.lights,
            "HAS_SPOT": int(self.spot),
            "OUTPUT_SRGB": int(self.srgb),
            **({"OUTPUT_HDR": 1} if self.hdr else {}),
            **({"HAS_SHADOWS": 1} if self.shadows else {}),
        }

    def light_variants(self) -> tuple["OutputFeatures", ...]:
        """The same output for every light capacity, with and without spot-light code."""
        return tuple(replace(self, lights=b, spot=spot) for b in LIGHT_BUCKETS for spot in (False, True)
                     if (b, spot) != (self.lights, self.spot))


@dataclass(frozen=True)
class MeshVariant:
    """The lit colour program of ``shaders/mesh.{vert,frag}``; for patch meshes
    (``patches``) the vertex stage is ``bezier.{vert,tesc,tese}``; with ``edges`` or
    ``face_normals`` our geometry stage ``surface.geom`` sits before the fragment
    stage; ``user`` gives (stage, GlslSource) pairs of a user's own program that replace
    ours, compiled with ``user_defines`` on top and, where ``texcoords``, the
    mesh's texture coordinates handed on (``HAS_TEXCOORDS``). ``output`` is what
    the frame asks of every colour program. Programs with patches, our geometry
    stage or a user's stages draw one object a call (``instanceable`` is False)."""

    shading: str = "phong"
    illumination: str = "blinn-phong"
    texture: str = "none"
    vertex_colors: bool = False
    instanced: bool = False  # matrices and material per instance (one call for many objects)
    unlit: bool = False  # no lighting: vertex or diffuse colour (compiled with flat or Gouraud shading)
    round_points: bool = False  # points are discs (shaders/include/points.glsl)
    patches: bool = False
    edges: bool = False
    face_normals: bool = False
    user: tuple = ()
    user_defines: tuple = ()
    texcoords: bool = False
    output: OutputFeatures = OutputFeatures()

    def __post_init__(self):
        choice(self.shading, "shading", SHADINGS)
        choice(self.illumination, "illumination", ILLUMINATIONS)
        choice(self.texture, "texture", TEXTURE_MODES)
        assert not (self.unlit and self.shading == "phong")

    @property
    def our_geometry(self) -> bool:
        """Whether our geometry stage runs (a user's geometry shader replaces it)."""
        return (self.edges or self.face_normals) and "geometry" not in dict(self.user)

    @property
    def instanceable(self) -> bool:
        """Whether many objects may be drawn by this program in one instanced call:
        not with patches, our geometry stage or a user's program (their stages take
        one object's uniforms)."""
        return not (self.patches or self.edges or self.face_normals or self.user)

    @property
    def stages(self) -> dict:
        stages = _vertex_stages(self.patches)
        if self.edges or self.face_normals:
            stages["geometry"] = SURFACE_GEOMETRY
        stages["fragment"] = "mesh.frag"
        stages.update(dict(self.user))
        return stages

    def defines(self) -> dict:
        defines = {
            **self.output.defines(),
            "SHADING": _symbol("SHADING", self.shading),
            "ILLUMINATION": _symbol("ILLUMINATION", self.illumination),
            "HAS_TEXTURE": _symbol("TEXTURE", self.texture),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "INSTANCED": int(self.instanced),
            "UNLIT": int(self.unlit),
            "ROUND_POINTS": int(self.round_points),
            **({"MAX_INSTANCES": MAX_INSTANCES} if self.instanced else {}),
        }
        if self.our_geometry:
            defines.update(HAS_GEOMETRY=1, HAS_EDGES=int(self.edges), FACE_NORMALS=int(self.face_normals))
        if self.texcoords:
            defines["HAS_TEXCOORDS"] = 1
        if self.user:
            defines["USER_PROGRAM"] = 1
            defines.update(dict(self.user_defines))
        return defines

    def companions(self) -> tuple["MeshVariant", ...]:
        """Variants compiled together with this one, so that a later change of the
        lights (more or fewer, a spot light added or removed) never has to compile a
        program: every light capacity, with and without spot-light code (none for
        an unlit one, which no light changes)."""
        if self.unlit:
            return ()
        return tuple(replace(self, output=o) for o in self.output.light_variants())

    def instancing(self) -> "MeshVariant":
        """The same program drawing many objects in one instanced call."""
        return replace(self, instanced=True)


@dataclass(frozen=True)
class PbrVariant:
    """The glTF metallic-roughness program of ``shaders/pbr.{vert,frag}``: which
    maps, vertex data and alpha mode it compiles in (always per-fragment), and
    the frame's ``output``. With ``edges`` (the edges option) the geometry stage
    ``pbr.geom`` hands on the triangles' corners. Never instanced
    (``instanceable``): each object sets its own material uniforms."""

    maps: frozenset = frozenset()  # slots of PbrMaterial.TEXTURES that are sampled
    tangents: bool = False  # the mesh's tangents; else a frame from screen derivatives
    texcoords1: bool = False
    vertex_colors: bool = False
    alpha_mode: str = "opaque"
    environment: bool = False  # image-based ambient light
    edges: bool = False
    output: OutputFeatures = OutputFeatures()
    patches: bool = False  # bezier.{vert,tesc,tese} hand pbr.frag the surface (Phong shading's outputs)

    instanceable: ClassVar[bool] = False

    def __post_init__(self):
        for slot in self.maps:
            choice(slot, "maps", PbrMaterial.TEXTURES)
        choice(self.alpha_mode, "alpha_mode", ALPHA_MODES)

    @property
    def stages(self) -> dict:
        stages = dict(PATCH_STAGES) if self.patches else {"vertex": "pbr.vert"}
        if self.edges:
            stages["geometry"] = "pbr.geom"
        stages["fragment"] = "pbr.frag"
        return stages

    @classmethod
    def of(cls, material, mesh, output: OutputFeatures, environment: bool = False) -> "PbrVariant":
        """The variant that draws ``material`` on ``mesh`` (which tells
        ``has_texcoords``, ``has_texcoords1``, ``has_tangents``, ``has_colors``):
        a map whose texture-coordinate set the mesh lacks is left out."""
        sets = (mesh.has_texcoords, getattr(mesh, "has_texcoords1", False))
        maps = frozenset(slot for slot, t in material.textures() if sets[t.texcoord])
        patches = getattr(mesh, "patches", False)
        edges = output.edges and (getattr(mesh, "has_triangles", True) or patches)
        return cls(maps, "normal_texture" in maps and getattr(mesh, "has_tangents", False),
                   any(getattr(material, s).texcoord == 1 for s in maps), mesh.has_colors,
                   material.alpha_mode, environment, edges, output, patches)

    def defines(self) -> dict:
        flags = {f"HAS_{slot.upper().replace('_TEXTURE', '_MAP')}": int(slot in self.maps)
                 for slot in PbrMaterial.TEXTURES}
        return {
            **self.output.defines(),
            **flags,
            "HAS_TANGENTS": int(self.tangents),
            "HAS_TEXCOORD1": int(self.texcoords1),
            "HAS_VERTEX_COLOR": int(self.vertex_colors),
            "ALPHA_MODE": _symbol("ALPHA", self.alpha_mode),
            "HAS_ENVIRONMENT": int(self.environment),
            **({"HAS_EDGES": 1} if self.edges else {}),
            **({"SHADING": "SHADING_PHONG", "HAS_TEXCOORDS": 1, "PBR_PATCHES": 1} if self.patches else {}),
        }

    def companions(self) -> tuple["PbrVariant", ...]:
        """Every light capacity, with and without spot-light code (as MeshVariant's)."""
        return tuple(replace(self, output=o) for o in self.output.light_variants())

    def instancing(self) -> "PbrVariant":
        return self  # never batched: see instanceable


@dataclass(frozen=True)
class BackgroundVariant:
    """The environment drawn behind the scene (``shaders/background.{vert,frag}``)."""

    srgb: bool = False

    stages: ClassVar[dict] = {"vertex": "background.vert", "fragment": "background.frag"}

    def defines(self) -> dict:
        return {"OUTPUT_SRGB": int(self.srgb)}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class _ShapeOnlyVariant:
    """A program whose only features are the point shape, instancing, patches and
    coverage (position-only passes: ``shaders/{SHADERS}.{vert,frag}``; patch meshes
    are tessellated by ``bezier.{vert,tesc,tese}`` first, one a call). ``coverage``
    (``opaque``, ``mask``, ``blend``: ``shaders/include/coverage.glsl``) keeps the
    fragments an alpha-tested or blended material shows in the colour pass, by the
    base colour's alpha, the vertex colours' (``vertex_alpha``) and the base colour
    map's (``coverage_map``, at set 1 where ``coverage_texcoord1``); such programs
    draw one object a call."""

    round_points: bool = False
    instanced: bool = False
    patches: bool = False
    coverage: str = "opaque"
    coverage_map: bool = False
    coverage_texcoord1: bool = False
    vertex_alpha: bool = False
    user: tuple = ()  # a user program's vertex-processing stages (stage, GlslSource): they place the surface
    user_defines: tuple = ()

    SHADERS: ClassVar[str]

    def __post_init__(self):
        choice(self.coverage, "coverage", COVERAGES)

    @property
    def stages(self) -> dict:
        fragment = f"{self.SHADERS}.frag"
        stages = dict(PATCH_STAGES) if self.patches else {"vertex": f"{self.SHADERS}.vert"}
        stages.update(dict(self.user))
        stages["fragment"] = fragment
        return stages

    @property
    def instanceable(self) -> bool:
        return not (self.patches or self.coverage != "opaque" or self.user)

    @property
    def needs_normals(self) -> bool:
        """Whether the program reads normal matrices though its pass does not (a
        user's vertex stage may move vertices along their normals)."""
        return bool(self.user)

    def defines(self) -> dict:
        defines = {"ROUND_POINTS": int(self.round_points), "INSTANCED": int(self.instanced)}
        if self.user:  # the user's stages hand on surface_out.glsl's Phong outputs
            defines.update(SURFACE_INPUT=1, MAX_LIGHTS=LIGHT_BUCKETS[0], SHADING="SHADING_PHONG", USER_PROGRAM=1)
            defines.update(dict(self.user_defines))
        if self.coverage != "opaque":
            defines.update(COVERAGE=_symbol("COVERAGE", self.coverage), HAS_COVERAGE_MAP=int(self.coverage_map),
                           COVERAGE_TEXCOORD1=int(self.coverage_texcoord1), HAS_VERTEX_ALPHA=int(self.vertex_alpha))
        return defines

    def companions(self) -> tuple:
        return ()

    def instancing(self):
        return replace(self, instanced=True)


@dataclass(frozen=True)
class DepthVariant(_ShapeOnlyVariant):
    """Exact eye-space depth (``shaders/depth.{vert,frag}``)."""

    SHADERS: ClassVar[str] = "depth"

    def defines(self) -> dict:
        return {**super().defines(), **({"DEPTH_ONLY": 1} if self.patches and not self.user else {})}


@dataclass(frozen=True)
class GeometryVariant(_ShapeOnlyVariant):
    """The exact per-pixel outputs (``shaders/gbuffer.{vert,frag}``): unit normal,
    depth, distance along the ray and instance id, into three targets at once;
    instanced, the id comes per instance with the matrices."""

    SHADERS: ClassVar[str] = "gbuffer"

    def defines(self) -> dict:
        if self.patches and not self.user:  # bezier.tese with Phong shading's outputs and the object's id
            return {**super().defines(), "MAX_LIGHTS": LIGHT_BUCKETS[0], "SHADING": "SHADING_PHONG", "OBJECT_ID": 1}
        return super().defines()


@dataclass(frozen=True)
class _OneObjectVariant:
    """A program after our vertex or tessellation stages with Phong shading's
    outputs, one object a call."""

    patches: bool = False
    instanceable = False

    def defines(self) -> dict:
        return {"MAX_LIGHTS": LIGHT_BUCKETS[0], "SHADING": "SHADING_PHONG"}

    def companions(self) -> tuple:
        return ()


@dataclass(frozen=True)
class NormalsVariant(_OneObjectVariant):
    """Normals drawn as short lines (``shaders/normals.{geom,frag}``): one per
    vertex, or one per face from its centroid (``per_face``)."""

    per_face: bool = False

    @property
    def stages(self) -> dict:
        return {**_vertex_stages(self.patches), "geometry": "normals.geom", "fragment": "normals.frag"}

    def defines(self) -> dict:
        return {**super().defines(), "NORMALS_PER_FACE": int(self.per_face)}


@dataclass(frozen=True)
class SurfaceDataVariant(_OneObjectVariant):
    """Eye-space unit normal and depth per pixel, for passes over the image
    (``shaders/post_surface.frag``: RGB the normal, A the depth ``-z_eye``)."""

    @property
    def stages(self) -> dict:
        return {**_vertex_stages(self.patches), "fragment": "post_surface.frag"}
