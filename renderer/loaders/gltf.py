"""glTF 2.0 files (``.gltf`` with its buffers and images, ``.glb``) as a scene
subtree: one :class:`~renderer.Node` per glTF node (its name, its matrix or
translation/rotation/scale, its children), one :class:`~renderer.Mesh` and
:class:`~renderer.PbrMaterial` per primitive.

The document is read here (the JSON and GLB containers, as plain views of the
JSON: pygltflib took 25 s to type a document of 100,000 nodes); the binary data
(accessors, strides, normalized integers, sparse accessors, embedded and external
images) is decoded here with numpy.

Before anything is decoded the document is checked as a whole from what it
declares, each check linear in its size: the node graph is a set of trees (a node
listed twice, by one parent or two, is refused: it would be expanded as a tree of
copies), nested at most ``max_depth`` deep; and the triangles of every instance
(a mesh drawn by many nodes counts once per node, and is read once) and the
vertices of every mesh read, from the accessors' declared counts, are within the
triangle budget. Accessors are read within their buffer views (a stride from the
element's size to 252 bytes, never negative), so no declared count allocates more
than its file holds. trimesh's glTF reader is not used because it drops what a faithful render
needs: samplers (wrap and filter modes), the second texture-coordinate set and
each texture's ``texCoord``, the file's tangents, the normal map's scale, the
occlusion strength and ``KHR_materials_emissive_strength``.

Cameras become camera nodes and ``KHR_lights_punctual`` lights light nodes. Not
read: animations, skins and morph targets (the file's rest pose is drawn),
``KHR_texture_transform`` and other material extensions.
"""

from __future__ import annotations

import base64
import json
import math
import os
import struct
import urllib.parse
from pathlib import Path

import numpy as np

from ..errors import BudgetError, FileAccessError, MeshFileError, RendererError, SceneError
from ..io.files import read_bytes
from ..io.images import read_image
from ..math import transforms
from ..scene.budgets import DEFAULT_BUDGETS, raise_hint
from ..scene.camera import Camera
from ..scene.graph import Node
from ..scene.light import DirectionalLight, PointLight, SpotLight
from ..scene.mesh import Mesh, bad_vertex_message, drawn_triangles, first_bad_vertex, triangles_from
from ..scene.pbr_material import PbrMaterial, TextureInput
from ..scene.tangents import generate_tangents
from ..scene.texture import Texture

__all__ = ["load_gltf"]

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_MODES = {0: "points", 1: "lines", 2: "line_loop", 3: "line_strip", 4: "triangles", 5: "triangle_strip",
          6: "triangle_fan"}
_WRAPS = {10497: "repeat", 33071: "clamp-to-edge", 33648: "mirrored-repeat"}
# glTF minFilter -> the renderer's filter (magFilter NEAREST with no mipmaps -> nearest).
_MIN_FILTERS = {9728: "nearest", 9729: "linear", 9984: "nearest-mipmap", 9985: "trilinear", 9986: "trilinear",
                9987: "trilinear"}


#: The extensions read; a file that requires any other is refused with a message.
SUPPORTED_EXTENSIONS = frozenset(("KHR_lights_punctual", "KHR_materials_emissive_strength"))


class _Error(Exception):
    """A problem with the file, said in words; :func:`load_gltf` adds the path."""


class _BadGeometry(_Error):
    """Geometry that cannot be drawn (a vertex that is not finite): a MeshFileError."""


def load_gltf(path, data: bytes | None = None, read=None, max_depth: int | None = None, reserve=None,
              check_triangles=None, max_triangles: int | None = None) -> Node:
    """The default scene of a glTF file (else its first, else every root node)
    as a Node named after the file, whose children are the scene's root nodes.
    Any problem with the file, its buffers or its images raises
    :class:`~renderer.errors.SceneError` naming the file.

    ``data``: the file's bytes, if already read; ``read(path, what) -> bytes`` reads
    the files it names (default: any regular file); nodes may nest at most
    ``max_depth`` deep (:class:`~renderer.errors.BudgetError`); ``reserve(nbytes)``
    is called with each image's decoded size before it is decoded (and may raise a
    BudgetError); the refusals of ``read`` (:class:`~renderer.errors.FileAccessError`)
    pass through. The triangles of every instance, from the declared sizes, must be
    at most ``max_triangles`` (default: the budget's), and ``check_triangles(n)``
    is told them before anything is decoded (it may raise to refuse them)."""
    path = Path(path)
    try:
        depth = DEFAULT_BUDGETS.max_node_depth if max_depth is None else max_depth
        limit = DEFAULT_BUDGETS.max_triangles if max_triangles is None else max_triangles
        return _Reader(path, data, read, depth, reserve, check_triangles, limit).scene()
    except _BadGeometry as exc:
        raise MeshFileError(str(exc), str(path)) from None
    except _Error as exc:
        raise SceneError(str(exc), str(path)) from None
    except (SceneError, BudgetError, FileAccessError):
        raise
    except RendererError as exc:
        raise SceneError(str(exc), str(path)) from None
    except RecursionError:
        raise SceneError("not a readable glTF 2.0 file: its JSON nests too deeply", str(path)) from None
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, OSError, UnicodeError, struct.error) as exc:
        raise SceneError(f"not a readable glTF 2.0 file ({type(exc).__name__}: {exc})", str(path)) from None


class _View:
    """A JSON object of the document, its members as attributes (a missing one is
    None): what the reader reads the document through. ``extensions`` and
    ``extras`` stay plain dicts."""

    __slots__ = ("_members",)

    def __init__(self, members: dict):
        self._members = members

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        return self._members.get(name)


def _document(value):
    """The parsed JSON with every object (but extensions' and extras') a
    :class:`_View`, converted without recursion (the JSON may nest as deep as the
    parser allowed)."""
    holder = [value]
    stack = [(holder, 0)]
    while stack:
        container, key = stack.pop()
        item = container[key]
        if isinstance(item, dict):
            container[key] = _View(item)
            stack.extend((item, k) for k in item if k not in ("extensions", "extras"))
        elif isinstance(item, list):
            stack.extend((item, i) for i in range(len(item)))
    return holder[0]


class _Reader:
    def __init__(self, path: Path, data: bytes | None, read, max_depth: int, reserve=None, check_triangles=None,
                 max_triangles: int = DEFAULT_BUDGETS.max_triangles):
        self.reserve = reserve
        self.check_triangles = check_triangles
        self.max_triangles = max_triangles
        self.path = path
        self.folder = path.parent
        self.read = read or (lambda file, what: read_bytes(file, what))
        self.max_depth = max_depth
        self._open: set[int] = set()  # the nodes being read: the current node's ancestors
        if data is None:
            data = self.read(path, "file")
        if data[:4] == b"glTF":
            text, self.blob = _glb_chunks(data)
        else:
            text, self.blob = data, None
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError:
            raise _Error("not a glTF file (neither JSON nor the binary GLB container)") from None
        if not text.strip():
            raise _Error("the file is empty")
        try:
            raw = json.loads(text)
        except RecursionError:
            raise _Error("not a glTF file: its JSON nests too deeply") from None
        except ValueError as exc:
            raise _Error(f"not a glTF file (not JSON: {str(exc)[:200]})") from None
        doc = _document(raw) if isinstance(raw, dict) else None
        if doc is None or not isinstance(doc.asset, _View):
            raise _Error("not a glTF file (no JSON chunk or no asset)")
        version = str(getattr(doc.asset, "version", "") or "")
        if not version.startswith("2."):
            raise _Error(f"glTF version {version or '?'} is not supported (only 2.x)")
        unsupported = sorted(set(doc.extensionsRequired or []) - SUPPORTED_EXTENSIONS)
        if unsupported:
            raise _Error(f"the file requires glTF extension{'s' * (len(unsupported) > 1)} {', '.join(unsupported)}, "
                         f"which this renderer does not read (it reads {', '.join(sorted(SUPPORTED_EXTENSIONS))})")
        self.doc = doc
        self._meshes: dict[int, list] = {}  # each mesh read once, whatever nodes draw it
        self._buffers: dict[int, bytes] = {}
        self._images: dict[int, tuple] = {}
        self._textures: dict[tuple, Texture] = {}
        self._materials: dict[int, PbrMaterial] = {}
        self._default_material: PbrMaterial | None = None

    # ---------------------------------------------------------------------------------
    def scene(self) -> Node:
        doc = self.doc
        nodes = doc.nodes or []
        parents = self.parents(nodes)
        if doc.scenes:
            index = doc.scene if doc.scene is not None else 0
            roots = list(_item(doc.scenes, index, "scene").nodes or [])
            for i in roots:
                _item(nodes, i, "node")
                if parents[i] is not None:
                    raise _Error(f"scene {index} lists node {i}, which is a child of node {parents[i]} "
                                 "(a scene lists root nodes)")
            if len(set(roots)) != len(roots):
                raise _Error(f"scene {index} lists a node twice")
        else:
            roots = [i for i in range(len(nodes)) if parents[i] is None]
        self.check_declared(self.instances(nodes, roots))
        root = Node(name=self.path.stem)
        for i in roots:
            root.add(self.node(i, ()))
        return root

    # the document as a whole, before anything is decoded ----------------------------
    @staticmethod
    def parents(nodes) -> list:
        """Each node's parent (None for a root), refusing a node listed as a child
        twice (by one node or two): glTF's nodes form trees, and a child listed twice
        would be read as a tree of copies, exponential in the depth."""
        parents: list = [None] * len(nodes)
        for i, n in enumerate(nodes):
            if not isinstance(n, _View):
                raise _Error(f"node {i} is not a JSON object")
            for child in n.children or []:
                _item(nodes, child, "node")
                if child == i:
                    raise _Error(f"node {i} is its own ancestor (the node hierarchy has a cycle)")
                if parents[child] is not None:
                    raise _Error(f"node {child} is listed as a child of node {parents[child]} and of node {i} "
                                 "(glTF's nodes form trees: a node has at most one parent)")
                parents[child] = i
        state = [0] * len(nodes)  # 0: not seen, 1: on the chain being followed, 2: leads to a root
        for start in range(len(nodes)):
            chain, i = [], start
            while i is not None and state[i] == 0:
                state[i] = 1
                chain.append(i)
                i = parents[i]
            if i is not None and state[i] == 1:
                raise _Error(f"node {i} is its own ancestor (the node hierarchy has a cycle)")
            for j in chain:
                state[j] = 2
        return parents

    def instances(self, nodes, roots) -> dict[int, int]:
        """How many nodes below ``roots`` draw each mesh; refuses nodes nested deeper
        than ``max_depth`` (one pass, linear in the nodes)."""
        counts: dict[int, int] = {}
        stack = [(i, 0) for i in roots]
        while stack:
            i, depth = stack.pop()
            if depth >= self.max_depth:
                raise BudgetError(f"the model file's nodes nest more than {self.max_depth} deep (the budget); "
                                  + raise_hint("max_node_depth"))
            n = nodes[i]
            if n.mesh is not None:
                _item(self.doc.meshes, n.mesh, "mesh")
                counts[n.mesh] = counts.get(n.mesh, 0) + 1
            stack.extend((c, depth + 1) for c in n.children or [])
        return counts

    def check_declared(self, instances: dict[int, int]) -> None:
        """The triangles of every instance and the vertices of every mesh, from the
        accessors' declared counts, within the triangle budget (vertices: three per
        triangle it allows), before any accessor is read."""
        triangles = vertices = 0
        for index, count in instances.items():
            m = _item(self.doc.meshes, index, "mesh")
            for k, prim in enumerate(m.primitives or []):
                where = f"mesh {index} primitive {k}"
                a = prim.attributes
                position = getattr(a, "POSITION", None) if isinstance(a, _View) else None
                if position is None:
                    raise _Error(f"{where} has no POSITION attribute")
                n = _declared_count(self.doc, position, where)
                mode = _MODES.get(4 if prim.mode is None else prim.mode)
                if mode is None:
                    raise _Error(f"{where}: unknown primitive mode {prim.mode}")
                elements = _declared_count(self.doc, prim.indices, where) if prim.indices is not None else n
                vertices += n
                triangles += count * drawn_triangles("triangles" if mode == "triangles" else mode, elements)
        limit = self.max_triangles
        if triangles > limit:
            raise BudgetError(f"the model file declares {triangles} triangles (every instance), over the budget of "
                              f"{limit}; " + raise_hint("max_triangles"))
        if vertices > 3 * limit:
            raise BudgetError(f"the model file declares {vertices} vertices, over the {3 * limit} that the budget of "
                              f"{limit} triangles allows; " + raise_hint("max_triangles"))
        if self.check_triangles is not None:
            self.check_triangles(triangles)

    def node(self, index: int, ancestors: tuple) -> Node:
        if index in self._open:
            raise _Error(f"node {index} is its own ancestor (the node hierarchy has a cycle)")
        if len(self._open) >= self.max_depth:
            raise BudgetError(f"the model file's nodes nest more than {self.max_depth} deep (the budget); "
                              + raise_hint("max_node_depth"))
        n = _item(self.doc.nodes, index, "node")
        node = Node(matrix=_node_matrix(n, index), name=n.name if n.name is not None else f"node {index}")
        if n.camera is not None:
            node.camera = self.camera(n.camera)
        light = ((n.extensions or {}).get("KHR_lights_punctual") or {}).get("light")
        if light is not None:
            node.light = self.light(light)
        if n.mesh is not None:
            parts = self.mesh(n.mesh)
            if len(parts) == 1:
                node.mesh, node.material = parts[0]
            else:
                for mesh, material in parts:
                    node.add(Node(mesh=mesh, material=material, name=mesh.name))
        self._open.add(index)
        for child in n.children or []:
            node.add(self.node(child, ()))
        self._open.discard(index)
        return node

    # cameras and lights --------------------------------------------------------------------
    def camera(self, index: int) -> Camera:
        """A glTF camera (looking down its node's -z, y up: the node's world
        matrix places it, as a camera node's does)."""
        c = _item(self.doc.cameras, index, "camera")
        try:
            if c.type == "orthographic":
                o = c.orthographic
                return Camera.orthographic(o.xmag, o.ymag, near=o.znear, far=o.zfar)
            p = c.perspective
            if p is None or p.yfov is None:
                raise _Error(f"camera {index}: no perspective.yfov")
            return Camera.perspective(math.degrees(p.yfov), aspect=p.aspectRatio, near=p.znear or 0.1,
                                      far=p.zfar)  # no zfar: fitted to the scene
        except RendererError as exc:
            raise _Error(f"camera {index}: {exc}") from None

    def light(self, index: int):
        """A KHR_lights_punctual light. glTF's intensities (candela, lux) meet the
        BRDF without the course's factor pi, so the colour is intensity x colour / pi;
        point and spot lights fall off with the inverse square; a spot light's cone
        is its outer cone angle, with a hard edge (OpenGL's spot, exponent 0)."""
        lights = ((self.doc.extensions or {}).get("KHR_lights_punctual") or {}).get("lights") or []
        if not isinstance(index, int) or not 0 <= index < len(lights):
            raise _Error(f"KHR_lights_punctual light {index} does not exist (the file has {len(lights)})")
        light = lights[index]
        colour = light.get("color", [1.0, 1.0, 1.0])
        kind = light.get("type")
        try:
            intensity = float(light.get("intensity", 1.0)) / math.pi
            if kind == "directional":
                return DirectionalLight((0.0, 0.0, 1.0), colour, intensity=intensity)
            if kind == "point":
                return PointLight((0.0, 0.0, 0.0), colour, attenuation=(0.0, 0.0, 1.0), intensity=intensity)
            if kind == "spot":
                outer = math.degrees(float((light.get("spot") or {}).get("outerConeAngle", math.pi / 4)))
                return SpotLight((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), min(outer, 90.0), 0.0, colour, (0.0, 0.0, 1.0),
                                 intensity=intensity)
        except RendererError as exc:
            raise _Error(f"KHR_lights_punctual light {index}: {exc}") from None
        raise _Error(f"KHR_lights_punctual light {index}: unknown type {kind!r}")

    # meshes ----------------------------------------------------------------------------
    def mesh(self, index: int) -> list:
        cached = self._meshes.get(index)
        if cached is not None:  # another node draws it: the same meshes, read once
            return cached
        m = _item(self.doc.meshes, index, "mesh")
        name = m.name if m.name is not None else f"mesh {index}"
        parts = []
        for k, prim in enumerate(m.primitives or []):
            where = f"mesh {index} ({name}) primitive {k}"
            mesh = self.primitive(prim, where, name if len(m.primitives) == 1 else f"{name}/{k}")
            if mesh is not None:
                material = self.material(prim.material) if prim.material is not None else self.default_material()
                parts.append((mesh, material))
        self._meshes[index] = parts
        return parts

    def primitive(self, prim, where: str, name: str):
        a = prim.attributes
        if getattr(a, "POSITION", None) is None:
            raise _Error(f"{where} has no POSITION attribute")
        mode = _MODES.get(4 if prim.mode is None else prim.mode)
        if mode is None:
            raise _Error(f"{where}: unknown primitive mode {prim.mode}")
        positions = self.accessor(a.POSITION, f"{where} POSITION", ("VEC3",))
        n = len(positions)
        if n == 0:
            return None

        def attribute(key, types):
            index = getattr(a, key, None)
            if index is None:
                return None
            declared = _declared_count(self.doc, index, f"{where} {key}")
            if declared != n:  # before it is read
                raise _Error(f"{where}: {key} has {declared} entries for {n} positions")
            values = self.accessor(index, f"{where} {key}", types)
            if len(values) != n:
                raise _Error(f"{where}: {key} has {len(values)} entries for {n} positions")
            return values

        normals = attribute("NORMAL", ("VEC3",))
        tangents = attribute("TANGENT", ("VEC4",))
        uv0, uv1 = attribute("TEXCOORD_0", ("VEC2",)), attribute("TEXCOORD_1", ("VEC2",))
        colors = attribute("COLOR_0", ("VEC3", "VEC4"))
        indices = None
        if prim.indices is not None:
            indices = self.accessor(prim.indices, f"{where} indices", ("SCALAR",)).astype(np.int64).reshape(-1)
            if len(indices) and (indices.min() < 0 or indices.max() >= n):
                raise _Error(f"{where}: an index is out of range (the primitive has {n} vertices)")
            if len(indices) == 0:
                return None
        # glTF's texture coordinates have (0, 0) at the image's top-left; the renderer's at its bottom-left.
        uv0, uv1 = (None if uv is None else np.column_stack([uv[:, 0], 1.0 - uv[:, 1]]) for uv in (uv0, uv1))
        triangle_mode = mode in ("triangles", "triangle_strip", "triangle_fan")
        if normals is None and triangle_mode:
            # The specification asks for flat normals: one vertex per triangle corner.
            order = triangles_from(indices if indices is not None else np.arange(n), mode).reshape(-1)
            if len(order) == 0:
                return None
            positions, uv0, uv1, colors, tangents = (None if x is None else x[order]
                                                     for x in (positions, uv0, uv1, colors, tangents))
            p = positions.reshape(-1, 3, 3).astype(np.float64)
            face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            length = np.linalg.norm(face, axis=1, keepdims=True)
            face = np.where(length > 0, face / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])
            normals = np.repeat(face, 3, axis=0)
            indices, mode = None, "triangles"
        elif normals is not None:
            length = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.where(length > 0, normals / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])
        mesh_kwargs = dict(texcoords=uv0, colors=colors, indices=indices, mode=mode, name=name, texcoords1=uv1)
        mesh = Mesh(positions, normals, tangents=tangents, **mesh_kwargs)
        if tangents is None and triangle_mode and prim.material is not None:
            normal_map = _item(self.doc.materials, prim.material, "material").normalTexture
            uv = uv1 if normal_map is not None and (normal_map.texCoord or 0) == 1 else uv0
            if normal_map is not None and uv is not None:
                tangents = generate_tangents(mesh.positions, mesh.normals, uv, mesh.triangles())
                mesh = Mesh(mesh.positions, mesh.normals, tangents=tangents, **mesh_kwargs)
        return mesh

    # materials -------------------------------------------------------------------------
    def default_material(self) -> PbrMaterial:
        """The specification's default material: white, metallic 1, roughness 1."""
        if self._default_material is None:
            self._default_material = PbrMaterial(name="default")
        return self._default_material

    def material(self, index: int) -> PbrMaterial:
        cached = self._materials.get(index)
        if cached is not None:
            return cached
        m = _item(self.doc.materials, index, "material")
        where = f"material {index} ({m.name})" if m.name else f"material {index}"
        pbr = m.pbrMetallicRoughness
        base = _factor(getattr(pbr, "baseColorFactor", None), [1.0, 1.0, 1.0, 1.0])
        emissive = _factor(m.emissiveFactor, [0.0, 0.0, 0.0])
        strength = ((m.extensions or {}).get("KHR_materials_emissive_strength") or {}).get("emissiveStrength", 1.0)
        normal, occlusion = m.normalTexture, m.occlusionTexture
        mode = (m.alphaMode or "OPAQUE").lower()
        if mode not in ("opaque", "mask", "blend"):
            raise _Error(f"{where}: unknown alphaMode {m.alphaMode!r}")
        try:
            material = PbrMaterial(
                base_color=base,
                metallic=_factor(getattr(pbr, "metallicFactor", None), 1.0),
                roughness=_factor(getattr(pbr, "roughnessFactor", None), 1.0),
                base_color_texture=self.texture_input(getattr(pbr, "baseColorTexture", None), True, where),
                metallic_roughness_texture=self.texture_input(getattr(pbr, "metallicRoughnessTexture", None), False,
                                                              where),
                normal_texture=self.texture_input(normal, False, where),
                normal_scale=_factor(getattr(normal, "scale", None), 1.0),
                occlusion_texture=self.texture_input(occlusion, False, where),
                occlusion_strength=_factor(getattr(occlusion, "strength", None), 1.0),
                emissive=[c * float(strength) for c in emissive],
                emissive_texture=self.texture_input(m.emissiveTexture, True, where),
                alpha_mode=mode,
                alpha_cutoff=_factor(m.alphaCutoff, 0.5),
                double_sided=bool(m.doubleSided),  # glTF: single-sided means back faces are culled
                name=m.name,
            )
        except BudgetError:  # an image over the texture budget, already located
            raise
        except RendererError as exc:
            raise _Error(f"{where}: {exc}") from None
        self._materials[index] = material
        return material

    def texture_input(self, info, srgb: bool, where: str) -> TextureInput | None:
        if info is None or info.index is None:
            return None
        texcoord = info.texCoord or 0
        if texcoord not in (0, 1):
            raise _Error(f"{where}: texCoord {texcoord} is not supported (only TEXCOORD_0 and TEXCOORD_1)")
        return TextureInput(self.texture(info.index, srgb, where), texcoord)

    def texture(self, index: int, srgb: bool, where: str) -> Texture:
        key = (index, srgb)
        cached = self._textures.get(key)
        if cached is not None:
            return cached
        t = _item(self.doc.textures, index, "texture")
        if t.source is None:
            raise _Error(f"{where}: texture {index} has no image (its image format needs an extension)")
        image, label = self.image(t.source)
        sampler = _item(self.doc.samplers, t.sampler, "sampler") if t.sampler is not None else None
        wrap_s = _WRAPS.get(getattr(sampler, "wrapS", None) or 10497)
        wrap_t = _WRAPS.get(getattr(sampler, "wrapT", None) or 10497)
        if wrap_s is None or wrap_t is None:
            raise _Error(f"sampler {t.sampler}: unknown wrap mode")
        min_filter = getattr(sampler, "minFilter", None)
        mag_filter = getattr(sampler, "magFilter", None)
        filter = _MIN_FILTERS.get(min_filter, "trilinear")
        if filter == "nearest" or (min_filter is None and mag_filter == 9728):
            filter = "nearest" if mag_filter in (None, 9728) else "linear"
        if srgb and image.dtype != np.uint8:
            image = np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)
        texture = Texture(image, filter=filter, wrap=(wrap_s, wrap_t), srgb=srgb, name=label)
        self._textures[key] = texture
        return texture

    def image(self, index: int) -> tuple[np.ndarray, str]:
        cached = self._images.get(index)
        if cached is not None:
            return cached
        im = _item(self.doc.images, index, "image")
        label = im.name or (im.uri if im.uri and not im.uri.startswith("data:") else f"image {index}")
        what = f"image {index} ({label})"
        if im.uri is not None:
            data, where = self.uri(im.uri, what)
        elif im.bufferView is not None:
            data, where = self.buffer_view(im.bufferView, what), self.path
        else:
            raise _Error(f"{what} has neither a uri nor a bufferView")
        array, _ = read_image(Path(where), what, data=data, reserve=self.reserve)
        self._images[index] = (array, label)
        return self._images[index]

    # binary data -------------------------------------------------------------------------
    def uri(self, uri: str, what: str) -> tuple[bytes, Path]:
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if ";base64" not in head:
                return urllib.parse.unquote_to_bytes(payload), self.path
            try:
                return base64.b64decode(payload, validate=False), self.path
            except ValueError as exc:
                raise _Error(f"{what}: bad base64 data ({exc})") from None
        file = self.folder / urllib.parse.unquote(uri)
        try:
            return self.read(os.path.abspath(file), what), file
        except FileAccessError as exc:
            if exc.problem == "not found":
                raise _Error(f"{what}: file not found: {file}") from None
            raise

    def buffer(self, index: int) -> bytes:
        data = self._buffers.get(index)
        if data is None:
            b = _item(self.doc.buffers, index, "buffer")
            if b.uri is None:
                if index != 0 or self.blob is None:
                    raise _Error(f"buffer {index} has no uri and the file has no binary chunk")
                data = self.blob
            else:
                data, _ = self.uri(b.uri, f"buffer {index}")
            if b.byteLength is not None and len(data) < b.byteLength:
                raise _Error(f"buffer {index} is truncated: {len(data)} bytes of {b.byteLength}")
            self._buffers[index] = data
        return data

    def buffer_view(self, index: int, what: str) -> bytes:
        v = _item(self.doc.bufferViews, index, "bufferView")
        data = self.buffer(v.buffer)
        start = _offset(v.byteOffset, what)
        end = start + _offset(v.byteLength, what)
        if end > len(data):
            raise _Error(f"{what}: bufferView {index} runs past the end of buffer {v.buffer}")
        return data[start:end]

    def accessor(self, index: int, what: str, types: tuple) -> np.ndarray:
        acc = _item(self.doc.accessors, index, "accessor")
        if acc.type not in types:
            raise _Error(f"{what}: accessor {index} is {acc.type}, expected {' or '.join(types)}")
        dtype = _COMPONENTS.get(acc.componentType)
        if dtype is None:
            raise _Error(f"{what}: accessor {index} has unknown componentType {acc.componentType}")
        width, count = _WIDTH[acc.type], _declared_count(self.doc, index, what)
        if acc.bufferView is None:
            values = np.zeros((count, width), dtype)  # bounded: counted against the budget before any read
        else:
            values = self._strided(acc.bufferView, _offset(acc.byteOffset, what), dtype, width, count, what)
        if acc.sparse is not None and acc.sparse.count:
            s = acc.sparse
            if not _whole(s.count) or not 0 < s.count <= count:
                raise _Error(f"{what}: accessor {index} has a sparse count of {s.count!r} for {count} elements")
            idx_type = _SPARSE_INDICES.get(getattr(s.indices, "componentType", None))
            if idx_type is None:
                raise _Error(f"{what}: accessor {index}'s sparse indices have componentType "
                             f"{getattr(s.indices, 'componentType', None)!r} (5121, 5123 or 5125: unsigned integers)")
            where = self._strided(s.indices.bufferView, _offset(s.indices.byteOffset, what), idx_type, 1, s.count,
                                  what)
            where = where.reshape(-1).astype(np.int64)
            if where.size and (where.min() < 0 or where.max() >= count):
                raise _Error(f"{what}: a sparse index of accessor {index} is out of range")
            values = values.copy()
            values[where] = self._strided(s.values.bufferView, _offset(s.values.byteOffset, what), dtype, width,
                                          s.count, what)
        out = values.astype(np.float64)
        if acc.normalized and dtype != np.float32:
            out = np.maximum(out / float(np.iinfo(dtype).max), -1.0)
        if not np.all(np.isfinite(out)):
            if what.endswith(" POSITION"):  # the one message every model format gives
                raise _BadGeometry(bad_vertex_message(out, first_bad_vertex(out), f"{what[:-len(' POSITION')]}: "))
            raise _Error(f"{what}: accessor {index} holds NaN or infinity")
        return out

    def _strided(self, view_index, offset: int, dtype, width: int, count: int, what: str) -> np.ndarray:
        view = _item(self.doc.bufferViews, view_index, "bufferView")
        data = self.buffer_view(view_index, what)
        item = np.dtype(dtype).itemsize * width
        stride = item if view.byteStride is None else view.byteStride
        if not _whole(stride) or not item <= stride <= 252:  # a negative one read before the buffer
            raise _Error(f"{what}: bufferView {view_index} has byteStride {stride!r}; it must be from the element's "
                         f"size, {item} bytes, to 252")
        need = offset + stride * (count - 1) + item if count else 0
        if need > len(data):
            raise _Error(f"{what}: the accessor runs past the end of bufferView {view_index}")
        raw = np.frombuffer(data, np.uint8, count=max(need - offset, 0), offset=offset) if count else np.zeros(0, np.uint8)
        if stride == item:
            return raw.view(np.dtype(dtype).newbyteorder("<")).reshape(count, width)
        rows = np.lib.stride_tricks.as_strided(raw, shape=(count, item), strides=(stride, 1))
        return np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder("<")).reshape(count, width)


_SPARSE_INDICES = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32}


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _offset(value, what: str) -> int:
    """A byte offset or length: a whole number, not negative (default 0)."""
    if value is None:
        return 0
    if not _whole(value) or value < 0:
        raise _Error(f"{what}: a byte offset or length of {value!r} (it must be a whole number, not negative)")
    return value


def _declared_count(doc, index, what: str) -> int:
    """The ``count`` accessor ``index`` declares (a whole number, not negative)."""
    acc = _item(doc.accessors, index, "accessor")
    count = acc.count if acc.count is not None else 0
    if not _whole(count) or count < 0:
        raise _Error(f"{what}: accessor {index} has a count of {count!r}")
    return count


def _glb_chunks(data: bytes) -> tuple[bytes, bytes | None]:
    """The JSON and BIN chunks of a GLB container, checked against its lengths."""
    if len(data) < 20:
        raise _Error(f"truncated GLB file ({len(data)} bytes)")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise _Error(f"GLB container version {version} is not supported (only 2)")
    if length > len(data):
        raise _Error(f"truncated GLB file: {len(data)} bytes of {length}")
    chunks, offset = {}, 12
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<I4s", data, offset)
        if offset + 8 + size > length:
            raise _Error("truncated GLB file: a chunk runs past the end")
        chunks.setdefault(kind, data[offset + 8:offset + 8 + size])
        offset += 8 + size  # chunk lengths include their padding
    if b"JSON" not in chunks:
        raise _Error("GLB file without a JSON chunk")
    return chunks[b"JSON"], chunks.get(b"BIN\0")


def _item(items, index, what: str):
    if items is None or not isinstance(index, int) or not 0 <= index < len(items):
        raise _Error(f"{what} {index} does not exist (the file has {len(items or [])})")
    return items[index]


def _factor(value, default):
    return default if value is None else value


def _node_matrix(n, index: int) -> np.ndarray:
    if n.matrix is not None and list(n.matrix) != [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]:
        m = np.asarray(n.matrix, np.float64)
        if m.size != 16:
            raise _Error(f"node {index}: matrix must have 16 numbers, got {m.size}")
        return m.reshape(4, 4).T  # column-major in the file
    t = np.asarray(_factor(n.translation, [0.0, 0.0, 0.0]), np.float64)
    q = np.asarray(_factor(n.rotation, [0.0, 0.0, 0.0, 1.0]), np.float64)
    s = np.asarray(_factor(n.scale, [1.0, 1.0, 1.0]), np.float64)
    if t.size != 3 or q.size != 4 or s.size != 3:
        raise _Error(f"node {index}: translation, rotation and scale need 3, 4 and 3 numbers")
    return transforms.translate(*t) @ _quaternion(q) @ transforms.scale(*s)


def _quaternion(q: np.ndarray) -> np.ndarray:
    """The rotation of a unit quaternion (x, y, z, w), as a 4x4 matrix."""
    norm = np.linalg.norm(q)
    x, y, z, w = q / norm if norm > 0 else (0.0, 0.0, 0.0, 1.0)
    r = np.eye(4)
    r[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return r
