"""The graphics state that scene-file commands build, and the Scene made from it.

A :class:`State` holds what the commands change while a file is read: the
transform stack (with a version that changes whenever its top may have changed),
the current material fields (one shared :class:`~renderer.scene.material.Material`
per distinct set of them), the attenuation of the lights to come, the HW3 vertex
piles (bounded by maxverts/maxvertnorms), the batch of triangles being collected,
the nodes made so far, the number of lights, which dialect's commands were seen,
and what the file says about its image (size, output, maxdepth, camera,
background, shadows). :meth:`State.finish` checks that something can be rendered and
builds the :class:`~renderer.scene.graph.Scene`, with the defaults of the dialect.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...errors import FileAccessError, SceneError
from ...io.files import ReadPolicy, read_bytes
from ...math.matrix_stack import MatrixStack
from ...scene.budgets import DEFAULT_BUDGETS, Budgets, raise_hint
from ...scene.camera import Camera
from ...scene.graph import Node, Scene
from ...scene.light import MAX_LIGHTS
from ...scene.material import Material
from ...scene.mesh import Mesh
from ..meshes import unit_rows
from .tokens import F32_MAX, Line

HW2_BACKGROUND = (0.0, 0.0, 1.0)  # the skeleton's glClearColor(0, 0, 1, 0)
HW3_BACKGROUND = (0.0, 0.0, 0.0)
HW2_NEAR, HW2_FAR = 0.1, 99.0  # the skeleton's gluPerspective near/far

#: The triangle commands: the pile each one indexes, and the columns of that pile's
#: rows that hold given normals and texture coordinates (None: there are none).
TRIANGLES = {
    "tri": ("vertex", None, None),
    "trinormal": ("vertexnormal", slice(3, 6), None),
    "tritex": ("vertextex", None, slice(3, 5)),
    "trinormaltex": ("vertexnormaltex", slice(3, 6), slice(6, 8)),
}


class Pile:
    """A growable (n, width) float array filled row by row from Python floats (the
    rows of one vertex command). ``limit`` is (count, line, command) of the
    maxverts/maxvertnorms line that bounds it, or None."""

    def __init__(self, width: int):
        self.width = width
        self.flat: list[float] = []
        self.limit: tuple[int, int, str] | None = None
        self._buf = np.empty((0, width))
        self._rows = 0  # rows of flat already copied into _buf

    def __len__(self) -> int:
        return len(self.flat) // self.width

    def array(self) -> np.ndarray:
        n = len(self)
        if n != self._rows:
            if n > len(self._buf):
                buf = np.empty((max(n, 2 * len(self._buf), 16), self.width))
                buf[: self._rows] = self._buf[: self._rows]
                self._buf = buf
            rows = np.array(self.flat[self._rows * self.width:], dtype=np.float64)
            self._buf[self._rows:n] = rows.reshape(-1, self.width)
            self._rows = n
        return self._buf[:n]


class Batch:
    """Consecutive triangles that share a transform and a material: the indices of
    each triangle command (:data:`TRIANGLES`). Triangles with texture coordinates
    (tritex, trinormaltex) and without (tri, trinormal) go in separate batches."""

    __slots__ = ("key", "line", "matrix", "material", "triangles")

    def __init__(self, key, line: int, matrix: np.ndarray, material: Material):
        self.key = key
        self.line = line
        self.matrix = matrix
        self.material = material
        self.triangles: dict[str, list[int]] = {cmd: [] for cmd in TRIANGLES}


class PatchBatch:
    """Consecutive ``patch`` lines that share a transform, a material and a
    tessellation: 16 vertex-pile indices each."""

    __slots__ = ("key", "line", "matrix", "material", "tessellation", "indices")

    def __init__(self, key, line: int, matrix: np.ndarray, material: Material, tessellation):
        self.key = key
        self.line = line
        self.matrix = matrix
        self.material = material
        self.tessellation = tessellation
        self.indices: list[int] = []


class State:
    """Everything the commands of one scene file change (see the module docstring).
    ``path`` names the file in messages; relative asset paths resolve against
    ``base_dir``; ``policy`` says which folders assets may be read from (None:
    anywhere) and ``budgets`` how much the file may make the process spend."""

    def __init__(self, path: str, base_dir: Path, policy: ReadPolicy | None = None, budgets: Budgets | None = None):
        self.path = path
        self.base_dir = base_dir
        self.policy = policy or ReadPolicy()
        self.budgets = budgets or DEFAULT_BUDGETS
        self.texture_bytes = 0  # decoded texture bytes so far (each image once)
        self.triangles = 0  # triangles drawn so far (every instance)
        self.stack = MatrixStack()
        self.tver = 0  # changes whenever the top of the stack may have changed
        self.mat = {"ambient": (0.2, 0.2, 0.2), "diffuse": (0.0, 0.0, 0.0), "specular": (0.0, 0.0, 0.0),
                    "emission": (0.0, 0.0, 0.0), "shininess": 0.0, "shading": "phong",
                    "illumination": "blinn-phong", "roughness": 0.5, "texture": None, "uv_scale": (1.0, 1.0),
                    "double_sided": None, "shader": None, "edges": None, "edge_width": 1.0, "face_normals": False}
        self.mver = 0  # changes with every material command
        self._material_cache: dict[tuple, Material] = {}
        self._asset_cache: dict[tuple, object] = {}
        self.attenuation = (1.0, 0.0, 0.0)
        self.piles = {"vertex": Pile(3), "vertexnormal": Pile(6), "vertextex": Pile(5), "vertexnormaltex": Pile(8)}
        self.batch: Batch | None = None
        self.tessellation = "cpu"  # of teapots and patches: "cpu", "auto" or a fixed GPU level
        self.patches: PatchBatch | None = None
        self.nodes: list[Node] = []
        self.nlights = 0
        self.ngeometry = 0
        self.ncommands = 0
        self.dialects: set[str] = set()  # of the commands seen that only one dialect has
        self.size: tuple[int, int] | None = None
        self.origins: dict[str, tuple[str, int]] = {}  # "size", "output": the (path, line) that set it
        self.output: str | None = None
        self.maxdepth: int | None = None
        self.camera: Camera | None = None
        self.background = None
        self.shadows: bool | None = None  # the file's `shadows on|off`; None: the dialect's default
        self.environment = None

    # transforms -----------------------------------------------------------------------
    def transform(self, line: Line, matrix: np.ndarray):
        self.stack.mult(matrix)
        self.tver += 1
        if not np.all(np.isfinite(self.stack.top)):
            raise line.error(f"{line.cmd}: the transform overflowed (numbers too large to represent)")

    def pop(self):
        self.stack.pop()
        self.tver += 1

    # materials and assets ---------------------------------------------------------------
    def material(self, **changes) -> Material:
        """The Material of the current state (with ``changes`` on top), shared by
        every object created under the same state."""
        state = {**self.mat, **changes} if changes else self.mat
        key = tuple(state.values())
        m = self._material_cache.get(key)
        if m is None:
            m = self._material_cache[key] = Material(**state)
        return m

    def set_material(self, field: str, value):
        self.mat[field] = value
        self.mver += 1

    def cached(self, key: tuple, build):
        """The mesh, texture or other asset made by ``build()``, made once per ``key``."""
        asset = self._asset_cache.get(key)
        if asset is None:
            asset = self._asset_cache[key] = build()
        return asset

    def resolve(self, name: str) -> Path:
        """An asset path of the file, made absolute (relative ones against
        ``base_dir``); a ``~`` is expanded only when reads are not confined."""
        resolved = Path(name) if self.policy.sandboxed else Path(name).expanduser()
        if not resolved.is_absolute():
            resolved = self.base_dir / resolved
        return Path(os.path.abspath(resolved))

    def check_readable(self, line: Line, path: Path, what: str) -> None:
        """Refuse, at ``line``, a file that the read policy or the asset budget does
        not allow, or that is not a regular file (for readers that open files
        themselves: environment images). A missing file is left to the
        reader's own message, unless reads are confined."""
        if not self.policy.sandboxed and not os.path.lexists(path):
            return
        try:
            read_bytes(path, what, self.budgets.max_asset_bytes, self.policy, raise_hint("max_asset_bytes"))
        except FileAccessError as exc:
            raise line.error(f"{line.cmd}: {exc}") from None

    # budgets --------------------------------------------------------------------------
    def reserve_texture_bytes(self, line: Line, nbytes: int, name: str):
        """Count a decoded image against ``max_texture_bytes``, before it is decoded."""
        limit = self.budgets.max_texture_bytes
        if self.texture_bytes + nbytes > limit:
            raise line.budget_error(f"{name} decodes to {nbytes} bytes, which would bring this scene's "
                             f"textures to {self.texture_bytes + nbytes} bytes, over the budget of {limit}; "
                             + raise_hint("max_texture_bytes"))
        self.texture_bytes += nbytes

    def reserve_triangles(self, line: Line, count: int):
        """Count triangles against ``max_triangles``, before they are built."""
        limit = self.budgets.max_triangles
        self.triangles += count
        if self.triangles > limit:
            raise line.budget_error(f"the scene would have {self.triangles} triangles with this line's, over the "
                                    f"budget of {limit}; " + raise_hint("max_triangles"))

    # nodes ----------------------------------------------------------------------------
    def add_mesh(self, mesh: Mesh, matrix: np.ndarray, material: Material | None = None, line: Line | None = None):
        if line is not None and np.abs(matrix).max() > F32_MAX:
            raise line.error(f"{line.cmd}: the transform is beyond single precision (about 3.4e38): "
                             "a scale or translation too large to draw")
        self.flush()
        self.nodes.append(Node(mesh=mesh, material=material or self.material(), matrix=matrix))
        self.ngeometry += 1

    def add_node(self, node: Node, matrix: np.ndarray):
        """A loaded subtree, placed by ``matrix`` (the transform in effect)."""
        self.flush()
        node.matrix = matrix @ node.matrix
        self.nodes.append(node)
        self.ngeometry += 1

    def add_light(self, line: Line, light):
        self.flush()
        if self.nlights >= MAX_LIGHTS:
            raise line.error(f"{line.cmd}: too many lights: at most {MAX_LIGHTS} are supported")
        self.nlights += 1
        self.nodes.append(Node(light=light, matrix=self.stack.top))

    # HW3 triangle batches -------------------------------------------------------------
    def batch_for(self, line: Line, textured: bool) -> Batch:
        """The batch a triangle of ``line`` joins: the current one if the transform,
        the material and ``textured`` are unchanged, else a new one."""
        key = (self.tver, self.mver, textured)
        batch = self.batch
        if batch is None or batch.key != key:
            self.flush()
            batch = self.batch = Batch(key, line.number, self.stack.top, self.material())
        self.reserve_triangles(line, 1)
        return batch

    def patch_batch_for(self, line: Line) -> "PatchBatch":
        """The batch of patches a ``patch`` line joins: the current one if the
        transform, the material and the tessellation are unchanged, else a new one."""
        key = (self.tver, self.mver, self.tessellation)
        batch = self.patches
        if batch is None or batch.key != key:
            self.flush()
            batch = self.patches = PatchBatch(key, line.number, self.stack.top, self.material(), self.tessellation)
        return batch

    def flush(self):
        """Turn the current batches, if any, into nodes."""
        self._flush_patches()
        batch, self.batch = self.batch, None
        if batch is None:
            return
        try:
            pos, nrm, uvs = [], [], []
            for cmd, (pile, normal_columns, uv_columns) in TRIANGLES.items():
                indices = batch.triangles[cmd]
                if not indices:
                    continue
                q = self.piles[pile].array()[np.array(indices, dtype=np.int64).reshape(-1, 3)]  # (T, 3, pile width)
                p = q[..., :3]
                face = np.repeat(unit_rows(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), (0.0, 0.0, 1.0)), 3, axis=0)
                pos.append(p.reshape(-1, 3))
                nrm.append(face if normal_columns is None else unit_rows(q[..., normal_columns].reshape(-1, 3), face))
                if uv_columns is not None:
                    uvs.append(q[..., uv_columns].reshape(-1, 2))
            positions = np.concatenate(pos)
            normals = np.concatenate(nrm)
            texcoords = np.concatenate(uvs) if uvs else None
            mesh = Mesh(positions, normals, texcoords, indices=np.arange(len(positions), dtype=np.uint32),
                        name="triangles")
        except Exception as exc:
            raise SceneError(f"tri: cannot build the triangles that start here: {exc}", self.path, batch.line) from exc
        self.nodes.append(Node(mesh=mesh, material=batch.material, matrix=batch.matrix))
        self.ngeometry += 1

    def _flush_patches(self):
        batch, self.patches = self.patches, None
        if batch is None:
            return
        from ...scene.shapes import bezier_patches

        try:
            points = self.piles["vertex"].array()
            used = np.unique(np.array(batch.indices, dtype=np.int64))
            remap = np.searchsorted(used, np.array(batch.indices, dtype=np.int64))
            mesh = bezier_patches(points[used], remap, tessellation=batch.tessellation, name="patches")
        except Exception as exc:
            raise SceneError(f"patch: cannot build the patches that start here: {exc}", self.path, batch.line) from exc
        self.nodes.append(Node(mesh=mesh, material=batch.material, matrix=batch.matrix))
        self.ngeometry += 1

    # the end --------------------------------------------------------------------------
    def finish(self) -> Scene:
        """The Scene, once the last command is read."""
        self.flush()
        if self.ncommands == 0:
            raise SceneError("empty scene: no camera and no geometry (the file has no commands)", self.path)
        if self.camera is None and self.ngeometry == 0:
            raise SceneError("empty scene: no camera and no geometry, nothing to render", self.path)
        if self.camera is None:
            raise SceneError("no camera: nothing can be rendered; add a line "
                             "`camera eyex eyey eyez centerx centery centerz upx upy upz fovy`", self.path)
        dialect = "hw2" if self.dialects == {"hw2"} else "hw3"
        if dialect == "hw2":
            self.camera.near, self.camera.far = HW2_NEAR, HW2_FAR
        else:
            self.camera.near, self.camera.far = None, None
        background = self.background
        if background is None:
            background = HW2_BACKGROUND if dialect == "hw2" else HW3_BACKGROUND
        # HW3 files are ray-tracer scenes: rasterized, they get shadow maps unless they say otherwise
        shadows = self.shadows if self.shadows is not None else dialect == "hw3"
        return Scene(nodes=self.nodes, background=background, camera=self.camera, size=self.size,
                     output=self.output, name=Path(self.path).stem, dialect=dialect, source=self.path,
                     maxdepth=self.maxdepth, environment=self.environment, origins=self.origins,
                     shadows=shadows, dialect_commands=self.dialects)
