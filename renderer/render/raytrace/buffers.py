"""The ray tracer's GPU buffers, made from a frame in numpy (no GL here): the
primitives (triangles and ellipsoids) in world space, in the leaf order of a BVH
(:mod:`renderer.scene.bvh`), their vertex normals and colours, the BVH's nodes and
the materials. The layouts are those of ``shaders/include/intersect.glsl`` and
``shaders/raytrace.comp``.

What the ray tracer takes from each drawable: a mesh with an analytic shape
(:attr:`Mesh.analytic`, e.g. HW3's ``sphere``) is that shape under the node's
world matrix (an ellipsoid), unless the mesh has vertex colours, which only its
triangles carry; any other mesh of a triangle mode is its triangles,
transformed by the world matrix, with its vertex normals (transformed by the
inverse transpose) and colours interpolated across each one; a patch mesh is the
triangles the GPU tessellates it into (:func:`surface`, at :func:`patch_level`:
its fixed level, or the finest for ``"auto"``); points and lines are not traced.

Materials (:func:`material_block`): a course :class:`~renderer.scene.material.Material`
gives its ambient, diffuse, specular, emission, shininess, roughness and
illumination model, as the rasterizer uses them, vertex colours replacing the
diffuse colour (an ``unlit`` one only its vertex or diffuse colour); a glTF :class:`~renderer.scene.pbr_material.PbrMaterial` its base
colour (vertex colours multiply it, as in ``pbr.frag``), metallic, roughness,
ambient and emissive, lit by the same ``pbr_brdf`` the rasterizer evaluates, and
its alpha mode, cutoff and alpha (each primitive carries its material's alpha mode,
which the traversal tests: glTF's MASK and BLEND, see ``intersect.glsl``).
A course material's texture is sampled at the hit's interpolated texture
coordinates times its ``uv_scale``, at level 0 with the texture's magnification
filter (nearest or bilinear) and wrap mode: where the rasterizer minifies it
(mipmaps) the two differ. A glTF material's maps (base colour, metallic-roughness,
normal, occlusion, emissive) are sampled the same way, each at its own
texture-coordinate set (0 or 1; a map whose set the mesh lacks is left out, as the
rasterizer leaves it out), the sRGB ones decoded by their GL format as the
rasterizer's are (the same texture cache uploads them); a normal map's frame is the
triangle's own (the gradients of u and v over it: the rasterizer's cotangent frame
where the mesh has no tangents; the mesh's tangents are not carried).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...scene.analytic import Sphere
from ...scene.bvh import Bvh, build_bvh
from ...scene.material import ILLUMINATIONS
from ...scene.pbr_material import ALPHA_MODES
from ...scene.mesh import MAX_TESSELLATION, TRIANGLE_MODES
from ...scene.teapot import tessellate_as_gpu
from ..material_kinds import kind_of

TRIANGLE, ELLIPSOID = 0, 1
#: A material's kind in its row 4 (raytrace.comp's MATERIAL_*): the course's lit
#: material, the course's unlit one, glTF's metallic-roughness material.
MATERIAL_COURSE, MATERIAL_UNLIT, MATERIAL_PBR = 0, 1, 2
#: vec4 rows per material in the Materials buffer (intersect.glsl).
MATERIAL_ROWS = 11
#: Bits of a triangle's meta.z: it has vertex colours, texture coordinates (set 0), set 1.
HAS_COLORS, HAS_TEXCOORDS, HAS_TEXCOORDS1 = 1, 2, 4
#: A glTF material's maps the traced shaders sample, in the order of their rows
#: (6 + k) of the material record (trace.glsl's PBR_MAP_*).
PBR_MAPS = ("base_color_texture", "metallic_roughness_texture", "normal_texture", "occlusion_texture",
            "emissive_texture")
#: The offset of shadow and mirror rays along their direction (the course's 0.001).
RAY_OFFSET = 1e-3
#: HW3's default recursion depth, where a scene gives none.
DEFAULT_MAXDEPTH = 5


@dataclass
class RayTraceBuffers:
    """The scene part of a ray trace (see the module docstring): float32 arrays
    whose bytes are the GPU buffers, plus what was built."""

    primitives: np.ndarray  # (N, 4, 4) float32 (row 3 holds int32 bits)
    normals: np.ndarray     # (N, 3, 4) float32
    colors: np.ndarray      # (N, 3, 4) float32 vertex colours (flagged in row 3's z), or (1, 3, 4) if none
    texcoords: np.ndarray   # (N, 3, 4) float32: set 0 (uv0, uv1), (uv2, set 1's uv0), (set 1's uv1, uv2)
                            # (flagged in row 3's z), or (1, 3, 4)
    nodes: np.ndarray       # (M, 2, 4) float32 (w holds int32 bits)
    materials: np.ndarray   # (K, MATERIAL_ROWS, 4) float32
    triangle_count: int
    ellipsoid_count: int
    bvh: Bvh
    bvh_seconds: float
    textures: tuple = ()    # the Textures of material_block's slots, in order
    sources: np.ndarray | None = None  # (N,) int64: the index in `drawables` each primitive came from (-1: none)


def _int_bits(values) -> np.ndarray:
    return np.asarray(values, dtype=np.int32).view(np.float32)


def scene_buffers(drawables, leaf_size: int = 4, illumination: str | None = None) -> RayTraceBuffers:
    """The buffers of a frame's drawables (:class:`~renderer.scene.graph.Drawable`);
    ``illumination`` replaces every material's model."""
    tri_v, tri_n, tri_m, tri_c, tri_t, tri_s = [], [], [], [], [], []
    ell_rows, ell_lo, ell_hi, ell_m, ell_s = [], [], [], [], []
    materials, material_index = [], {}
    for index, d in enumerate(drawables):
        mesh, world = d.mesh, np.asarray(d.world, dtype=np.float64)
        # vertex colours, and the texture coordinates a texture is sampled at, are the triangles'
        sampled = bool(traced_textures(d.material)) and (mesh.texcoords is not None
                                                         or getattr(mesh, "texcoords1", None) is not None)
        analytic = isinstance(mesh.analytic, Sphere) and mesh.colors is None and not sampled
        if analytic or mesh.mode in TRIANGLE_MODES or mesh.mode == "patches":
            key = id(d.material)
            if key not in material_index:
                material_index[key] = len(materials)
                materials.append(d.material)
            m = material_index[key]
        else:
            continue
        if analytic:
            s = mesh.analytic
            placed = world.copy()
            placed[:3, 3] = world[:3, :3] @ np.asarray(s.center) + world[:3, 3]
            placed[:3, :3] = world[:3, :3] * s.radius
            try:
                to_unit = np.linalg.inv(placed)
            except np.linalg.LinAlgError:
                continue  # flattened to nothing
            half = np.linalg.norm(placed[:3, :3], axis=1)
            rows = to_unit[:3].copy()
            rows[:, 3] = placed[:3, 3]  # the centre: intersect.glsl works centre-relative
            ell_rows.append(rows)
            ell_lo.append(placed[:3, 3] - half)
            ell_hi.append(placed[:3, 3] + half)
            ell_m.append(m)
            ell_s.append(index)
            continue
        positions, normals, colors, texcoords, tris = surface(mesh)
        texcoords1 = getattr(mesh, "texcoords1", None) if mesh.mode != "patches" else None
        if len(tris) == 0:
            continue
        p = positions.astype(np.float64) @ world[:3, :3].T + world[:3, 3]
        upper = world[:3, :3]
        try:
            normal_matrix = np.linalg.inv(upper).T
        except np.linalg.LinAlgError:
            normal_matrix = np.linalg.pinv(upper).T
        n = normals.astype(np.float64) @ normal_matrix.T
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
        tri_v.append(p[tris])
        tri_n.append(n[tris])
        tri_m.append(np.full(len(tris), m))
        tri_s.append(np.full(len(tris), index))
        tri_c.append(None if colors is None else colors[tris])
        tri_t.append(((texcoords[tris] if texcoords is not None else None),
                      (texcoords1[tris] if texcoords1 is not None else None)) if sampled else None)
    if not tri_v and not ell_rows:  # nothing to hit: one degenerate triangle, which no ray hits
        tri_v, tri_n, tri_m, tri_c, tri_t = ([np.zeros((1, 3, 3))], [np.zeros((1, 3, 3))], [np.zeros(1, np.int64)],
                                             [None], [None])
        tri_s = [np.full(1, -1)]
    nt = sum(len(t) for t in tri_v)
    ne = len(ell_rows)
    prim = np.zeros((nt + ne, 4, 4), np.float32)
    normals = np.zeros((nt + ne, 3, 4), np.float32)
    lo = np.empty((nt + ne, 3))
    hi = np.empty((nt + ne, 3))
    colors = texcoords = None
    if nt:
        v = np.concatenate(tri_v)  # (T, 3, 3)
        prim[:nt, 0, :3] = v[:, 0]
        prim[:nt, 1, :3] = v[:, 1] - v[:, 0]
        prim[:nt, 2, :3] = v[:, 2] - v[:, 0]
        prim[:nt, 3, :2] = _int_bits(np.stack([np.full(nt, TRIANGLE), np.concatenate(tri_m)], axis=1))
        normals[:nt, :, :3] = np.concatenate(tri_n)
        flags = np.zeros(nt + ne, np.int32)
        if any(c is not None for c in tri_c):
            colors = np.zeros((nt + ne, 3, 4), np.float32)
        if any(c is not None for c in tri_t):
            texcoords = np.zeros((nt + ne, 3, 4), np.float32)
        at = 0
        for v_k, c_k, t_k in zip(tri_v, tri_c, tri_t):
            if c_k is not None:
                colors[at:at + len(v_k)] = c_k
                flags[at:at + len(v_k)] |= HAS_COLORS
            if t_k is not None and t_k[0] is not None:
                texcoords[at:at + len(v_k), 0] = t_k[0][:, :2].reshape(-1, 4)
                texcoords[at:at + len(v_k), 1, :2] = t_k[0][:, 2]
                flags[at:at + len(v_k)] |= HAS_TEXCOORDS
            if t_k is not None and t_k[1] is not None:
                texcoords[at:at + len(v_k), 1, 2:] = t_k[1][:, 0]
                texcoords[at:at + len(v_k), 2] = t_k[1][:, 1:].reshape(-1, 4)
                flags[at:at + len(v_k)] |= HAS_TEXCOORDS1
            at += len(v_k)
        prim[:, 3, 2] = _int_bits(flags)
        lo[:nt] = v.min(axis=1)
        hi[:nt] = v.max(axis=1)
    if ne:
        prim[nt:, :3] = np.array(ell_rows)
        prim[nt:, 3, :2] = _int_bits(np.stack([np.full(ne, ELLIPSOID), np.array(ell_m)], axis=1))
        lo[nt:] = ell_lo
        hi[nt:] = ell_hi
    block, textures = material_block(materials, illumination)
    # meta.w: the alpha mode of the primitive's material, which the traversal tests without reading it
    prim[:, 3, 3] = _int_bits(block[prim[:, 3, 1].view(np.int32), 4, 1].astype(np.int32))
    start = time.perf_counter()
    bvh = build_bvh(lo, hi, leaf_size)
    seconds = time.perf_counter() - start
    sources = np.concatenate([*tri_s, np.asarray(ell_s, np.int64)]).astype(np.int64)[bvh.order]
    prim = prim[bvh.order]
    normals = normals[bvh.order]
    colors = colors[bvh.order] if colors is not None else np.zeros((1, 3, 4), np.float32)
    texcoords = texcoords[bvh.order] if texcoords is not None else np.zeros((1, 3, 4), np.float32)
    nodes = np.zeros((bvh.node_count, 2, 4), np.float32)
    nodes[:, 0, :3] = bvh.lo
    nodes[:, 1, :3] = bvh.hi
    nodes[:, 0, 3] = _int_bits(np.where(bvh.count > 0, bvh.first, bvh.left))
    nodes[:, 1, 3] = _int_bits(bvh.count)
    return RayTraceBuffers(prim, normals, colors, texcoords, nodes, block, nt, ne, bvh, seconds, tuple(textures),
                           sources)


def sampled_by(material) -> bool:
    """Whether the ray tracer samples a texture of this material (a course one's)."""
    return kind_of(material).name == "course" and material.texture is not None


def traced_textures(material) -> list:
    """The textures the traced shaders sample for a material: a course one's texture,
    a glTF one's maps (:data:`PBR_MAPS`)."""
    if kind_of(material).name == "pbr":
        return [getattr(material, slot).texture for slot in PBR_MAPS if getattr(material, slot) is not None]
    return [material.texture] if material.texture is not None else []


def patch_level(mesh) -> int:
    """The level the ray tracer tessellates a patch mesh at: its own where fixed
    (the rasterizer's too, so both draw the same triangles); for ``"auto"``
    :data:`~renderer.scene.mesh.MAX_TESSELLATION`, the finest level the rasterizer
    ever gives an edge (its ``auto`` level follows each edge's length on screen,
    which mirror and shadow rays do not see from the camera)."""
    return MAX_TESSELLATION if mesh.tessellation == "auto" else int(mesh.tessellation)


def surface(mesh):
    """A triangle or patch mesh as ``(positions, normals, colors, texcoords,
    triangles)`` in its own space: a triangle mode's arrays and triangles; a patch
    mesh tessellated as the GPU does (:func:`~renderer.scene.teapot.tessellate_as_gpu`
    at :func:`patch_level`), with texture coordinates (u, v) and without vertex
    colours (``bezier.tese`` hands on the material's diffuse colour)."""
    if mesh.mode == "patches":
        order = mesh.indices.astype(np.int64) if mesh.indices is not None else np.arange(len(mesh.positions))
        control = mesh.positions.astype(np.float64)[order].reshape(-1, 4, 4, 3)
        positions, normals, uv, tris = tessellate_as_gpu(control, patch_level(mesh))
        return positions, normals, None, uv, tris
    return mesh.positions, mesh.normals, mesh.colors, mesh.texcoords, mesh.triangles()


def material_block(materials, illumination: str | None = None) -> tuple[np.ndarray, list]:
    """(K, MATERIAL_ROWS, 4) float32, one record per material (intersect.glsl),
    and the textures they sample, each once, in slot order:

    0. ambient, shininess
    1. diffuse (a PbrMaterial: its base colour), roughness
    2. specular, illumination model (its index in ILLUMINATIONS, the shaders'
       ILLUMINATION_*; ``illumination`` replaces every course material's)
    3. emission (a PbrMaterial: emissive), metallic
    4. kind (MATERIAL_*), alpha mode (its index in ALPHA_MODES), alpha cutoff,
       base colour alpha
    5. a course material's texture: uv_scale, its slot (-1: none), 1 where it
       repeats mirrored (folded in the shader on a clamp-to-edge texture, as
       ``texturing.glsl`` does); a PbrMaterial: normal_scale, occlusion_strength
    6-10. a PbrMaterial's maps in :data:`PBR_MAPS` order: the slot (-1: none), the
       texture-coordinate set, 1 where it repeats mirrored along s, along t
    """
    out = np.zeros((max(len(materials), 1), MATERIAL_ROWS, 4), np.float32)
    out[:, 4, 3] = 1.0
    out[:, 5, 2] = -1.0
    out[:, 6:, 0] = -1.0
    textures, slots = [], {}

    def slot_of(texture) -> int:
        if id(texture) not in slots:
            slots[id(texture)] = len(textures)
            textures.append(texture)
        return slots[id(texture)]

    for k, m in enumerate(materials):
        if kind_of(m).name == "pbr":
            out[k, 0] = [*m.ambient, 0.0]
            out[k, 1] = [*m.base_color[:3], m.roughness]
            out[k, 3] = [*m.emissive, m.metallic]
            out[k, 4] = [MATERIAL_PBR, ALPHA_MODES.index(m.alpha_mode), m.alpha_cutoff, m.base_color[3]]
            out[k, 5] = [m.normal_scale, m.occlusion_strength, -1.0, 0.0]
            for j, slot in enumerate(PBR_MAPS):
                t = getattr(m, slot)
                if t is not None:
                    out[k, 6 + j] = [slot_of(t.texture), t.texcoord, t.texture.wrap_s == "mirrored-repeat",
                                     t.texture.wrap_t == "mirrored-repeat"]
            continue
        model = ILLUMINATIONS.index(illumination or m.illumination)
        out[k, :4] = [[*m.ambient, m.shininess], [*m.diffuse, m.roughness], [*m.specular, model], [*m.emission, 0.0]]
        out[k, 4, 0] = MATERIAL_UNLIT if m.unlit else MATERIAL_COURSE
        if m.texture is not None:
            out[k, 5] = [*m.uv_scale, slot_of(m.texture), m.texture.wrap == "mirrored-repeat"]
    return out, textures


@dataclass(frozen=True)
class RayCamera:
    """How the compute shader makes its primary rays (see ``raytrace.comp``)."""

    eye_to_world: np.ndarray  # 4x4
    lens: tuple
    orthographic: bool


def ray_camera(view: np.ndarray, projection: np.ndarray) -> RayCamera:
    """Primary rays of a frame's camera: through each pixel centre, from the eye
    (perspective) or the eye plane (orthographic), exactly the rays the
    rasterizer's projection samples. For HW3's camera this is the course's
    ``normalize(alpha u + beta v - w)``."""
    p = np.asarray(projection, dtype=np.float64)
    eye_to_world = np.linalg.inv(np.asarray(view, dtype=np.float64))
    if p[3, 3] == 0.0:  # perspective (any frustum)
        return RayCamera(eye_to_world, (1.0 / p[0, 0], 1.0 / p[1, 1], p[0, 2], p[1, 2]), False)
    return RayCamera(eye_to_world, (1.0 / p[0, 0], 1.0 / p[1, 1], p[0, 3], p[1, 3]), True)
