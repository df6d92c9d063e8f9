"""A thin scene graph: a :class:`Scene` of :class:`Node` trees.

Each node has a local transform and may carry a mesh (with its material), a light
or a camera. World matrices come from one top-down traversal: a node's world
matrix is its parent's world matrix times its own local matrix, right-multiplied
as a :class:`~renderer.math.matrix_stack.MatrixStack`'s push and mult make it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.checks import numbers
from .camera import Camera
from .environment import Environment
from .light import DirectionalLight, PointLight, SpotLight
from .material import Material, rgb
from .mesh import Mesh
from .pbr_material import PbrMaterial


class Node:
    """One node of the graph."""

    def __init__(self, mesh: Mesh | None = None, material: Material | PbrMaterial | None = None, matrix=None,
                 children=(), light: PointLight | DirectionalLight | SpotLight | None = None,
                 camera: Camera | None = None, name: str | None = None, id: int | None = None):
        _check_type("mesh", mesh, Mesh, "a renderer.Mesh")
        _check_type("material", material, (Material, PbrMaterial), "a renderer.Material or PbrMaterial")
        _check_type("light", light, (PointLight, DirectionalLight, SpotLight),
                    "a PointLight, DirectionalLight or SpotLight")
        _check_type("camera", camera, Camera, "a renderer.Camera")
        self.mesh = mesh
        self.material = material if material is not None or mesh is None else Material(diffuse=(0.8, 0.8, 0.8))
        self.matrix = np.eye(4) if matrix is None else _matrix(matrix)
        self.children: list[Node] = list(children)
        for child in self.children:
            _check_type("children", child, Node, "Nodes")
        self.light = light
        self.camera = camera
        self.name = name
        self.id = _node_id(id)

    @classmethod
    def from_trimesh(cls, obj, material: Material | PbrMaterial | None = None) -> "Node":
        """A ``trimesh.Trimesh`` or ``trimesh.Scene`` as a subtree: one Node per
        node of the trimesh scene graph (its name and matrix), a Mesh and the
        part's own material where it has one (OBJ's MTL, glTF's PBR material, see
        :mod:`renderer.scene.trimesh_convert`); ``material`` (default a grey
        course Material) for parts without one."""
        from .trimesh_convert import convert

        def build(item) -> Node:
            mat = item.material if item.material is not None else material
            node = Node(mesh=item.mesh, material=mat if item.mesh is not None else None, matrix=item.matrix,
                        name=item.name)
            for child in item.children:
                node.add(build(child))
            return node

        return build(convert(obj))

    def add(self, child: "Node") -> "Node":
        """Append a child and return it."""
        _check_type("child", child, Node, "a Node")
        self.children.append(child)
        return child

    def __repr__(self) -> str:
        parts = [p for p in (self.name and repr(self.name), self.mesh and "mesh", self.light and "light",
                             self.camera and "camera") if p]
        return f"<Node {' '.join(parts)} children={len(self.children)}>"


@dataclass
class Drawable:
    """A mesh to draw, with its world matrix; ``path`` is the chain of nodes from
    its root down to ``node`` (so an id or a class given to an ancestor applies)."""

    node: Node
    mesh: Mesh
    material: Material | PbrMaterial
    world: np.ndarray
    path: tuple = ()


@dataclass
class PlacedLight:
    light: PointLight | DirectionalLight | SpotLight
    world: np.ndarray

    def world_homogeneous(self) -> np.ndarray:
        """Position (w = 1) or direction toward the light (w = 0) in world space."""
        return self.world @ self.light.homogeneous()


class Scene:
    """The root of a graph, plus what is not geometry: background colour (``(r, g,
    b)``, or ``(r, g, b, a)`` with a < 1 for a transparent background: rendered
    images then carry coverage in their alpha channel, as straight alpha), and the
    camera a scene file declared (used when :meth:`OffscreenRenderer.render` is given
    none), and an optional :class:`~renderer.Environment` (image-based ambient
    light for PbrMaterial surfaces, and the background).

    What a scene file said about itself is kept too: ``size`` (width, height),
    ``output`` (the image name), ``dialect`` (``"hw2"`` or ``"hw3"``), ``source`` (the
    file's path), ``dialect_commands`` (the dialects whose own commands the file
    used: a file with an HW3-only command is the ray tracer's, one with neither
    dialect's is neutral), ``maxdepth`` (the ray tracer's recursion depth) and ``origins``
    (where the file set ``size`` and ``output``: ``{"size": ("scene.txt", 3)}``, for
    messages about them). ``shadows`` asks the rasterizer for shadow maps (the ray
    tracer always traces shadows)."""

    def __init__(self, nodes=(), background=(0.0, 0.0, 0.0), camera: Camera | None = None,
                 size: tuple[int, int] | None = None, output: str | None = None, name: str | None = None,
                 dialect: str | None = None, source: str | None = None, maxdepth: int | None = None,
                 environment: Environment | None = None, origins: dict | None = None, shadows: bool = False,
                 dialect_commands=None):
        self.nodes: list[Node] = list(nodes)
        _check_type("environment", environment, Environment, "a renderer.Environment")
        self.environment = environment
        self.background, self.background_alpha = _background(background)
        if camera is not None and not isinstance(camera, Camera):
            raise ArgumentTypeError(f"camera must be a renderer.Camera or None, got {type(camera).__name__}")
        self.camera = camera
        self.size = size
        self.output = output
        self.name = name
        if dialect not in (None, "hw2", "hw3"):
            raise ArgumentError(f"dialect must be 'hw2', 'hw3' or None, got {dialect!r}")
        self.dialect = dialect
        # the dialects whose own commands a scene file used (None: not read from a file; see methods.prefers_raytrace)
        self.dialect_commands = None if dialect_commands is None else frozenset(dialect_commands)
        self.source = source
        self.maxdepth = maxdepth
        self.origins = dict(origins or {})
        if not isinstance(shadows, (bool, np.bool_)):
            raise ArgumentTypeError(f"shadows must be True or False, got {type(shadows).__name__}")
        self.shadows = bool(shadows)

    @classmethod
    def from_trimesh(cls, obj, **kwargs) -> "Scene":
        """A Scene holding :meth:`Node.from_trimesh` of ``obj`` (``kwargs`` go to
        :class:`Scene`)."""
        return cls(nodes=[Node.from_trimesh(obj)], **kwargs)

    def add(self, item, matrix=None, **options) -> Node:
        """Add a node and return it; a bare Mesh, light or Camera is wrapped in a new
        node. Keyword arguments, the same for every kind of item (a Node from
        :func:`renderer.load` too): ``matrix`` (or ``pose``, pyrender's name for
        it: the node's local matrix; for a camera or a light, its camera-to-world
        pose in OpenGL axes), ``material`` (a Mesh's; for a Node, it replaces the
        material of every mesh in its subtree), ``name`` and ``id`` (the instance
        id of the node and everything below it). Any other keyword is an error."""
        unknown = [k for k in options if k not in _ADD_OPTIONS]
        if unknown:
            import difflib

            close = difflib.get_close_matches(unknown[0], _ADD_OPTIONS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ArgumentTypeError(f"Scene.add() has no argument {unknown[0]!r}{hint} "
                                    f"(it takes matrix or pose, material, name and id)")
        pose = options.get("pose")
        if pose is not None:
            if matrix is not None:
                raise ArgumentError("give matrix or pose (the same thing, pyrender's name), not both")
            matrix = pose
        material, name, node_id = options.get("material"), options.get("name"), options.get("id")
        _check_type("material", material, (Material, PbrMaterial), "a renderer.Material or PbrMaterial")
        if isinstance(item, Node):
            node = item
            if matrix is not None:
                node.matrix = _matrix(matrix)
            if material is not None:
                meshes = [n for n in _subtree(node) if n.mesh is not None]
                if not meshes:
                    raise ArgumentError("material: the node has no mesh in its subtree to give it to")
                for n in meshes:
                    n.material = material
            if name is not None:
                node.name = name
            if node_id is not None:
                node.id = _node_id(node_id)
        elif isinstance(item, Mesh):
            node = Node(mesh=item, matrix=matrix, material=material, name=name, id=node_id)
        elif isinstance(item, (PointLight, DirectionalLight, SpotLight, Camera)):
            if material is not None:
                raise ArgumentError(f"material is for meshes, not a {type(item).__name__}")
            kind = "camera" if isinstance(item, Camera) else "light"
            node = Node(matrix=matrix, name=name, id=node_id, **{kind: item})
        else:
            raise ArgumentTypeError(f"cannot add {type(item).__name__} to a scene: add a Node, Mesh, light or Camera")
        self.nodes.append(node)
        return node

    def add_points(self, xyz, colors=None, size: float = 1.0, *, shape: str = "square", matrix=None,
                   id: int | None = None, name: str | None = None) -> Node:
        """Add a point cloud and return its node: ``xyz`` (N, 3); ``colors`` one
        colour (r, g, b) or one per point (N, 3) or (N, 4), numbers in [0, 1]
        (Python ints too: ``(1, 0, 0)`` is red) or a uint8 array (0..255), default white; ``size`` in pixels; ``shape`` ``square`` or
        ``round``. Points are drawn unlit, in their own colours."""
        per_point, diffuse = _point_colors(colors, xyz, "colors")
        mesh = Mesh(xyz, colors=per_point, mode="points", name=name)
        material = Material(ambient=(0, 0, 0), diffuse=diffuse, unlit=True, point_size=size, point_shape=shape)
        return self.add(Node(mesh=mesh, material=material, matrix=matrix, id=id, name=name))

    def add_lines(self, xyz, colors=None, width: float = 1.0, *, mode: str = "lines", indices=None, matrix=None,
                  id: int | None = None, name: str | None = None) -> Node:
        """Add line segments and return their node: ``xyz`` (N, 3) vertices, taken
        in pairs for ``mode="lines"`` (or (S, 2, 3) segments), as one polyline for
        ``line_strip``, a closed one for ``line_loop``; ``indices`` optional;
        ``colors`` as :meth:`add_points`; ``width`` in pixels (clamped to the GL's
        line width range). Drawn unlit."""
        if mode not in ("lines", "line_strip", "line_loop"):
            raise ArgumentError(f"mode must be one of lines, line_strip, line_loop, got {mode!r}")
        points = np.asarray(xyz, dtype=np.float64) if not isinstance(xyz, Mesh) else xyz.positions
        if points.ndim == 3 and points.shape[1:] == (2, 3):
            points = points.reshape(-1, 3)
        per_point, diffuse = _point_colors(colors, points, "colors")
        if per_point is not None and per_point.ndim == 3:
            per_point = per_point.reshape(-1, per_point.shape[-1])
        mesh = Mesh(points, colors=per_point, indices=indices, mode=mode, name=name)
        material = Material(ambient=(0, 0, 0), diffuse=diffuse, unlit=True, line_width=width)
        return self.add(Node(mesh=mesh, material=material, matrix=matrix, id=id, name=name))

    def traverse(self) -> Iterator[tuple[Node, np.ndarray]]:
        """Every node with its world matrix, parents before children."""
        for node, world, _ in self._walk():
            yield node, world

    def _walk(self) -> list[tuple[Node, np.ndarray, tuple]]:
        """:meth:`traverse`, with each node's path from its root (itself last), as a
        list: one pass in which each node's world is its parent's right-multiplied
        by its matrix, as a MatrixStack's push and mult make it (a root's is a copy of
        its matrix: the identity's product, without the product). Plain recursive
        calls, not generators nor the stack's methods: a frame of 1000 nodes walks
        this once, and those cost about a millisecond more."""
        visited: list[tuple[Node, np.ndarray, tuple]] = []

        def visit(node: Node, world: np.ndarray, path: tuple) -> None:
            path = (*path, node)
            visited.append((node, world, path))
            for child in node.children:
                below = world @ child.matrix
                below.setflags(write=False)  # each matrix is a fresh array, never changed after
                visit(child, below, path)

        if self.nodes:
            # the roots' worlds are copies of their matrices, made in one array (read-only views of it)
            roots = np.array([root.matrix for root in self.nodes], dtype=np.float64)
            roots.setflags(write=False)
            for root, world in zip(self.nodes, roots):
                visit(root, world, ())
        return visited

    def collect(self) -> tuple[list[Drawable], list[PlacedLight], list[tuple[Camera, np.ndarray]]]:
        """One traversal: drawables, lights and cameras with their world matrices."""
        drawables, lights, cameras = [], [], []
        for node, world, path in self._walk():
            if node.mesh is not None:
                drawables.append(Drawable(node, node.mesh, node.material, world, path))
            if node.light is not None:
                lights.append(PlacedLight(node.light, world))
            if node.camera is not None:
                cameras.append((node.camera, world))
        return drawables, lights, cameras

    @property
    def lights(self) -> list[PlacedLight]:
        return self.collect()[1]

    def bounds(self) -> np.ndarray | None:
        """World-space axis-aligned bounds of all geometry, (2, 3), or None if empty."""
        corners = []
        for d in self.collect()[0]:
            corners.append((d.mesh.corners() @ d.world.T)[:, :3])
        if not corners:
            return None
        allc = np.vstack(corners)
        return np.vstack([allc.min(axis=0), allc.max(axis=0)])

    def __repr__(self) -> str:
        d, l, _ = self.collect()
        return f"<Scene {self.name or ''} drawables={len(d)} lights={len(l)}>"


_ADD_OPTIONS = ("matrix", "pose", "material", "name", "id")


def _subtree(node: Node):
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(n.children)


def _background(value) -> tuple[tuple, float]:
    """(r, g, b) and alpha (1 unless given): alpha below 1 makes the background
    transparent in the output image (its alpha channel is then coverage)."""
    a = numbers(value, "background", "3 or 4 numbers (r g b [a])")
    alpha = 1.0
    if a.size == 4:
        alpha = float(a[3])
        if not 0.0 <= alpha <= 1.0:
            raise ArgumentError(f"background alpha must be in [0, 1], got {alpha}")
    return rgb(a[:3] if a.size == 4 else a, "background"), alpha


def _check_type(name: str, value, types, expected: str) -> None:
    if value is not None and not isinstance(value, types):
        raise ArgumentTypeError(f"{name} must be {expected}, got {type(value).__name__}")


def _point_colors(colors, xyz, name: str):
    """(per-vertex colours or None, the material's diffuse colour) for
    :meth:`Scene.add_points` and :meth:`Scene.add_lines`."""
    if colors is None:
        return None, (1.0, 1.0, 1.0)
    c = np.asarray(colors)
    # Only uint8 arrays are 0..255 (as images are); numbers, Python ints included, are 0..1.
    integer = c.dtype == np.uint8
    if not integer and np.issubdtype(c.dtype, np.integer) and c.size and (c.max() > 1 or c.min() < 0):
        raise ArgumentError(f"{name} are integers outside 0..1 ({_short(c)}): colours are numbers in [0, 1], "
                            f"or a uint8 array for 0..255 (np.asarray(colors, np.uint8))")
    if c.ndim == 1:
        value = c.astype(np.float64) / (255.0 if integer else 1.0)
        return None, rgb(value, name)
    if c.dtype.kind not in "uif":
        raise ArgumentError(f"{name} must be numbers, got {c.dtype}")
    c = c.astype(np.float32) / (255.0 if integer else 1.0)
    if c.ndim == 3 and c.shape[1] == 2:  # per segment end, as (S, 2, 3|4) segments
        c = c.reshape(-1, c.shape[-1])
    return c, (1.0, 1.0, 1.0)


def _short(a: np.ndarray) -> str:
    text = repr(a.tolist())
    return text if len(text) <= 40 else text[:37] + "..."


def _node_id(value) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ArgumentTypeError(f"id must be a whole number (an instance id) or None, got {type(value).__name__}")
    if not 0 <= int(value) <= 2**31 - 2:
        raise ArgumentError(f"id must be in 0..{2**31 - 2} (-1 is the background), got {value}")
    return int(value)


def _matrix(m) -> np.ndarray:
    try:
        a = np.array(m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(f"matrix must be a finite 4x4 matrix of numbers, got {type(m).__name__}") from None
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise ArgumentError(f"matrix must be a finite 4x4 matrix, got shape {a.shape}")
    return a
