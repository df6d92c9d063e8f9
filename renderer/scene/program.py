"""A user's own GLSL program as plain data: the sources of its stages (read from
its files, with their includes, when it is made), the ``#define``s it is compiled
with and the values of its own uniforms.

A :class:`Program` reads its files once, when it is made, through
:mod:`renderer.io.files` (:func:`renderer.scene.glsl.read_glsl`): a
:class:`~renderer.io.files.ReadPolicy` (a sandboxed scene's) confines every file and
include, and :class:`~renderer.scene.budgets.Budgets` bound their size. It compiles
nothing (the GL layer compiles it on first use, once per context), and it is
compiled by its content: a Program made again from an edited file is a new program,
one made from unchanged files shares the compiled one. Stages it leaves out are ours: ``shaders/mesh.vert``
for the vertex stage, ``shaders/mesh.frag`` for the fragment stage, and for patch
meshes ``shaders/bezier.tesc`` and ``bezier.tese``. A user's files can
``#include "lighting.glsl"`` (and ``material.glsl``, ``lights.glsl``,
``texturing.glsl``, ``output.glsl``) from our ``shaders/include/``, and get the same
uniforms as our programs: ``model_view``, ``projection``, ``normal_matrix``, the
material block and the lights. Its own uniforms must be declared in its sources: a
name that no stage declares (a misspelling) is refused, naming those it does
declare. See README.md, "Your own shaders".
"""

from __future__ import annotations

import difflib
import os
import re
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..io.files import ReadPolicy
from ..math.checks import numbers
from .budgets import DEFAULT_BUDGETS, Budgets, raise_hint
from .glsl import GlslSource, own_include, read_glsl

#: The stages a user may give, in pipeline order, and the file suffixes that name them.
STAGES = ("vertex", "tess_control", "tess_evaluation", "geometry", "fragment")
SUFFIXES = {".vert": "vertex", ".tesc": "tess_control", ".tese": "tess_evaluation", ".geom": "geometry",
            ".frag": "fragment"}
#: Uniforms the renderer sets itself: a user uniform may not take their names.
RESERVED_UNIFORMS = frozenset({"model_view", "projection", "normal_matrix", "material_data", "material_texture",
                               "num_lights", "tess_level", "tess_max_level", "tess_pixels", "viewport_size", "viewport",
                               "edge_color", "edge_width", "normal_length", "normal_color", "shadow_atlas"})
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_UNIFORM = re.compile(r"\buniform\b([^;{}]*);")  # not a block (uniform Name { ... })
_PARENTHESES = re.compile(r"\([^()]*\)")
_BRACKETS = re.compile(r"\[[^\]]*\]")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class Program:
    """Your own shaders for a material: ``Material(shader=Program.from_files(fragment="toon.frag"))``.

    ``vertex``, ``tess_control``, ``tess_evaluation``, ``geometry``, ``fragment``: GLSL
    files (paths; relative ones against the current folder), read now with their
    includes. ``uniforms``: initial values of the program's own uniforms (see
    :meth:`set`). ``defines``: extra ``#define NAME value`` lines, after the
    ``#version`` line and ours. ``policy``: where the files may be read from (a
    :class:`~renderer.io.files.ReadPolicy`; default: anywhere); ``budgets``: their
    size bound, ``max_shader_bytes`` (default :data:`~renderer.scene.budgets.DEFAULT_BUDGETS`).

    ``stages`` maps each given stage to its file's absolute path; ``sources`` to its
    :class:`~renderer.scene.glsl.GlslSource` (the text, includes expanded).
    """

    def __init__(self, *, vertex=None, tess_control=None, tess_evaluation=None, geometry=None, fragment=None,
                 uniforms: dict | None = None, defines: dict | None = None, name: str | None = None,
                 policy: ReadPolicy | None = None, budgets: Budgets | None = None):
        if policy is not None and not isinstance(policy, ReadPolicy):
            raise ArgumentTypeError(f"policy must be a renderer.io.files.ReadPolicy or None, got {type(policy).__name__}")
        if budgets is not None and not isinstance(budgets, Budgets):
            raise ArgumentTypeError(f"budgets must be a renderer.Budgets or None, got {type(budgets).__name__}")
        policy = policy or ReadPolicy()
        budgets = budgets or DEFAULT_BUDGETS
        given = {"vertex": vertex, "tess_control": tess_control, "tess_evaluation": tess_evaluation,
                 "geometry": geometry, "fragment": fragment}
        self.stages: dict[str, str] = {}
        for stage, path in given.items():
            if path is not None:
                self.stages[stage] = _shader_file(path, stage, policy)
        if not self.stages:
            raise ArgumentError("a Program needs at least one shader file "
                                f"({', '.join(STAGES)}); the stages it leaves out are ours")
        self.defines: dict[str, str] = {}
        for key, value in (defines or {}).items():
            _identifier(key, "defines")
            text = str(int(value) if isinstance(value, bool) else value)
            if "\n" in text:
                raise ArgumentError(f"defines[{key!r}] must be one line, got {text!r}")
            self.defines[key] = text
        self.sources: dict[str, GlslSource] = {
            stage: read_glsl(path, what=f"{stage} shader", search=(own_include(),), policy=policy,
                             max_bytes=budgets.max_shader_bytes, hint=raise_hint("max_shader_bytes"))
            for stage, path in self.stages.items()}
        self.name = name or Path(next(iter(self.stages.values()))).stem
        #: The uniforms of its own that its sources declare: the names :meth:`set` takes.
        self.declared: frozenset[str] = frozenset(
            n for n in frozenset().union(*(declared_uniforms(s.text) for s in self.sources.values()))
            if n not in RESERVED_UNIFORMS and not n.startswith("gl_"))
        self._key = (tuple(self.sources.items()), tuple(sorted(self.defines.items())))
        self.uniforms: dict[str, object] = {}
        self.set(**(uniforms or {}))

    @classmethod
    def from_files(cls, *paths, vertex=None, tess_control=None, tess_evaluation=None, geometry=None,
                   fragment=None, uniforms: dict | None = None, defines: dict | None = None,
                   name: str | None = None, policy: ReadPolicy | None = None,
                   budgets: Budgets | None = None) -> "Program":
        """A program from its files, by stage; positional ``paths`` are put in the stage
        their suffix names (``.vert``, ``.tesc``, ``.tese``, ``.geom``, ``.frag``).
        The other arguments are :class:`Program`'s."""
        stages = {"vertex": vertex, "tess_control": tess_control, "tess_evaluation": tess_evaluation,
                  "geometry": geometry, "fragment": fragment}
        for path in paths:
            stage = stage_of(path)
            if stages[stage] is not None:
                raise ArgumentError(f"two {stage} shaders given: {stages[stage]} and {path}")
            stages[stage] = path
        return cls(**stages, uniforms=uniforms, defines=defines, name=name, policy=policy, budgets=budgets)

    # uniforms -------------------------------------------------------------------------
    def set(self, **values) -> "Program":
        """Set uniforms of the program: numbers (a GLSL ``float``; Python ints and
        bools set ``int`` and ``bool`` uniforms), 2 to 4 numbers (``vec2`` ... ``vec4``),
        3x3 or 4x4 matrices (given as numpy does, row by row; sent to GL column by
        column), or a :class:`~renderer.scene.texture.Texture` for a ``sampler2D``.
        They take effect on the next frame; no recompile. A name that no stage of
        the program declares is refused (:class:`ArgumentError`, naming those it
        does). Returns the program."""
        for key, value in values.items():
            _check_uniform_name(key)
            if key not in self.declared:
                raise ArgumentError(self._undeclared(key))
            self.uniforms[key] = uniform_value(key, value)
        return self

    @property
    def declared_uniforms(self) -> list[str]:
        """The uniforms of its own that the program's sources declare (sorted): the
        names :meth:`set` takes."""
        return sorted(self.declared)

    def _undeclared(self, key: str) -> str:
        own = self.declared_uniforms
        close = difflib.get_close_matches(key, own, n=1)
        guess = f" (did you mean {close[0]!r}?)" if close else ""
        files = ", ".join(Path(path).name for path in self.stages.values())
        declared = f"the uniforms it declares: {', '.join(own)}" if own else "it declares no uniforms of its own"
        return f"program {self.name!r} ({files}) declares no uniform {key!r}{guess}; {declared}"

    def __setitem__(self, key: str, value) -> None:
        self.set(**{key: value})

    def __getitem__(self, key: str):
        return self.uniforms[key]

    def copy(self, **uniforms) -> "Program":
        """A new Program with the same sources and defines (nothing read again), its
        uniforms updated by ``uniforms``."""
        clone = Program.__new__(Program)
        clone.stages, clone.defines, clone.name = dict(self.stages), dict(self.defines), self.name
        clone.sources, clone.declared, clone._key = dict(self.sources), self.declared, self._key
        clone.uniforms = dict(self.uniforms)
        clone.set(**uniforms)
        return clone

    def key(self) -> tuple:
        """What the compiled program depends on: its sources (the text of its files,
        includes expanded) and defines, not uniform values: ((stage, GlslSource)
        ..., (define, value) ...)."""
        return self._key

    def __repr__(self) -> str:
        files = ", ".join(f"{stage}={Path(path).name}" for stage, path in self.stages.items())
        return f"<Program {self.name!r} {files}>"


def stage_of(path) -> str:
    """The stage a shader file's suffix names."""
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix not in SUFFIXES:
        raise ArgumentError(f"cannot tell the stage of shader file {os.fspath(path)!r} from its suffix: "
                            f"use {', '.join(SUFFIXES)} or name the stage (fragment=...)")
    return SUFFIXES[suffix]


def uniform_value(key: str, value):
    """A user uniform's value as the GL layer sets it: int, float, a tuple of floats
    (vectors; matrices column by column) or a Texture."""
    from .texture import Texture

    _check_uniform_name(key)
    if isinstance(value, Texture):
        return value
    if isinstance(value, (bool, np.bool_)):
        return int(bool(value))
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (str, bytes)) or value is None:
        raise ArgumentTypeError(f"uniform {key!r} must be a number, 2 to 4 numbers, a 3x3 or 4x4 matrix "
                                f"or a Texture, got {type(value).__name__}")
    a = np.asarray(numbers(value, f"uniform {key!r}", "numbers"), dtype=np.float64)
    shape = np.shape(value)
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"uniform {key!r} must be finite, got {a.tolist()}")
    if shape in ((3, 3), (4, 4)):
        return tuple(float(x) for x in np.asarray(value, dtype=np.float64).T.reshape(-1))
    if a.size == 1 and len(shape) == 0:
        return float(a[0])
    if 1 <= a.size <= 4 or a.size in (9, 16):
        return tuple(float(x) for x in a)
    raise ArgumentError(f"uniform {key!r} must be a number, 2 to 4 numbers or a 3x3 or 4x4 matrix, "
                        f"got {a.size} numbers")


def declared_uniforms(text: str) -> set[str]:
    """The names of the uniforms that GLSL ``text`` declares (``uniform float a, b[4];``,
    with layout and precision qualifiers; not the members of uniform blocks), read
    from the text, so a uniform the compiler optimizes out still counts. Commented-out
    declarations do not."""
    text = _COMMENT.sub(" ", text)
    names = set()
    for m in _UNIFORM.finditer(text):
        declaration = m.group(1)
        while True:  # initializers' and qualifiers' parentheses, innermost first
            stripped = _PARENTHESES.sub(" ", declaration)
            if stripped == declaration:
                break
            declaration = stripped
        for part in _BRACKETS.sub(" ", declaration).split(","):
            words = _WORD.findall(part.split("=")[0])
            if words:
                names.add(words[-1])
    return names


def _check_uniform_name(key) -> None:
    _identifier(key, "uniform name")
    if key in RESERVED_UNIFORMS or key.startswith("gl_"):
        raise ArgumentError(f"uniform {key!r} is set by the renderer; give your uniform another name")


def _shader_file(path, stage: str, policy: ReadPolicy) -> str:
    """The absolute path of a stage's file: inside the policy's folders (decided
    before the file system is asked anything), and a file."""
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(f"{stage} must be a path to a GLSL file, got {type(path).__name__}")
    given = Path(os.fspath(path))
    resolved = policy.check(given if policy.sandboxed else given.expanduser(), f"{stage} shader")
    if not resolved.is_file():
        what = "is a directory" if resolved.is_dir() else "file not found"
        raise ArgumentError(f"{stage} shader: {what}: {os.fspath(path)}")
    return str(resolved)


def _identifier(key, what: str) -> None:
    if not isinstance(key, str) or not _IDENTIFIER.match(key):
        raise ArgumentError(f"{what} must be a GLSL identifier, got {key!r}")
