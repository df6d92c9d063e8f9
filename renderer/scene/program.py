"""A user's own GLSL program as plain data: which files make its stages, the
``#define``s it is compiled with and the values of its own uniforms.

A :class:`Program` names files; it compiles nothing (the GL layer compiles it on
first use, once per context). Stages it leaves out are ours: ``shaders/mesh.vert``
for the vertex stage, ``shaders/mesh.frag`` for the fragment stage, and for patch
meshes ``shaders/bezier.tesc`` and ``bezier.tese``. A user's files can
``#include "lighting.glsl"`` (and ``material.glsl``, ``lights.glsl``,
``texturing.glsl``, ``output.glsl``) from our ``shaders/include/``, and get the same
uniforms as our programs: ``model_view``, ``projection``, ``normal_matrix``, the
material block and the lights. See README.md, "Your own shaders".
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..math.checks import numbers

#: The stages a user may give, in pipeline order, and the file suffixes that name them.
STAGES = ("vertex", "tess_control", "tess_evaluation", "geometry", "fragment")
SUFFIXES = {".vert": "vertex", ".tesc": "tess_control", ".tese": "tess_evaluation", ".geom": "geometry",
            ".frag": "fragment"}
#: Uniforms the renderer sets itself: a user uniform may not take their names.
RESERVED_UNIFORMS = frozenset({"model_view", "projection", "normal_matrix", "material_data", "material_texture",
                               "num_lights", "tess_level", "tess_max_level", "tess_pixels", "viewport_size", "viewport",
                               "edge_color", "edge_width", "normal_length", "normal_color"})
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class Program:
    """Your own shaders for a material: ``Material(shader=Program.from_files(fragment="toon.frag"))``.

    ``vertex``, ``tess_control``, ``tess_evaluation``, ``geometry``, ``fragment``: GLSL
    files (paths; relative ones against the current folder). ``uniforms``: initial
    values of the program's own uniforms (see :meth:`set`). ``defines``: extra
    ``#define NAME value`` lines, after the ``#version`` line and ours.
    """

    def __init__(self, *, vertex=None, tess_control=None, tess_evaluation=None, geometry=None, fragment=None,
                 uniforms: dict | None = None, defines: dict | None = None, name: str | None = None):
        given = {"vertex": vertex, "tess_control": tess_control, "tess_evaluation": tess_evaluation,
                 "geometry": geometry, "fragment": fragment}
        self.stages: dict[str, str] = {}
        for stage, path in given.items():
            if path is not None:
                self.stages[stage] = _shader_file(path, stage)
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
        self.uniforms: dict[str, object] = {}
        self.name = name or Path(next(iter(self.stages.values()))).stem
        self.set(**(uniforms or {}))

    @classmethod
    def from_files(cls, *paths, vertex=None, tess_control=None, tess_evaluation=None, geometry=None,
                   fragment=None, uniforms: dict | None = None, defines: dict | None = None,
                   name: str | None = None) -> "Program":
        """A program from its files, by stage; positional ``paths`` are put in the stage
        their suffix names (``.vert``, ``.tesc``, ``.tese``, ``.geom``, ``.frag``)."""
        stages = {"vertex": vertex, "tess_control": tess_control, "tess_evaluation": tess_evaluation,
                  "geometry": geometry, "fragment": fragment}
        for path in paths:
            stage = stage_of(path)
            if stages[stage] is not None:
                raise ArgumentError(f"two {stage} shaders given: {stages[stage]} and {path}")
            stages[stage] = path
        return cls(**stages, uniforms=uniforms, defines=defines, name=name)

    # uniforms -------------------------------------------------------------------------
    def set(self, **values) -> "Program":
        """Set uniforms of the program: numbers (a GLSL ``float``; Python ints and
        bools set ``int`` and ``bool`` uniforms), 2 to 4 numbers (``vec2`` ... ``vec4``),
        3x3 or 4x4 matrices (given as numpy does, row by row; sent to GL column by
        column), or a :class:`~renderer.scene.texture.Texture` for a ``sampler2D``.
        They take effect on the next frame; no recompile. Returns the program."""
        for key, value in values.items():
            self.uniforms[key] = uniform_value(key, value)
        return self

    def __setitem__(self, key: str, value) -> None:
        self.set(**{key: value})

    def __getitem__(self, key: str):
        return self.uniforms[key]

    def copy(self, **uniforms) -> "Program":
        """A new Program with the same files and defines, its uniforms updated by ``uniforms``."""
        clone = Program.__new__(Program)
        clone.stages, clone.defines, clone.name = dict(self.stages), dict(self.defines), self.name
        clone.uniforms = dict(self.uniforms)
        clone.set(**uniforms)
        return clone

    def key(self) -> tuple:
        """What the compiled program depends on: files and defines (not uniform values)."""
        return (tuple(self.stages.items()), tuple(sorted(self.defines.items())))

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

    _identifier(key, "uniform name")
    if key in RESERVED_UNIFORMS or key.startswith("gl_"):
        raise ArgumentError(f"uniform {key!r} is set by the renderer; give your uniform another name")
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


def _shader_file(path, stage: str) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(f"{stage} must be a path to a GLSL file, got {type(path).__name__}")
    resolved = Path(os.path.abspath(Path(os.fspath(path)).expanduser()))
    if not resolved.is_file():
        what = "is a directory" if resolved.is_dir() else "file not found"
        raise ArgumentError(f"{stage} shader: {what}: {os.fspath(path)}")
    return str(resolved)


def _identifier(key, what: str) -> None:
    if not isinstance(key, str) or not _IDENTIFIER.match(key):
        raise ArgumentError(f"{what} must be a GLSL identifier, got {key!r}")
