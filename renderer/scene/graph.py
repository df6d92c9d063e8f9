"""A thin scene graph: a :class:`Scene` of :class:`Node` trees.

Each node has a local transform and may carry a mesh (with its material), a light
or a camera. World matrices come from one top-down traversal with a
:class:`~renderer.matrix_stack.MatrixStack`: a node's world matrix is its parent's
world matrix times its own local matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.matrix_stack import MatrixStack
from .camera import Camera
from .light import DirectionalLight, PointLight, SpotLight
from .material import Material, rgb
from .mesh import Mesh


class Node:
    """One node of the graph."""

    def __init__(self, mesh: Mesh | None = None, material: Material | None = None, matrix=None,
                 children=(), light: PointLight | DirectionalLight | SpotLight | None = None,
                 camera: Camera | None = None, name: str | None = None):
        _check_type("mesh", mesh, Mesh, "a renderer.Mesh")
        _check_type("material", material, Material, "a renderer.Material")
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
    node: Node
    mesh: Mesh
    material: Material
    world: np.ndarray


@dataclass
class PlacedLight:
    light: PointLight | DirectionalLight | SpotLight
    world: np.ndarray

    def world_homogeneous(self) -> np.ndarray:
        """Position (w = 1) or direction toward the light (w = 0) in world space."""
        return self.world @ self.light.homogeneous()


class Scene:
    """The root of a graph, plus what is not geometry: background colour, and the
    camera a scene file declared (used when :meth:`OffscreenRenderer.render` is given
    none).

    What a scene file said about itself is kept too: ``size`` (width, height),
    ``output`` (the image name), ``dialect`` (``"hw2"`` or ``"hw3"``), ``source`` (the
    file's path) and ``maxdepth`` (the ray tracer's recursion depth). ``shadows``
    asks the rasterizer for shadow maps (the ray tracer always traces shadows)."""

    def __init__(self, nodes=(), background=(0.0, 0.0, 0.0), camera: Camera | None = None,
                 size: tuple[int, int] | None = None, output: str | None = None, name: str | None = None,
                 dialect: str | None = None, source: str | None = None, maxdepth: int | None = None,
                 shadows: bool = False):
        self.nodes: list[Node] = list(nodes)
        self.background = rgb(background, "background")
        if camera is not None and not isinstance(camera, Camera):
            raise ArgumentTypeError(f"camera must be a renderer.Camera or None, got {type(camera).__name__}")
        self.camera = camera
        self.size = size
        self.output = output
        self.name = name
        if dialect not in (None, "hw2", "hw3"):
            raise ArgumentError(f"dialect must be 'hw2', 'hw3' or None, got {dialect!r}")
        self.dialect = dialect
        self.source = source
        self.maxdepth = maxdepth
        if not isinstance(shadows, (bool, np.bool_)):
            raise ArgumentTypeError(f"shadows must be True or False, got {type(shadows).__name__}")
        self.shadows = bool(shadows)

    def add(self, item, matrix=None, **kwargs) -> Node:
        """Add a node; a bare Mesh, light or Camera is wrapped in a new node."""
        if isinstance(item, Node):
            node = item
            if matrix is not None:
                node.matrix = _matrix(matrix)
        elif isinstance(item, Mesh):
            node = Node(mesh=item, matrix=matrix, **kwargs)
        elif isinstance(item, (PointLight, DirectionalLight, SpotLight)):
            node = Node(light=item, matrix=matrix, **kwargs)
        elif isinstance(item, Camera):
            node = Node(camera=item, matrix=matrix, **kwargs)
        else:
            raise ArgumentTypeError(f"cannot add {type(item).__name__} to a scene: add a Node, Mesh, light or Camera")
        self.nodes.append(node)
        return node

    def traverse(self) -> Iterator[tuple[Node, np.ndarray]]:
        """Every node with its world matrix, parents before children."""
        stack = MatrixStack()

        def visit(node: Node):
            stack.push_mult(node.matrix)
            yield node, stack.peek()  # each entry is a fresh array, never changed after
            for child in node.children:
                yield from visit(child)
            stack.pop()

        for root in self.nodes:
            yield from visit(root)

    def collect(self) -> tuple[list[Drawable], list[PlacedLight], list[tuple[Camera, np.ndarray]]]:
        """One traversal: drawables, lights and cameras with their world matrices."""
        drawables, lights, cameras = [], [], []
        for node, world in self.traverse():
            if node.mesh is not None:
                drawables.append(Drawable(node, node.mesh, node.material, world))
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


def _check_type(name: str, value, types, expected: str) -> None:
    if value is not None and not isinstance(value, types):
        raise ArgumentTypeError(f"{name} must be {expected}, got {type(value).__name__}")


def _matrix(m) -> np.ndarray:
    try:
        a = np.array(m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(f"matrix must be a finite 4x4 matrix of numbers, got {type(m).__name__}") from None
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise ArgumentError(f"matrix must be a finite 4x4 matrix, got shape {a.shape}")
    return a
