"""The scene-file commands: one handler each, and the :data:`COMMANDS` table.

Each entry of :data:`COMMANDS` names a command's handler, the checker of its
arguments (from :mod:`.tokens`) and what it expects, in the words of the
``"<cmd> expects <what>, got N"`` messages. The reader calls
``handler(state, line, checked)``: the :class:`~.state.State` to change, the
:class:`~.tokens.Line` (for messages) and what the checker returned. Adding a
scene-file command means adding one entry to :data:`COMMANDS` (and its handler
here, unless an existing one fits).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ...errors import (ArgumentError, BudgetError, FileAccessError, SceneBudgetError, SceneError, ShaderError,
                       TextureError)
from ...io.files import check_relative_name
from ...io.images import read_image
from ...math import transforms
from ...scene import shapes
from ...scene.camera import Camera
from ...scene.environment import Environment
from ...scene.light import MAX_LIGHTS, DirectionalLight, PointLight, SpotLight
from ...scene.budgets import raise_hint
from ...scene.graph import Node
from ...scene.material import ILLUMINATIONS, SHADINGS, Material
from ...scene.mesh import MAX_TESSELLATION, drawn_triangles
from ...scene.program import Program
from ...scene.texture import Texture
from ..meshes import load
from .state import HW2_FAR, HW2_NEAR, TRIANGLES, State
from .tokens import (Line, colour, colour_alpha, coordinates, count, fmt, index_list, indices, name_and_numbers,
                     no_arguments, numbers, parse_number, rest_of_line, split_words, unquote, word)

ENVIRONMENT_FACTOR = 8  # bytes an environment's prefiltering holds per decoded byte (float64 RGB)
_LAST_WORD = re.compile(r"(.+?)[ \t]+([^ \t]+)")  # a path (spaces allowed), then a last word
# The scene file's filter words and the Texture filters they stand for.
TEXTURE_FILTERS = {"nearest": "nearest", "linear": "linear", "mipmap": "nearest-mipmap", "trilinear": "trilinear",
                   "anisotropic": "anisotropic"}
# The plural of a pile's name, in messages.
_PLURALS = {"vertex": "vertices", "vertexnormal": "vertexnormals", "vertextex": "vertextex entries",
            "vertexnormaltex": "vertexnormaltex entries"}


# the image and the camera ---------------------------------------------------------------
def size(state: State, line: Line, wh):
    w, h = wh
    if w != int(w) or h != int(h) or w <= 0 or h <= 0:
        raise line.error(f"size: width and height must be positive integers, got {fmt((w, h))}")
    state.size = (int(w), int(h))
    state.origins["size"] = (line.path, line.number)


def output(state: State, line: Line, name: str):
    """The image's name, relative to the output folder (never absolute, never ``..``)."""
    problem = check_relative_name(name)
    if problem is not None:
        raise line.error(f"output: {problem}")
    state.output = name
    state.origins["output"] = (line.path, line.number)


MAX_MAXDEPTH = 256  # reflections a ray tracer follows per pixel: each is a traversal of the whole scene


def maxdepth(state: State, line: Line, depth: int):
    if depth > MAX_MAXDEPTH:
        raise line.error(f"maxdepth: at most {MAX_MAXDEPTH} reflections are followed, got {depth}")
    state.maxdepth = depth


def camera(state: State, line: Line, v):
    eye, center, up, fovy = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9]), v[9]
    if not 0.0 < fovy < 180.0:
        raise line.error(f"degenerate camera: fovy must be between 0 and 180 degrees, got {fovy:g}")
    view = center - eye
    vn = float(np.linalg.norm(view))
    if vn == 0.0:
        raise line.error(f"degenerate camera: eye and center are the same point ({fmt(eye)})")
    un = float(np.linalg.norm(up))
    if un == 0.0:
        raise line.error("degenerate camera: the up vector is zero")
    if not (math.isfinite(vn) and math.isfinite(un)):
        raise line.error("degenerate camera: coordinates too large")
    if np.linalg.norm(np.cross(view / vn, up / un)) < 1e-12:
        raise line.error(f"degenerate camera: the up vector ({fmt(up)}) is parallel to the viewing direction")
    try:
        cam = Camera.perspective(fovy, aspect=None, near=HW2_NEAR, far=HW2_FAR).look_at(eye, center, up)
    except ValueError as exc:
        raise line.error(f"degenerate camera: {exc}") from None
    if not np.all(np.isfinite(cam.view)):
        raise line.error("degenerate camera: the view matrix is not finite (coordinates too large?)")
    state.camera = cam


def background(state: State, line: Line, rgb):
    state.background = rgb


def shadows(state: State, line: Line, on_off: str):
    state.shadows = on_off == "on"


def environment(state: State, line: Line, rest: str):
    """environment PATH [intensity], or environment none: the image-based ambient
    light of PbrMaterial surfaces, and the background."""
    if rest == "none":
        state.environment = None
        return
    intensity = 1.0
    m = _LAST_WORD.fullmatch(rest)
    if m is not None and parse_number(m.group(2)) is not None:
        intensity, rest = parse_number(m.group(2)), m.group(1)
        if not math.isfinite(intensity) or intensity < 0:
            raise line.error(f"environment: intensity must be a non-negative number, got {m.group(2)}")
    name = unquote(rest)
    if not name:
        raise line.expect_error(0)
    resolved = state.resolve(name)
    budgets = state.budgets

    def decode():
        # read once (confined, bounded) and counted against the texture budget before it
        # is decoded: as the float64 RGB it is prefiltered from, 8 bytes per decoded byte
        return read_image(resolved, "environment image", max_file_bytes=budgets.max_asset_bytes,
                          policy=state.policy, hint=raise_hint("max_asset_bytes"),
                          reserve=lambda n: state.reserve_texture_bytes(
                              line, ENVIRONMENT_FACTOR * n, f"{name} (as the floats an environment is made from)"))[0]

    try:
        image = state.cached(("environment-image", str(resolved)), decode)
        state.environment = state.cached(("environment", str(resolved), intensity),
                                         lambda: Environment(image, intensity=intensity, name=resolved.name))
    except TextureError as exc:
        raise line.error(f"environment: {exc}") from None


# transforms ---------------------------------------------------------------------------
def translate(state: State, line: Line, xyz):
    state.transform(line, transforms.translate(*xyz))


def rotate(state: State, line: Line, v):
    x, y, z, deg = v
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        raise line.error("rotate: the axis must not be the zero vector (rotate x y z degrees)")
    if not math.isfinite(n):  # huge axis: normalize first
        m = max(abs(x), abs(y), abs(z))
        x, y, z = x / m, y / m, z / m
    state.transform(line, transforms.rotate((x, y, z), deg))


def scale(state: State, line: Line, xyz):
    if 0 in xyz:
        raise line.error(f"scale: a zero factor flattens everything to nothing, got {fmt(xyz)}")
    state.transform(line, transforms.scale(*xyz))


def push_transform(state: State, line: Line, _):
    state.stack.push()


def pop_transform(state: State, line: Line, _):
    if state.stack.depth == 1:
        raise line.error("popTransform without a matching pushTransform: the transform stack is empty")
    state.pop()


# materials ----------------------------------------------------------------------------
def material_field(state: State, line: Line, value):
    """ambient, diffuse, specular, emission, shading, illumination: the material
    field of the command's name."""
    state.set_material(line.cmd, value)


DOUBLE_SIDED = {"on": True, "off": False, "auto": None}


def double_sided(state: State, line: Line, value: str):
    """doublesided on|off|auto: draw both sides always, never, or where the mesh is
    open (back faces of closed meshes are culled)."""
    state.set_material("double_sided", DOUBLE_SIDED[value])


def shininess(state: State, line: Line, v):
    (s,) = v
    if s < 0:
        raise line.error(f"shininess: must be >= 0, got {s:g}")
    state.set_material("shininess", s)


def roughness(state: State, line: Line, v):
    (r,) = v
    if not 0.0 < r <= 1.0:
        raise line.error(f"roughness: must be in (0, 1], got {r:g}")
    state.set_material("roughness", r)


def texscale(state: State, line: Line, v):
    su, sv = v
    if su == 0 or sv == 0:
        raise line.error(f"texscale: repeats must not be zero, got {fmt((su, sv))}")
    state.set_material("uv_scale", (su, sv))




def texture(state: State, line: Line, name: str):
    """An image file as the texture of the current material; each file is read and
    decoded once (counted once against the texture budget) whatever filters use it."""
    if name == "none":
        state.set_material("texture", None)
        return
    filter_word = "trilinear"
    m = _LAST_WORD.fullmatch(name)
    if m is not None and m.group(2) in TEXTURE_FILTERS:
        name, filter_word = m.group(1), m.group(2)
    name = unquote(name)
    if not name:
        raise line.expect_error(0)
    resolved = state.resolve(name)
    budgets = state.budgets

    def decode():
        return read_image(resolved, "texture image", max_file_bytes=budgets.max_asset_bytes, policy=state.policy,
                          reserve=lambda n: state.reserve_texture_bytes(line, n, name),
                          hint=raise_hint("max_asset_bytes"))

    try:
        image, srgb = state.cached(("texture-image", str(resolved)), decode)
        made = state.cached(("texture", str(resolved), filter_word),
                            lambda: Texture(image, filter=TEXTURE_FILTERS[filter_word], srgb=srgb, name=resolved.name,
                                            origin=f"{line.path}:{line.number}"))
    except TextureError as exc:
        raise line.error(f"texture: {exc}") from None
    made.path = resolved
    state.set_material("texture", made)


def shader(state: State, line: Line, text: str):
    """shader FILE [FILE ...]: a user program of these GLSL files (their stages from
    their suffixes; paths relative to the scene file) for the objects that follow;
    shader none: ours again. The files and their includes are read here, confined
    and bounded as every file the scene names."""
    if text == "none":
        state.set_material("shader", None)
        return
    names = [unquote(n) for n in split_words(text)]
    if not names:
        raise line.expect_error(0)
    paths = [state.resolve(n) for n in names]
    try:  # the files and their includes are read now, under the file's read policy and budgets
        program = state.cached(("shader", *map(str, paths)),
                               lambda: Program.from_files(*paths, policy=state.policy, budgets=state.budgets))
    except BudgetError as exc:
        raise line.budget_error(str(exc)) from None
    except (ArgumentError, FileAccessError, ShaderError) as exc:
        raise line.error(f"shader: {exc}") from None
    state.set_material("shader", program)


def uniform(state: State, line: Line, value):
    """uniform NAME v1 [v2 v3 v4]: a uniform of the current shader, for the objects
    that follow (a copy of the program with it set; earlier objects keep theirs)."""
    name, numbers_ = value
    program = state.mat["shader"]
    if program is None:
        raise line.error("uniform: no shader is set: a `shader FILE ...` line must come first")
    if len(numbers_) in (9, 16):
        size = 3 if len(numbers_) == 9 else 4
        numbers_ = np.array(numbers_).reshape(size, size)
    elif len(numbers_) == 1:
        numbers_ = numbers_[0]
    try:
        state.set_material("shader", program.copy(**{name: numbers_}))
    except ArgumentError as exc:
        raise line.error(f"uniform: {exc}") from None


def edges(state: State, line: Line, v):
    """edges r g b [width]: draw the triangles' edges over the surfaces that follow;
    edges off: don't."""
    if v == ["off"]:
        state.set_material("edges", None)
        return
    if len(v) not in (3, 4):
        raise line.expect_error()
    values = line.floats(v)
    line.check_colour(values[:3])
    if len(values) == 4:
        if not 0 < values[3] <= 64:
            raise line.error(f"edges: the width must be in (0, 64] pixels, got {values[3]:g}")
        state.set_material("edge_width", values[3])
    state.set_material("edges", tuple(values[:3]))


def face_normals(state: State, line: Line, value: str):
    state.set_material("face_normals", value == "on")


def tessellation(state: State, line: Line, value: str):
    """tessellation auto|N|off: how the teapots and patches that follow are
    tessellated: on the GPU by their size on screen, on the GPU at level N, or on
    the CPU (the default)."""
    if value in ("auto", "off"):
        state.tessellation = "cpu" if value == "off" else "auto"
        return
    level = parse_number(value)
    if level is None:
        level = math.nan
    if not math.isfinite(level) or level != int(level) or not 1 <= level <= MAX_TESSELLATION:
        raise line.error(f"tessellation expects auto, off or a level 1..{MAX_TESSELLATION}, got {value!r}")
    state.tessellation = int(level)


def patch(state: State, line: Line, idx):
    """patch i0 ... i15: a bicubic Bezier patch of 16 vertices of the vertex pile, row
    by row (i % 4 along u), tessellated as the tessellation line says."""
    n = len(state.piles["vertex"])
    bad = next((i for i in idx if not 0 <= i < n), None)
    if bad is not None:
        valid = f"valid indices are 0..{n - 1}" if n else "no vertex has been defined yet"
        raise line.error(f"patch: index {bad} is out of range: the vertex pile has {n} "
                         f"{'vertex' if n == 1 else 'vertices'} ({valid})")
    state.patch_batch_for(line).indices.extend(idx)


# lights -------------------------------------------------------------------------------
def light(state: State, line: Line, v):
    """HW2's light: w = 0 a directional light, else a point light at (x, y, z) / w."""
    x, y, z, w, r, g, b, _a = v
    line.check_colour((r, g, b))
    if w == 0:
        if x == 0 and y == 0 and z == 0:
            raise line.error("light: a directional light (w = 0) needs a non-zero direction")
        lamp = DirectionalLight(direction=(x, y, z), color=(r, g, b))
    else:
        pos = (x / w, y / w, z / w)
        if not all(map(math.isfinite, pos)):
            raise line.error(f"light: position {fmt((x, y, z))} / w = {w:g} is too large")
        lamp = PointLight(position=pos, color=(r, g, b), attenuation=(1.0, 0.0, 0.0))
    state.add_light(line, lamp)


def directional(state: State, line: Line, v):
    x, y, z, r, g, b = v
    if x == 0 and y == 0 and z == 0:
        raise line.error("directional: the direction must not be the zero vector")
    line.check_colour((r, g, b))
    state.add_light(line, DirectionalLight(direction=(x, y, z), color=(r, g, b)))


def point(state: State, line: Line, v):
    x, y, z, r, g, b = v
    line.check_colour((r, g, b))
    state.add_light(line, PointLight(position=(x, y, z), color=(r, g, b), attenuation=state.attenuation))


def spot(state: State, line: Line, v):
    x, y, z, dx, dy, dz, cutoff, exponent, r, g, b = v
    if dx == 0 and dy == 0 and dz == 0:
        raise line.error("spot: the direction must not be the zero vector")
    if not (0 <= cutoff <= 90 or cutoff == 180):
        raise line.error(f"spot: cutoff must be between 0 and 90 degrees (or 180), got {cutoff:g}")
    if not 0 <= exponent <= 128:
        raise line.error(f"spot: exponent must be between 0 and 128, got {exponent:g}")
    line.check_colour((r, g, b))
    state.add_light(line, SpotLight(position=(x, y, z), direction=(dx, dy, dz), cutoff=cutoff, exponent=exponent,
                                    color=(r, g, b), attenuation=state.attenuation))


def attenuation(state: State, line: Line, k):
    if min(k) < 0 or not any(k):
        raise line.error("attenuation: constant, linear and quadratic terms must be non-negative "
                         f"and not all zero, got {fmt(k)}")
    state.attenuation = tuple(k)


# shapes and meshes --------------------------------------------------------------------
_SHAPE_ELEMENTS: dict[tuple, tuple] = {}  # (mode, elements, tessellation) of each shape, whatever its size


def _shape(state: State, line: Line, key: tuple, build):
    """A built-in shape (made once per key), counted against the triangle budget
    before it is built, as it is drawn (a teapot the GPU tessellates at its level,
    a user's geometry stage's amplification)."""
    kind = (key[0], *key[2:])  # the shape and its tessellation, whatever its size
    shape = _SHAPE_ELEMENTS.get(kind)
    if shape is None:
        mesh = state.cached(key, build)
        shape = _SHAPE_ELEMENTS[kind] = (mesh.mode, mesh.element_count, mesh.tessellation)
    state.reserve_triangles(line, drawn_triangles(*shape, state.mat["shader"]))
    return state.cached(key, build)


def sphere(state: State, line: Line, v):
    """HW2's ``sphere r`` at the origin, or HW3's ``sphere x y z r``."""
    r = line.positive("radius", v[-1])
    if len(v) == 1:
        state.dialects.add("hw2")
        state.add_mesh(_shape(state, line, ("sphere", r), lambda: shapes.sphere(r, 20, 20)), state.stack.top,
                       line=line)
        return
    state.dialects.add("hw3")
    matrix = state.stack.top @ transforms.translate(*v[:3])
    if not np.all(np.isfinite(matrix)):
        raise line.error("sphere: the centre is too far away (the transform overflowed)")
    mesh = _shape(state, line, ("sphere-hw3", r), lambda: shapes.sphere(r, 64, 32))
    state.add_mesh(mesh, matrix, line=line)


def teapot(state: State, line: Line, v):
    s = line.positive("size", v[0])
    level = state.tessellation
    try:
        mesh = _shape(state, line, ("teapot", s, level), lambda: shapes.teapot(s, tessellation=level))
    except ImportError as exc:
        raise line.error(f"teapot: the teapot geometry is not available ({exc})") from None
    state.add_mesh(mesh, state.stack.top, line=line)


def cube(state: State, line: Line, v):
    s = line.positive("size", v[0])
    state.add_mesh(_shape(state, line, ("cube", s), lambda: shapes.cube(s)), state.stack.top, line=line)


def mesh(state: State, line: Line, name: str):
    """A model file (:func:`renderer.load`) with the current transform: every part
    keeps its own place and material; parts with none take the current material."""
    name = unquote(name)
    if not name:
        raise line.expect_error(0)
    resolved = state.resolve(name)
    budgets = state.budgets
    try:
        loaded = state.cached(("mesh", str(resolved)),
                              lambda: load(resolved, _NO_MATERIAL, policy=state.policy,
                                           max_bytes=budgets.max_asset_bytes, max_depth=budgets.max_node_depth,
                                           reserve_image=lambda n: state.reserve_texture_bytes(line, n, name),
                                           check_triangles=lambda n: state.check_triangles(line, n),
                                           max_triangles=budgets.max_triangles))
    except SceneBudgetError:  # already at this line (its images' bytes)
        raise
    except BudgetError as exc:
        raise line.budget_error(f"{exc}: {resolved}") from None
    except FileAccessError as exc:
        raise line.error(f"mesh: {exc}") from None
    except SceneError as exc:
        raise line.error(f"mesh: {exc.message}: {resolved}") from None
    except Exception as exc:
        raise line.error(f"mesh: cannot read {resolved}: {type(exc).__name__}: {exc}") from None
    state.reserve_triangles(line, _triangles(loaded, state.mat["shader"]))
    lights = _lights(loaded)
    if lights and state.nlights + lights > MAX_LIGHTS:
        raise line.error(f"mesh: too many lights: the file brings {lights}, which would make {state.nlights + lights}"
                         f" with the scene's; at most {MAX_LIGHTS} are supported")
    state.nlights += lights
    state.add_node(_instance(loaded, state), state.stack.top)


def _lights(node: Node) -> int:
    """The lights of a loaded subtree (glTF's KHR_lights_punctual nodes)."""
    count, stack = 0, [node]
    while stack:
        n = stack.pop()
        count += n.light is not None
        stack.extend(n.children)
    return count


def _triangles(node: Node, program=None) -> int:
    """The triangles of a loaded subtree (every part, every instance), as drawn
    (parts without a material of their own with the current ``program``), for the
    triangle budget."""
    count, stack = 0, [node]
    while stack:
        n = stack.pop()
        if n.mesh is not None:
            count += n.mesh.drawn_triangles(program if n.material is _NO_MATERIAL else None)
        stack.extend(n.children)
    return count


_NO_MATERIAL = Material(name="(the scene file's current material)")


def _instance(node: Node, state: State) -> Node:
    """A copy of a loaded subtree (sharing its meshes) whose parts without a
    material of their own get the current material, and whose own materials take
    the current lighting state: ``ambient`` (for a PbrMaterial, its ambient light),
    and for course materials (OBJ's MTL) ``shading``, ``illumination`` and
    ``roughness``; each adapted material is made once per state."""
    m = node.material
    if m is _NO_MATERIAL:
        m = state.material()
    elif m is not None:
        keys = ("ambient", "shading", "illumination", "roughness") if isinstance(m, Material) else ("ambient",)
        lighting = {k: state.mat[k] for k in keys}
        m = state.cached(("mesh-material", id(m), *lighting.values()), lambda: dataclasses.replace(m, **lighting))
    copy = Node(mesh=node.mesh, material=m, matrix=node.matrix, name=node.name, light=node.light,
                camera=node.camera)  # a model file's lights and cameras are the scene's too
    for child in node.children:
        copy.add(_instance(child, state))
    return copy


# HW3 vertices and triangles -----------------------------------------------------------
def max_vertices(state: State, line: Line, n: int):
    """maxverts, maxvertnorms: the most rows of the vertex or vertexnormal pile."""
    pile = "vertex" if line.cmd == "maxverts" else "vertexnormal"
    state.piles[pile].limit = (n, line.number, line.cmd)


def vertex(state: State, line: Line, values):
    """vertex, vertexnormal, vertextex, vertexnormaltex: a row of the pile of the
    command's name."""
    pile = state.piles[line.cmd]
    if pile.limit is not None and len(pile) >= pile.limit[0]:
        most, number, limit_cmd = pile.limit
        raise line.error(f"{line.cmd}: more {_PLURALS[line.cmd]} than {limit_cmd} {most} (line {number}) allows")
    pile.flat.extend(values)


def triangle(state: State, line: Line, idx):
    """tri, trinormal, tritex, trinormaltex: three indices into the command's pile
    (:data:`~.state.TRIANGLES`), added to the current batch."""
    pile_name, _normals, uv_columns = TRIANGLES[line.cmd]
    n = len(state.piles[pile_name])
    if min(idx) < 0 or max(idx) >= n:
        bad = next(i for i in idx if not 0 <= i < n)
        noun = pile_name if n == 1 else _PLURALS[pile_name]
        valid = f"valid indices are 0..{n - 1}" if n else f"no {pile_name} has been defined yet"
        raise line.error(f"{line.cmd}: index {bad} is out of range: the {pile_name} pile has {n} {noun} ({valid})")
    state.batch_for(line, textured=uv_columns is not None).triangles[line.cmd].extend(idx)


class Command(NamedTuple):
    """A table entry: ``run(state, line, check(line))`` does the command; a file
    with it is in ``dialect`` ("hw2" or "hw3") if only that dialect has it."""

    run: Callable[[State, Line, Any], None]
    check: Callable[[Line], Any]
    expects: str
    dialect: str | None = None


_RGB = "3 or 4 numbers (r g b, optional alpha)"

#: Every scene-file command, by name.
COMMANDS: dict[str, Command] = {
    "size": Command(size, numbers(2), "2 numbers (width height, in pixels)"),
    "camera": Command(camera, numbers(10), "10 numbers (eye x y z, center x y z, up x y z, fovy in degrees)"),
    "translate": Command(translate, numbers(3), "3 numbers (x y z)"),
    "rotate": Command(rotate, numbers(4), "4 numbers (axis x y z, angle in degrees)"),
    "scale": Command(scale, numbers(3), "3 numbers (x y z)"),
    "pushTransform": Command(push_transform, no_arguments, "no arguments"),
    "popTransform": Command(pop_transform, no_arguments, "no arguments"),
    "ambient": Command(material_field, colour, _RGB),
    "diffuse": Command(material_field, colour, _RGB),
    "specular": Command(material_field, colour, _RGB),
    "emission": Command(material_field, colour, _RGB),
    "background": Command(background, colour_alpha, "3 or 4 numbers (r g b, optional alpha: 0 is transparent)"),
    "shadows": Command(shadows, word(("on", "off")), "1 word (on or off: shadow maps when rasterized)"),
    "shininess": Command(shininess, numbers(1), "1 number (the specular exponent)"),
    "roughness": Command(roughness, numbers(1), "1 number (the Torrance-Sparrow roughness, in (0, 1])"),
    "shading": Command(material_field, word(SHADINGS), f"1 word ({', '.join(SHADINGS)})"),
    "illumination": Command(material_field, word(ILLUMINATIONS), f"1 word ({', '.join(ILLUMINATIONS)})"),
    "doublesided": Command(double_sided, word(tuple(DOUBLE_SIDED)),
                           "1 word (on: draw both sides; off: cull back faces; auto: cull closed meshes' back faces)"),
    "light": Command(light, numbers(8), "8 numbers (position x y z w, colour r g b a)", dialect="hw2"),
    "directional": Command(directional, numbers(6), "6 numbers (direction x y z, colour r g b)", dialect="hw3"),
    "point": Command(point, numbers(6), "6 numbers (position x y z, colour r g b)", dialect="hw3"),
    "attenuation": Command(attenuation, numbers(3), "3 numbers (constant linear quadratic)", dialect="hw3"),
    "spot": Command(spot, numbers(11),
                    "11 numbers (position x y z, direction x y z, cutoff in degrees, exponent, colour r g b)"),
    "sphere": Command(sphere, numbers(1, 4), "1 number (radius; HW2) or 4 numbers (centre x y z, radius; HW3)"),
    "teapot": Command(teapot, numbers(1), "1 number (size)", dialect="hw2"),
    "cube": Command(cube, numbers(1), "1 number (size)", dialect="hw2"),
    "maxverts": Command(max_vertices, count, "1 number (the most vertices the file defines)", dialect="hw3"),
    "maxvertnorms": Command(max_vertices, count, "1 number (the most vertexnormals the file defines)", dialect="hw3"),
    "vertex": Command(vertex, coordinates(3), "3 numbers (x y z)", dialect="hw3"),
    "vertexnormal": Command(vertex, coordinates(6), "6 numbers (position x y z, normal x y z)", dialect="hw3"),
    "tri": Command(triangle, indices, "3 numbers (vertex indices, counting from 0)", dialect="hw3"),
    "trinormal": Command(triangle, indices, "3 numbers (vertexnormal indices, counting from 0)", dialect="hw3"),
    "output": Command(output, word(), "1 name (the image file to write)", dialect="hw3"),
    "maxdepth": Command(maxdepth, count, "1 number (the ray recursion depth)", dialect="hw3"),
    "environment": Command(environment, rest_of_line, "an equirectangular image path and optionally an intensity, "
                           "or none"),
    "mesh": Command(mesh, rest_of_line, "a file path (glTF, OBJ, PLY, STL)"),
    "texture": Command(texture, rest_of_line, "an image path and optionally a filter "
                       "(nearest, linear, mipmap, trilinear, anisotropic), or none"),
    "texscale": Command(texscale, numbers(2), "2 numbers (repeats along u and v)"),
    "vertextex": Command(vertex, coordinates(5), "5 numbers (position x y z, texture coordinates u v)"),
    "tritex": Command(triangle, indices, "3 numbers (vertextex indices, counting from 0)"),
    "vertexnormaltex": Command(vertex, coordinates(8),
                               "8 numbers (position x y z, normal x y z, texture coordinates u v)"),
    "trinormaltex": Command(triangle, indices, "3 numbers (vertexnormaltex indices, counting from 0)"),
    "shader": Command(shader, rest_of_line, "GLSL file paths (.vert, .tesc, .tese, .geom, .frag), or none"),
    "uniform": Command(uniform, name_and_numbers, "a uniform name and 1 to 4, 9 or 16 numbers"),
    "edges": Command(edges, lambda line: line.args, "3 or 4 numbers (colour r g b, optional width in pixels), or off"),
    "facenormals": Command(face_normals, word(("on", "off")), "1 word (on: light each triangle with its own normal; off)"),
    "tessellation": Command(tessellation, word(), f"1 word (auto, off or a level 1..{MAX_TESSELLATION})"),
    "patch": Command(patch, index_list(16), "16 numbers (vertex indices of a bicubic Bezier patch, row by row)"),
}
