"""Reader for the CSE167x scene-file format, in both of its dialects.

The course uses one line-oriented text format for two programs:

* **HW2** (the OpenGL scene viewer): ``light x y z w r g b a``, ``teapot s``,
  ``cube s``, ``sphere r``.
* **HW3** (the ray tracer): ``vertex``/``tri`` geometry, ``sphere x y z r``,
  ``point``/``directional`` lights, ``attenuation``, ``output``, ``maxdepth``.

Both share ``size``, ``camera``, the transform commands (``translate``, ``rotate``,
``scale``, ``pushTransform``, ``popTransform``, each right-multiplying the top of
the stack as OpenGL does) and the material commands (``ambient``, ``diffuse``,
``specular``, ``emission``, ``shininess``). Every command is accepted in either
dialect; which dialect a file is in is decided from its commands (not its file
extension) and only chooses defaults: the background colour (HW2 blue, HW3 black)
and the camera's near/far planes (HW2 0.1/99 as the course skeleton, HW3 fitted to
the scene by the renderer).

Our extensions: ``background r g b``, ``shading flat|gouraud|phong``,
``illumination phong|blinn-phong|torrance-sparrow``, ``roughness r`` and
``mesh PATH`` (an OBJ/PLY/STL/glTF file read through trimesh).

Every problem is reported as a :class:`~renderer.errors.SceneError` whose text is
``path:line: message``.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import warnings
from pathlib import Path

import numpy as np

from ...scene.camera import Camera
from ...errors import SceneError
from ...scene.light import MAX_LIGHTS, DirectionalLight, PointLight, SpotLight
from ...scene.material import ILLUMINATIONS, SHADINGS, Material
from ...math.matrix_stack import MatrixStack
from ...scene.mesh import Mesh
from ...scene.graph import Node, Scene
from ...math import transforms

__all__ = ["load_scene", "parse_scene", "SceneWarning", "MAX_LINE_LENGTH"]

#: The longest line accepted, in characters.
MAX_LINE_LENGTH = 64 * 1024

HW2_BACKGROUND = (0.0, 0.0, 1.0)  # the skeleton's glClearColor(0, 0, 1, 0)
HW3_BACKGROUND = (0.0, 0.0, 0.0)
HW2_NEAR, HW2_FAR = 0.1, 99.0  # the skeleton's gluPerspective near/far

_F32_MAX = 3.4e38  # coordinates beyond this do not survive the float32 vertex arrays
_BINARY = re.compile(r"[\x00-\x08\x0e-\x1f\x7f]")
_COMMENT = re.compile(r"(?:^|\s)#")

HW3_ONLY = frozenset(("vertex", "tri", "maxverts", "maxvertnorms", "vertexnormal", "trinormal", "point",
                      "directional", "attenuation", "output", "maxdepth"))

# What each command expects, in the words used by the "expects ..., got N" messages.
_EXPECTS = {
    "size": "2 numbers (width height, in pixels)",
    "camera": "10 numbers (eye x y z, center x y z, up x y z, fovy in degrees)",
    "translate": "3 numbers (x y z)",
    "rotate": "4 numbers (axis x y z, angle in degrees)",
    "scale": "3 numbers (x y z)",
    "pushTransform": "no arguments",
    "popTransform": "no arguments",
    "ambient": "3 or 4 numbers (r g b, optional alpha)",
    "diffuse": "3 or 4 numbers (r g b, optional alpha)",
    "specular": "3 or 4 numbers (r g b, optional alpha)",
    "emission": "3 or 4 numbers (r g b, optional alpha)",
    "background": "3 or 4 numbers (r g b, optional alpha)",
    "shininess": "1 number (the specular exponent)",
    "roughness": "1 number (the Torrance-Sparrow roughness, in (0, 1])",
    "shading": f"1 word ({', '.join(SHADINGS)})",
    "illumination": f"1 word ({', '.join(ILLUMINATIONS)})",
    "light": "8 numbers (position x y z w, colour r g b a)",
    "directional": "6 numbers (direction x y z, colour r g b)",
    "point": "6 numbers (position x y z, colour r g b)",
    "attenuation": "3 numbers (constant linear quadratic)",
    "spot": "11 numbers (position x y z, direction x y z, cutoff in degrees, exponent, colour r g b)",
    "sphere": "1 number (radius; HW2) or 4 numbers (centre x y z, radius; HW3)",
    "teapot": "1 number (size)",
    "cube": "1 number (size)",
    "maxverts": "1 number (the most vertices the file defines)",
    "maxvertnorms": "1 number (the most vertexnormals the file defines)",
    "vertex": "3 numbers (x y z)",
    "vertexnormal": "6 numbers (position x y z, normal x y z)",
    "tri": "3 numbers (vertex indices, counting from 0)",
    "trinormal": "3 numbers (vertexnormal indices, counting from 0)",
    "output": "1 name (the image file to write)",
    "maxdepth": "1 number (the ray recursion depth)",
    "mesh": "a file path (OBJ, PLY, STL or glTF)",
    "texture": "an image path and optionally a filter (nearest, linear, mipmap, trilinear, anisotropic), or none",
    "texscale": "2 numbers (repeats along u and v)",
    "vertextex": "5 numbers (position x y z, texture coordinates u v)",
    "tritex": "3 numbers (vertextex indices, counting from 0)",
    "vertexnormaltex": "8 numbers (position x y z, normal x y z, texture coordinates u v)",
    "trinormaltex": "3 numbers (vertexnormaltex indices, counting from 0)",
}
# The scene file's filter words and the Texture filters they stand for.
TEXTURE_FILTERS = {"nearest": "nearest", "linear": "linear", "mipmap": "nearest-mipmap", "trilinear": "trilinear",
                   "anisotropic": "anisotropic"}
COMMANDS = tuple(_EXPECTS)


class SceneWarning(UserWarning):
    """A scene-file line that was skipped (``lenient=True``)."""


# ------------------------------------------------------------------------------------
# public API


def load_scene(path, lenient: bool = False) -> Scene:
    """Read a scene file. ``lenient=True`` skips unknown commands with a
    :class:`SceneWarning` instead of failing, as the course's parser did."""
    try:
        name = os.fspath(path)
    except TypeError:
        raise SceneError(f"not a file path: {path!r}") from None
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    p = Path(name)
    try:
        if not p.exists():
            raise SceneError("scene file not found", name)
        if p.is_dir():
            raise SceneError("is a directory, not a scene file", name)
        data = p.read_bytes()
    except SceneError:
        raise
    except (OSError, ValueError) as exc:
        raise SceneError(f"cannot read scene file: {getattr(exc, 'strerror', None) or exc}", name) from None
    text = _decode(data, name)
    return parse_scene(text, path=name, lenient=lenient, base_dir=p.parent)


def parse_scene(text: str, path: str = "<string>", lenient: bool = False, base_dir=None) -> Scene:
    """Parse scene text. ``path`` is only used in messages and for ``scene.name``;
    relative ``mesh`` paths resolve against ``base_dir`` (default: the folder of
    ``path``, or the current folder for ``"<string>"``)."""
    path = str(path)
    if isinstance(text, (bytes, bytearray, memoryview)):
        text = _decode(bytes(text), path)
    if not isinstance(text, str):
        raise TypeError(f"parse_scene expects the scene text as a str, got {type(text).__name__}")
    if base_dir is None:
        base_dir = Path(path).parent if path != "<string>" else Path.cwd()
    with np.errstate(all="ignore"):
        return _Parser(path, lenient, Path(base_dir)).parse(text)


def _decode(data: bytes, path: str) -> str:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SceneError(f"not a text scene file (not UTF-8 text: bad byte at offset {exc.start})", path) from None
    return text


# ------------------------------------------------------------------------------------
# the parser


class _Pile:
    """A growable (n, width) float array filled row by row from Python floats."""

    def __init__(self, width: int):
        self.width = width
        self.flat: list[float] = []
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
            self._buf[self._rows:n] = np.array(self.flat[self._rows * self.width:], dtype=np.float64).reshape(-1, self.width)
            self._rows = n
        return self._buf[:n]


class _Batch:
    """Consecutive triangles that share a transform and a material. Triangles with
    texture coordinates (tritex, trinormaltex) and without (tri, trinormal) go in
    separate batches."""

    __slots__ = ("key", "line", "matrix", "material", "tri", "trinormal", "tritex", "trinormaltex")

    def __init__(self, key, line, matrix, material):
        self.key = key
        self.line = line
        self.matrix = matrix
        self.material = material
        self.tri: list[int] = []
        self.trinormal: list[int] = []
        self.tritex: list[int] = []
        self.trinormaltex: list[int] = []


def _short(token: str) -> str:
    return repr(token if len(token) <= 40 else token[:37] + "...")


def _fmt(values) -> str:
    return " ".join(f"{v:g}" for v in values)


class _Parser:
    def __init__(self, path: str, lenient: bool, base_dir: Path):
        self.path = path
        self.lenient = lenient
        self.base_dir = base_dir
        self.lineno: int | None = None
        self.raw = ""
        self.stack = MatrixStack()
        self.tver = 0  # changes whenever the top of the stack may have changed
        self.mat = {"ambient": (0.2, 0.2, 0.2), "diffuse": (0.0, 0.0, 0.0), "specular": (0.0, 0.0, 0.0),
                    "emission": (0.0, 0.0, 0.0), "shininess": 0.0, "shading": "phong",
                    "illumination": "blinn-phong", "roughness": 0.5, "texture": None, "uv_scale": (1.0, 1.0)}
        self._texture_cache: dict[tuple, object] = {}
        self.mver = 0  # changes with every material command
        self._material_cache: dict[tuple, Material] = {}
        self._mesh_cache: dict[tuple, Mesh] = {}
        self.attenuation = (1.0, 0.0, 0.0)
        self.verts = _Pile(3)
        self.vnorms = _Pile(6)
        self.vtex = _Pile(5)
        self.vntex = _Pile(8)
        self.maxverts: tuple[int, int] | None = None  # (count, line)
        self.maxvertnorms: tuple[int, int] | None = None
        self.batch: _Batch | None = None
        self.nodes: list[Node] = []
        self.nlights = 0
        self.ngeometry = 0
        self.ncommands = 0
        self.hw2 = False
        self.hw3 = False
        self.size = None
        self.output = None
        self.maxdepth = None
        self.camera: Camera | None = None
        self.background = None
        self.handlers = {name: getattr(self, "_cmd_" + name) for name in COMMANDS}

    # errors ---------------------------------------------------------------------------
    def error(self, message: str, line: int | None = -1) -> SceneError:
        return SceneError(message, self.path, self.lineno if line == -1 else line)

    def expect_error(self, cmd: str, got: int) -> SceneError:
        return self.error(f"{cmd} expects {_EXPECTS[cmd]}, got {got}")

    # the loop -------------------------------------------------------------------------
    def parse(self, text: str) -> Scene:
        if text.startswith("\ufeff"):
            text = text[1:]
        bad = _BINARY.search(text)
        if bad is not None:
            line = text.count("\n", 0, bad.start()) + 1
            raise self.error(f"not a text scene file (control character {bad.group()!r}; binary data?)", line)
        if "\r" in text:
            text = text.replace("\r\n", "\n").replace("\r", "\n")
        handlers = self.handlers
        for lineno, line in enumerate(text.split("\n"), 1):
            if len(line) > MAX_LINE_LENGTH:
                self.lineno = lineno
                raise self.error(f"line is too long ({len(line)} characters; at most {MAX_LINE_LENGTH})")
            toks = line.split()
            if not toks:
                continue
            cmd = toks[0]
            if cmd[0] == "#":
                continue
            if "#" in line:
                for i, t in enumerate(toks):
                    if t[0] == "#":
                        del toks[i:]
                        break
            self.lineno = lineno
            self.ncommands += 1
            try:
                handler = handlers.get(cmd)
                if handler is None:
                    self.unknown(cmd)
                    continue
                self.raw = line
                handler(cmd, toks[1:])
            except SceneError:
                raise
            except Exception as exc:  # a bug or an unforeseen input: still report the line
                raise self.error(f"{cmd}: {exc}") from exc
        self.lineno = None
        self.flush()
        return self.finish()

    def unknown(self, cmd: str):
        hint = difflib.get_close_matches(cmd, COMMANDS, n=1, cutoff=0.7)
        if not hint:
            low = {c.lower(): c for c in COMMANDS}
            hint = [low[cmd.lower()]] if cmd.lower() in low else []
        message = f"unknown command {_short(cmd)}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
        if not self.lenient:
            raise self.error(message)
        self.ncommands -= 1
        warnings.warn(f"{self.path}:{self.lineno}: {message}; line skipped", SceneWarning, stacklevel=4)

    def finish(self) -> Scene:
        if self.ncommands == 0:
            raise self.error("empty scene: no camera and no geometry (the file has no commands)", None)
        if self.camera is None and self.ngeometry == 0:
            raise self.error("empty scene: no camera and no geometry, nothing to render", None)
        if self.camera is None:
            raise self.error("no camera: nothing can be rendered; add a line "
                             "`camera eyex eyey eyez centerx centery centerz upx upy upz fovy`", None)
        dialect = "hw3" if self.hw3 or not self.hw2 else "hw2"
        if dialect == "hw2":
            self.camera.near, self.camera.far = HW2_NEAR, HW2_FAR
        else:
            self.camera.near, self.camera.far = None, None
        background = self.background
        if background is None:
            background = HW2_BACKGROUND if dialect == "hw2" else HW3_BACKGROUND
        scene = Scene(nodes=self.nodes, background=background, camera=self.camera, size=self.size,
                      output=self.output, name=Path(self.path).stem)
        scene.dialect = dialect
        scene.source = self.path
        scene.maxdepth = self.maxdepth
        return scene

    # argument helpers -----------------------------------------------------------------
    def floats(self, cmd: str, args) -> list[float]:
        try:
            vals = [float(a) for a in args]
        except ValueError:
            for a in args:
                try:
                    float(a)
                except ValueError:
                    raise self.error(f"{cmd}: {_short(a)} is not a number") from None
            raise
        if not all(map(math.isfinite, vals)):
            bad = next(a for a, v in zip(args, vals) if not math.isfinite(v))
            raise self.error(f"{cmd}: {_short(bad)} is not a finite number (NaN and infinity are not allowed)")
        return vals

    def numbers(self, cmd: str, args, *counts) -> list[float]:
        if len(args) not in counts:
            raise self.expect_error(cmd, len(args))
        return self.floats(cmd, args)

    def integer(self, cmd: str, token: str, what: str) -> int:
        try:
            return int(token)
        except ValueError:
            pass
        v = self.floats(cmd, [token])[0]
        if v != int(v):
            raise self.error(f"{cmd}: {_short(token)} is not an integer ({what})")
        return int(v)

    def indices(self, cmd: str, args) -> tuple[int, int, int]:
        return tuple(self.integer(cmd, t, "a vertex index") for t in args)

    def count(self, cmd: str, args) -> int:
        if len(args) != 1:
            raise self.expect_error(cmd, len(args))
        n = self.integer(cmd, args[0], "a count")
        if n < 0:
            raise self.error(f"{cmd}: must not be negative, got {n}")
        return n

    def check_coords(self, cmd, args, vals):
        for a, v in zip(args, vals):
            if not math.isfinite(v):
                raise self.error(f"{cmd}: {_short(a)} is not a finite number (NaN and infinity are not allowed)")
            if abs(v) > _F32_MAX:
                raise self.error(f"{cmd}: {_short(a)} is too large (beyond single precision, about 3.4e38)")

    def index_error(self, cmd, idx, n, pile):
        bad = next(i for i in idx if not 0 <= i < n)
        noun = pile if n == 1 else {"vertex": "vertices", "vertexnormal": "vertexnormals"}[pile]
        valid = f"valid indices are 0..{n - 1}" if n else f"no {pile} has been defined yet"
        raise self.error(f"{cmd}: index {bad} is out of range: the {pile} pile has {n} {noun} ({valid})")

    def positive(self, cmd: str, what: str, value: float) -> float:
        if value <= 0:
            raise self.error(f"{cmd}: {what} must be positive, got {value:g}")
        if value > _F32_MAX:
            raise self.error(f"{cmd}: {what} is too large, got {value:g}")
        return value

    def colour(self, cmd: str, args) -> tuple[float, float, float]:
        vals = self.numbers(cmd, args, 3, 4)[:3]
        if any(v < 0 for v in vals):
            raise self.error(f"{cmd}: colour components must not be negative, got {_fmt(vals)}")
        return tuple(vals)

    def no_args(self, cmd, args):
        if args:
            raise self.expect_error(cmd, len(args))

    # state ----------------------------------------------------------------------------
    def material(self, **changes) -> Material:
        """The Material of the current state (with ``changes`` on top), shared by
        every object created under the same state."""
        state = {**self.mat, **changes} if changes else self.mat
        key = tuple(state.values())
        m = self._material_cache.get(key)
        if m is None:
            m = self._material_cache[key] = Material(**state)
        return m

    def set_mat(self, field, value):
        self.mat[field] = value
        self.mver += 1

    def transformed(self, cmd: str, matrix: np.ndarray):
        self.stack.mult(matrix)
        self.tver += 1
        if not np.all(np.isfinite(self.stack.top)):
            raise self.error(f"{cmd}: the transform overflowed (numbers too large to represent)")

    def add_mesh(self, mesh: Mesh, matrix: np.ndarray, material: Material | None = None):
        self.flush()
        self.nodes.append(Node(mesh=mesh, material=material or self.material(), matrix=matrix))
        self.ngeometry += 1

    def cached_mesh(self, key, build) -> Mesh:
        mesh = self._mesh_cache.get(key)
        if mesh is None:
            mesh = self._mesh_cache[key] = build()
        return mesh

    def add_light(self, cmd: str, light):
        self.flush()
        if self.nlights >= MAX_LIGHTS:
            raise self.error(f"{cmd}: too many lights: at most {MAX_LIGHTS} are supported")
        self.nlights += 1
        self.nodes.append(Node(light=light, matrix=self.stack.top))

    # HW3 triangle batches -------------------------------------------------------------
    def new_batch(self, textured: bool = False) -> _Batch:
        self.flush()
        self.batch = _Batch((self.tver, self.mver, textured), self.lineno, self.stack.top, self.material())
        return self.batch

    def batch_for(self, textured: bool) -> _Batch:
        batch = self.batch
        if batch is None or batch.key != (self.tver, self.mver, textured):
            batch = self.new_batch(textured)
        return batch

    def flush(self):
        batch, self.batch = self.batch, None
        if batch is None:
            return
        try:
            # (triangle indices, pile, columns of given normals, columns of texcoords)
            parts = [(batch.tri, self.verts, None, None), (batch.trinormal, self.vnorms, slice(3, 6), None),
                     (batch.tritex, self.vtex, None, slice(3, 5)),
                     (batch.trinormaltex, self.vntex, slice(3, 6), slice(6, 8))]
            pos, nrm, uvs = [], [], []
            for indices, pile, normal_columns, uv_columns in parts:
                if not indices:
                    continue
                q = pile.array()[np.array(indices, dtype=np.int64).reshape(-1, 3)]  # (T, 3, pile width)
                p = q[..., :3]
                face = np.repeat(_unit(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), (0.0, 0.0, 1.0)), 3, axis=0)
                pos.append(p.reshape(-1, 3))
                nrm.append(face if normal_columns is None else _unit(q[..., normal_columns].reshape(-1, 3), face))
                if uv_columns is not None:
                    uvs.append(q[..., uv_columns].reshape(-1, 2))
            positions = np.concatenate(pos)
            normals = np.concatenate(nrm)
            texcoords = np.concatenate(uvs) if uvs else None
            mesh = Mesh(positions, normals, texcoords, indices=np.arange(len(positions), dtype=np.uint32),
                        name="triangles")
        except SceneError:
            raise
        except Exception as exc:
            raise self.error(f"tri: cannot build the triangles that start here: {exc}", batch.line) from exc
        self.nodes.append(Node(mesh=mesh, material=batch.material, matrix=batch.matrix))
        self.ngeometry += 1

    # commands -------------------------------------------------------------------------
    def _cmd_size(self, cmd, args):
        w, h = self.numbers(cmd, args, 2)
        if w != int(w) or h != int(h) or w <= 0 or h <= 0:
            raise self.error(f"size: width and height must be positive integers, got {_fmt((w, h))}")
        self.size = (int(w), int(h))

    def _cmd_output(self, cmd, args):
        if len(args) != 1:
            raise self.expect_error(cmd, len(args))
        self.output = args[0]
        self.hw3 = True

    def _cmd_maxdepth(self, cmd, args):
        self.maxdepth = self.count(cmd, args)
        self.hw3 = True

    def _cmd_camera(self, cmd, args):
        v = self.numbers(cmd, args, 10)
        eye, center, up, fovy = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9]), v[9]
        if not 0.0 < fovy < 180.0:
            raise self.error(f"degenerate camera: fovy must be between 0 and 180 degrees, got {fovy:g}")
        view = center - eye
        vn = float(np.linalg.norm(view))
        if vn == 0.0:
            raise self.error(f"degenerate camera: eye and center are the same point ({_fmt(eye)})")
        un = float(np.linalg.norm(up))
        if un == 0.0:
            raise self.error("degenerate camera: the up vector is zero")
        if not (math.isfinite(vn) and math.isfinite(un)):
            raise self.error("degenerate camera: coordinates too large")
        if np.linalg.norm(np.cross(view / vn, up / un)) < 1e-12:
            raise self.error(f"degenerate camera: the up vector ({_fmt(up)}) is parallel to the viewing direction")
        try:
            camera = Camera.perspective(fovy, aspect=None, near=HW2_NEAR, far=HW2_FAR).look_at(eye, center, up)
        except ValueError as exc:
            raise self.error(f"degenerate camera: {exc}") from None
        if not np.all(np.isfinite(camera.view)):
            raise self.error("degenerate camera: the view matrix is not finite (coordinates too large?)")
        self.camera = camera

    def _cmd_translate(self, cmd, args):
        x, y, z = self.numbers(cmd, args, 3)
        self.transformed(cmd, transforms.translate(x, y, z))

    def _cmd_rotate(self, cmd, args):
        x, y, z, deg = self.numbers(cmd, args, 4)
        n = math.sqrt(x * x + y * y + z * z)
        if n == 0.0:
            raise self.error("rotate: the axis must not be the zero vector (rotate x y z degrees)")
        if not math.isfinite(n):  # huge axis: normalize first
            m = max(abs(x), abs(y), abs(z))
            x, y, z = x / m, y / m, z / m
        self.transformed(cmd, transforms.rotate((x, y, z), deg))

    def _cmd_scale(self, cmd, args):
        x, y, z = self.numbers(cmd, args, 3)
        if x == 0 or y == 0 or z == 0:
            raise self.error(f"scale: a zero factor flattens everything to nothing, got {_fmt((x, y, z))}")
        self.transformed(cmd, transforms.scale(x, y, z))

    def _cmd_pushTransform(self, cmd, args):
        self.no_args(cmd, args)
        self.stack.push()

    def _cmd_popTransform(self, cmd, args):
        self.no_args(cmd, args)
        if self.stack.depth == 1:
            raise self.error("popTransform without a matching pushTransform: the transform stack is empty")
        self.stack.pop()
        self.tver += 1

    def _cmd_ambient(self, cmd, args):
        self.set_mat(cmd, self.colour(cmd, args))

    _cmd_diffuse = _cmd_specular = _cmd_emission = _cmd_ambient

    def _cmd_background(self, cmd, args):
        self.background = self.colour(cmd, args)

    def _cmd_shininess(self, cmd, args):
        (s,) = self.numbers(cmd, args, 1)
        if s < 0:
            raise self.error(f"shininess: must be >= 0, got {s:g}")
        self.set_mat(cmd, s)

    def _cmd_roughness(self, cmd, args):
        (r,) = self.numbers(cmd, args, 1)
        if not 0.0 < r <= 1.0:
            raise self.error(f"roughness: must be in (0, 1], got {r:g}")
        self.set_mat(cmd, r)

    def _cmd_shading(self, cmd, args, choices=SHADINGS):
        if len(args) != 1:
            raise self.expect_error(cmd, len(args))
        if args[0] not in choices:
            raise self.error(f"{cmd}: expects one of {', '.join(choices)}, got {_short(args[0])}")
        self.set_mat(cmd, args[0])

    def _cmd_illumination(self, cmd, args):
        self._cmd_shading(cmd, args, ILLUMINATIONS)

    def _cmd_light(self, cmd, args):
        x, y, z, w, r, g, b, _a = self.numbers(cmd, args, 8)
        if min(r, g, b) < 0:
            raise self.error(f"light: colour components must not be negative, got {_fmt((r, g, b))}")
        self.hw2 = True
        if w == 0:
            if x == 0 and y == 0 and z == 0:
                raise self.error("light: a directional light (w = 0) needs a non-zero direction")
            light = DirectionalLight(direction=(x, y, z), color=(r, g, b))
        else:
            pos = (x / w, y / w, z / w)
            if not all(map(math.isfinite, pos)):
                raise self.error(f"light: position {_fmt((x, y, z))} / w = {w:g} is too large")
            light = PointLight(position=pos, color=(r, g, b), attenuation=(1.0, 0.0, 0.0))
        self.add_light(cmd, light)

    def _cmd_directional(self, cmd, args):
        x, y, z, r, g, b = self.numbers(cmd, args, 6)
        self.hw3 = True
        if x == 0 and y == 0 and z == 0:
            raise self.error("directional: the direction must not be the zero vector")
        if min(r, g, b) < 0:
            raise self.error(f"directional: colour components must not be negative, got {_fmt((r, g, b))}")
        self.add_light(cmd, DirectionalLight(direction=(x, y, z), color=(r, g, b)))

    def _cmd_point(self, cmd, args):
        x, y, z, r, g, b = self.numbers(cmd, args, 6)
        self.hw3 = True
        if min(r, g, b) < 0:
            raise self.error(f"point: colour components must not be negative, got {_fmt((r, g, b))}")
        self.add_light(cmd, PointLight(position=(x, y, z), color=(r, g, b), attenuation=self.attenuation))

    def _cmd_spot(self, cmd, args):
        x, y, z, dx, dy, dz, cutoff, exponent, r, g, b = self.numbers(cmd, args, 11)
        if dx == 0 and dy == 0 and dz == 0:
            raise self.error("spot: the direction must not be the zero vector")
        if not (0 <= cutoff <= 90 or cutoff == 180):
            raise self.error(f"spot: cutoff must be between 0 and 90 degrees (or 180), got {cutoff:g}")
        if not 0 <= exponent <= 128:
            raise self.error(f"spot: exponent must be between 0 and 128, got {exponent:g}")
        if min(r, g, b) < 0:
            raise self.error(f"spot: colour components must not be negative, got {_fmt((r, g, b))}")
        self.add_light(cmd, SpotLight(position=(x, y, z), direction=(dx, dy, dz), cutoff=cutoff, exponent=exponent,
                                      color=(r, g, b), attenuation=self.attenuation))

    def _cmd_attenuation(self, cmd, args):
        kc, kl, kq = self.numbers(cmd, args, 3)
        self.hw3 = True
        if min(kc, kl, kq) < 0 or (kc == 0 and kl == 0 and kq == 0):
            raise self.error("attenuation: constant, linear and quadratic terms must be non-negative "
                             f"and not all zero, got {_fmt((kc, kl, kq))}")
        self.attenuation = (kc, kl, kq)

    def _cmd_sphere(self, cmd, args):
        vals = self.numbers(cmd, args, 1, 4)
        from ...scene import shapes

        r = self.positive(cmd, "radius", vals[-1])
        if len(vals) == 1:
            self.hw2 = True
            mesh = self.cached_mesh(("sphere", r), lambda: shapes.sphere(r, 20, 20))
            self.add_mesh(mesh, self.stack.top)
        else:
            self.hw3 = True
            x, y, z = vals[:3]
            mesh = self.cached_mesh(("sphere-hw3", r), lambda: shapes.sphere(r, 64, 32))
            matrix = self.stack.top @ transforms.translate(x, y, z)
            if not np.all(np.isfinite(matrix)):
                raise self.error("sphere: the centre is too far away (the transform overflowed)")
            self.add_mesh(mesh, matrix)

    def _cmd_teapot(self, cmd, args):
        (s,) = self.numbers(cmd, args, 1)
        s = self.positive(cmd, "size", s)
        self.hw2 = True
        from ...scene import shapes

        try:
            mesh = self.cached_mesh(("teapot", s), lambda: shapes.teapot(s))
        except ImportError as exc:
            raise self.error(f"teapot: the teapot geometry is not available ({exc})") from None
        self.add_mesh(mesh, self.stack.top)

    def _cmd_cube(self, cmd, args):
        (s,) = self.numbers(cmd, args, 1)
        s = self.positive(cmd, "size", s)
        self.hw2 = True
        from ...scene import shapes

        self.add_mesh(self.cached_mesh(("cube", s), lambda: shapes.cube(s)), self.stack.top)

    def _cmd_maxverts(self, cmd, args):
        self.maxverts = (self.count(cmd, args), self.lineno)
        self.hw3 = True

    def _cmd_maxvertnorms(self, cmd, args):
        self.maxvertnorms = (self.count(cmd, args), self.lineno)
        self.hw3 = True

    def _cmd_vertex(self, cmd, args):
        vals = self.numbers(cmd, args, 3)
        self.check_coords(cmd, args, vals)
        if self.maxverts is not None and len(self.verts) >= self.maxverts[0]:
            raise self.error(f"vertex: more vertices than maxverts {self.maxverts[0]} (line {self.maxverts[1]}) allows")
        self.verts.flat.extend(vals)
        self.hw3 = True

    def _cmd_vertexnormal(self, cmd, args):
        vals = self.numbers(cmd, args, 6)
        self.check_coords(cmd, args, vals)
        if self.maxvertnorms is not None and len(self.vnorms) >= self.maxvertnorms[0]:
            raise self.error(f"vertexnormal: more vertexnormals than maxvertnorms {self.maxvertnorms[0]} "
                             f"(line {self.maxvertnorms[1]}) allows")
        self.vnorms.flat.extend(vals)
        self.hw3 = True

    def _cmd_tri(self, cmd, args):
        self._triangle(cmd, args, self.verts, "vertex", "tri")
        self.hw3 = True

    def _cmd_trinormal(self, cmd, args):
        self._triangle(cmd, args, self.vnorms, "vertexnormal", "trinormal")
        self.hw3 = True

    def _cmd_vertextex(self, cmd, args):
        vals = self.numbers(cmd, args, 5)
        self.check_coords(cmd, args, vals)
        self.vtex.flat.extend(vals)

    def _cmd_vertexnormaltex(self, cmd, args):
        vals = self.numbers(cmd, args, 8)
        self.check_coords(cmd, args, vals)
        self.vntex.flat.extend(vals)

    def _cmd_tritex(self, cmd, args):
        self._triangle(cmd, args, self.vtex, "vertextex", "tritex")

    def _cmd_trinormaltex(self, cmd, args):
        self._triangle(cmd, args, self.vntex, "vertexnormaltex", "trinormaltex")

    def _triangle(self, cmd, args, pile, pile_name, slot):
        """A tri/trinormal/tritex/trinormaltex line: three indices into ``pile``,
        added to the current batch (batches with texture coordinates are separate)."""
        if len(args) != 3:
            raise self.expect_error(cmd, len(args))
        idx = self.indices(cmd, args)
        n = len(pile)
        if not all(0 <= i < n for i in idx):
            self.index_error(cmd, idx, n, pile_name)
        getattr(self.batch_for(textured=slot in ("tritex", "trinormaltex")), slot).extend(idx)

    def _cmd_texscale(self, cmd, args):
        su, sv = self.numbers(cmd, args, 2)
        if su == 0 or sv == 0:
            raise self.error(f"texscale: repeats must not be zero, got {_fmt((su, sv))}")
        self.set_mat("uv_scale", (su, sv))

    def _cmd_texture(self, cmd, args):
        if len(args) == 1 and args[0] == "none":
            self.set_mat("texture", None)
            return
        name = self.rest_of_line(cmd)
        filter_word = "trilinear"
        parts = name.rsplit(None, 1)
        if len(parts) == 2 and parts[1] in TEXTURE_FILTERS:
            name, filter_word = parts[0].strip(), parts[1]
        if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
            name = name[1:-1]
        if not name:
            raise self.expect_error(cmd, 0)
        resolved = self.resolve_path(name)
        key = (str(resolved), filter_word)
        texture = self._texture_cache.get(key)
        if texture is None:
            from ...scene.texture import Texture, TextureError

            try:
                texture = Texture(resolved, filter=TEXTURE_FILTERS[filter_word])
            except TextureError as exc:
                raise self.error(f"texture: {exc}") from None
            self._texture_cache[key] = texture
        self.set_mat("texture", texture)

    def rest_of_line(self, cmd: str) -> str:
        """The text after the command word, without a trailing comment: a path may
        contain spaces."""
        raw = self.raw
        m = _COMMENT.search(raw, raw.index(cmd) + len(cmd))
        if m is not None:
            raw = raw[: m.start()]
        return raw.strip()[len(cmd):].strip()

    def resolve_path(self, name: str) -> Path:
        resolved = Path(name).expanduser()
        if not resolved.is_absolute():
            resolved = self.base_dir / resolved
        return Path(os.path.abspath(resolved))

    def _cmd_mesh(self, cmd, args):
        name = self.rest_of_line(cmd)
        if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
            name = name[1:-1]
        if not name:
            raise self.expect_error(cmd, 0)
        resolved = self.resolve_path(name)
        if not resolved.is_file():
            what = ("is a directory, not a mesh file" if resolved.is_dir()
                    else "not a regular file" if resolved.exists() else "file not found")
            raise self.error(f"mesh: {what}: {resolved}")
        try:
            mesh = self.cached_mesh(("mesh", str(resolved)), lambda: _load_mesh(resolved))
            image = getattr(mesh, "base_color_image", None)
            if image is not None and mesh.texcoords is not None:
                # the file's own base-colour image, on the current material
                key = ("mesh-texture", str(resolved))
                texture = self._texture_cache.get(key)
                if texture is None:
                    from ...scene.texture import Texture

                    texture = self._texture_cache[key] = Texture(image, srgb=True, name=resolved.name)
                self.add_mesh(mesh, self.stack.top, self.material(texture=texture))
                return
        except SceneError as exc:
            raise self.error(f"mesh: {exc.message}: {resolved}") from None
        except Exception as exc:
            raise self.error(f"mesh: cannot read {resolved}: {type(exc).__name__}: {exc}") from None
        self.add_mesh(mesh, self.stack.top)


def _unit(v: np.ndarray, fallback) -> np.ndarray:
    """Rows of ``v`` normalized; rows of zero (or non-finite) length replaced by ``fallback``."""
    length = np.linalg.norm(v, axis=1)
    ok = np.isfinite(length) & (length > 0)
    out = np.empty_like(v)
    out[:] = fallback
    out[ok] = v[ok] / length[ok, None]
    return out


def _load_mesh(path: Path) -> Mesh:
    """An OBJ/PLY/STL/glTF file as one renderer Mesh (a file's several parts are
    merged, placed by the file's own node transforms)."""
    import trimesh

    loaded = trimesh.load(str(path))
    parts = []
    if isinstance(loaded, trimesh.Trimesh):
        parts.append(loaded)
    elif isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, geom_name = loaded.graph[node]
            geom = loaded.geometry.get(geom_name)
            if isinstance(geom, trimesh.Trimesh):
                g = geom.copy()
                g.apply_transform(transform)
                parts.append(g)
    parts = [p for p in parts if len(p.faces) and len(p.vertices)]
    if not parts:
        raise SceneError("the file has no triangles")
    positions, normals, uvs, indices = [], [], [], []
    offset = 0
    for p in parts:
        positions.append(np.asarray(p.vertices, dtype=np.float64))
        normals.append(np.asarray(p.vertex_normals, dtype=np.float64))  # the file's, if it has them
        uv = getattr(p.visual, "uv", None)
        uvs.append(None if uv is None or np.shape(uv) != (len(p.vertices), 2) else np.asarray(uv, np.float64))
        indices.append(np.asarray(p.faces, dtype=np.int64) + offset)
        offset += len(p.vertices)
    texcoords = np.concatenate(uvs) if all(u is not None for u in uvs) else None
    mesh = Mesh(np.concatenate(positions), _unit(np.concatenate(normals), (0.0, 0.0, 1.0)), texcoords,
                indices=np.concatenate(indices), name=path.stem)
    mesh.base_color_image = _base_color_image(parts[0])
    return mesh


def _base_color_image(part) -> np.ndarray | None:
    """The base-colour image of a trimesh part (OBJ map_Kd, glTF baseColorTexture)."""
    material = getattr(part.visual, "material", None)
    image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)
    if image is None:
        return None
    try:
        return np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    except Exception:
        return None
