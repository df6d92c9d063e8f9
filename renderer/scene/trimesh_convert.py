"""trimesh objects as the renderer's plain data: the part of
:meth:`renderer.Node.from_trimesh` and :meth:`renderer.Scene.from_trimesh` that
reads trimesh (the graph module builds the nodes from what this returns).

Materials: an OBJ's MTL material (trimesh's ``SimpleMaterial``) becomes a course
:class:`~renderer.Material` with ``diffuse`` Kd, ``specular`` Ks, ``shininess`` Ns
(the file's own numbers, not trimesh's 8-bit copies) and ``map_Kd`` as its texture;
a glTF material (trimesh's ``PBRMaterial``) becomes a
:class:`~renderer.PbrMaterial` with what trimesh keeps of it (factors, the five
textures, alpha mode and cutoff, doubleSided). Vertex colours (PLY) stay on the
mesh; face colours become the colours of each face's corners. A part with
neither (STL, an OBJ without MTL) has no material of its own. A point cloud
(``trimesh.PointCloud``, as trimesh reads a PLY without faces) becomes a points
Mesh with its colours and an unlit material, as :meth:`renderer.Scene.add_points`
makes. trimesh's log messages are silenced while it is read.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import MeshError
from .material import Material
from .mesh import Mesh, bad_vertex_message, first_bad_vertex, quiet_trimesh
from .pbr_material import PbrMaterial
from .texture import Texture


class Item(NamedTuple):
    """One node of a converted trimesh scene: its name, local matrix, mesh and
    material (both None for a node with no geometry; material None for a part
    without one) and children."""

    name: str | None
    matrix: np.ndarray
    mesh: Mesh | None
    material: Material | PbrMaterial | None
    children: list


def convert(obj) -> Item:
    """A ``trimesh.Trimesh``, ``trimesh.PointCloud`` or ``trimesh.Scene`` as a tree
    of :class:`Item`."""
    with quiet_trimesh():
        return _convert(obj)


def _convert(obj) -> Item:
    import trimesh

    if isinstance(obj, (trimesh.Trimesh, trimesh.PointCloud)):
        mesh, material = _part(obj, obj.metadata.get("name"), {})
        return Item(mesh.name, np.eye(4), mesh, material, [])
    if hasattr(obj, "entities"):  # a Path2D/Path3D of lines
        raise MeshError(f"the file has no triangles or points (trimesh reads it as a {type(obj).__name__})")
    if not isinstance(obj, trimesh.Scene):
        raise MeshError(f"expected a trimesh.Trimesh or trimesh.Scene, got {type(obj).__name__}")
    edges = obj.graph.transforms.edge_data  # (parent, child) -> {"matrix": ..., "geometry": ...}
    children: dict = {}
    for parent, child in edges:
        children.setdefault(parent, []).append(child)
    textures: dict = {}
    parts: dict = {}

    def item(parent, node) -> Item:
        data = edges.get((parent, node), {})
        geom_name = data.get("geometry")
        geom = obj.geometry.get(geom_name) if geom_name is not None else None
        mesh = material = None
        if (isinstance(geom, trimesh.Trimesh) and len(geom.faces) and len(geom.vertices)) or \
                (isinstance(geom, trimesh.PointCloud) and len(geom.vertices)):
            if geom_name not in parts:
                parts[geom_name] = _part(geom, geom_name, textures)
            mesh, material = parts[geom_name]
        kids = [item(node, c) for c in children.get(node, [])]
        return Item(str(node), np.asarray(data.get("matrix", np.eye(4)), np.float64), mesh, material, kids)

    base = obj.graph.base_frame
    return Item(None, np.eye(4), None, None, [item(base, r) for r in children.get(base, [])])


def _part(geom, name, textures: dict):
    import trimesh

    if isinstance(geom, trimesh.PointCloud):
        return _points(geom, name)
    mesh = Mesh.from_trimesh(geom, name=name)
    material = _material(getattr(geom.visual, "material", None), textures)
    if material is not None and mesh.texcoords is None:
        material = _untextured(material)
    return mesh, material


def _points(cloud, name):
    """A point cloud as a points Mesh (its colours, where it has them) and the unlit
    material of :meth:`renderer.Scene.add_points`."""
    positions = np.asarray(cloud.vertices, np.float64)
    bad = first_bad_vertex(positions)
    if bad is not None:
        raise MeshError(bad_vertex_message(positions, bad))
    colors = None
    raw = getattr(cloud, "colors", None)
    if raw is not None and np.shape(raw)[:1] == (len(positions),) and np.size(raw):
        colors = np.asarray(raw, np.float64)
        colors = colors / 255.0 if np.asarray(raw).dtype.kind in "ui" else colors
    mesh = Mesh(positions, colors=colors, mode="points", name=name or cloud.metadata.get("name") or None)
    return mesh, Material(ambient=(0, 0, 0), diffuse=(1.0, 1.0, 1.0), unlit=True, point_size=1.0)


def _texture(image, srgb: bool, textures: dict) -> Texture | None:
    if image is None:
        return None
    key = (id(image), srgb)
    if key not in textures:
        try:
            array = np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
        except Exception:
            return None
        textures[key] = (Texture(array, srgb=srgb), image)  # keep the image alive: its id is the key
    return textures[key][0]


def _material(m, textures: dict):
    import trimesh

    if isinstance(m, trimesh.visual.material.PBRMaterial):
        def colour(value, default):
            if value is None:
                return default
            a = np.asarray(value, np.float64)
            return (a / 255.0 if a.dtype.kind in "ui" or a.max() > 1.0 else a).tolist()

        base = colour(m.baseColorFactor, [1.0, 1.0, 1.0, 1.0])
        return PbrMaterial(
            base_color=base,
            metallic=1.0 if m.metallicFactor is None else float(m.metallicFactor),
            roughness=1.0 if m.roughnessFactor is None else float(m.roughnessFactor),
            base_color_texture=_texture(m.baseColorTexture, True, textures),
            metallic_roughness_texture=_texture(m.metallicRoughnessTexture, False, textures),
            normal_texture=_texture(m.normalTexture, False, textures),
            occlusion_texture=_texture(m.occlusionTexture, False, textures),
            emissive=colour(m.emissiveFactor, [0.0, 0.0, 0.0])[:3],
            emissive_texture=_texture(m.emissiveTexture, True, textures),
            alpha_mode=(m.alphaMode or "OPAQUE").lower(),
            alpha_cutoff=0.5 if m.alphaCutoff is None else float(m.alphaCutoff),
            double_sided=bool(m.doubleSided),
            name=m.name,
        )
    if isinstance(m, trimesh.visual.material.SimpleMaterial):
        raw = getattr(m, "kwargs", None) or {}
        if not raw and getattr(m, "_name", None) is None:
            return None  # trimesh's stand-in for a file that names no material (an OBJ without MTL)

        def given(key, fallback):
            value = raw.get(key)
            if value is None:
                return fallback
            a = np.asarray(value, np.float64).reshape(-1)
            return a[:3].tolist() if a.size >= 3 else [float(a[0])] * 3

        diffuse = given("kd", (np.asarray(m.diffuse, np.float64)[:3] / 255.0).tolist())
        specular = given("ks", [0.0, 0.0, 0.0])
        shininess = float(np.asarray(raw.get("ns", 0.0), np.float64).reshape(-1)[0]) if "ns" in raw else 0.0
        texture = _texture(m.image, True, textures)
        return Material(ambient=(0.2, 0.2, 0.2), diffuse=np.clip(diffuse, 0, None), specular=np.clip(specular, 0, None),
                        shininess=max(shininess, 0.0), texture=texture, name=getattr(m, "name", None))
    return None


def _untextured(material):
    """A material whose textures cannot be sampled (the mesh has no texture
    coordinates): without them."""
    if isinstance(material, Material):
        material.texture = None
        return material
    for slot in PbrMaterial.TEXTURES:
        setattr(material, slot, None)
    return material
