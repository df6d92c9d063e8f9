"""GLSL programs from the files in ``shaders/``, with any set of stages.

A program is given as a mapping of stage -> source: ``vertex`` and ``fragment``
(optionally ``tess_control``, ``tess_evaluation`` and ``geometry`` between them), or
``compute`` alone. A source is a file name under the root (``shaders/`` by default;
an absolute path works too), read and expanded when it is compiled
(:func:`renderer.scene.glsl.read_glsl`: ``#include "name.glsl"`` is looked up
beside the including file, then in the root's ``include/``, then in our own
``shaders/include/``), or a :class:`~renderer.scene.glsl.GlslSource` read already:
a user's :class:`~renderer.scene.program.Program` reads its files (through the
read policy and budgets it was given) when it is made, and names them by their own
paths (relative to the current folder where they are under it). The GL layer reads
no user file.

The assembled source carries ``#line`` directives that give every file of a program
its own range of line numbers: file ``k`` (counted across all the stages) has its
line ``n`` numbered ``k * LINE_STRIDE + n``, and source-string number ``k``. A
driver's log is rewritten from those numbers to ``shaders/file:line``, so an error
names its file, and so its stage: ``geometry stage, shaders/x.geom:6:39: error ...``.
Line numbers are what drivers report reliably: Mesa 22 reports source-string 0 for
some errors (an undeclared identifier) whatever the ``#line`` said, but keeps the
line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Mapping

import moderngl

from ..errors import ArgumentError, ShaderError
from ..scene.glsl import MAX_FILE_LINES, GlslSource, display_path, own_include, read_glsl, shader_root

#: The stages of a graphics program, in pipeline order, as moderngl names them.
GRAPHICS_STAGES = ("vertex", "tess_control", "tess_evaluation", "geometry", "fragment")
STAGES = (*GRAPHICS_STAGES, "compute")
_MODERNGL_ARGUMENT = {"vertex": "vertex_shader", "tess_control": "tess_control_shader",
                      "tess_evaluation": "tess_evaluation_shader", "geometry": "geometry_shader",
                      "fragment": "fragment_shader"}

# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."
_MESA_LOC = re.compile(r"\b(\d+):(\d+)\((\d+)\)")
_NV_LOC = re.compile(r"\b(\d+)\((\d+)\)\s*:")
LINE_STRIDE = MAX_FILE_LINES + 2  # lines per file in a program's numbering; no shader file is that long
_LOG_NOISE = {"GLSL Compiler failed", "GLSL Linker failed", "compute_shader", *_MODERNGL_ARGUMENT.values()}


class ShaderSource:
    """One shader stage assembled from its file and includes. ``name`` is a file
    under ``root`` (or an absolute path), read now, or a
    :class:`~renderer.scene.glsl.GlslSource` read already (a user's
    :class:`~renderer.scene.program.Program` reads its files when it is made).
    ``first_index`` is the source-string number of its own file; its includes take
    the next ones."""

    def __init__(self, name, defines: dict | None = None, root: Path | None = None, *,
                 stage: str | None = None, first_index: int = 0):
        self.root = root or shader_root()
        self.name = name
        self.stage = stage
        self.first_index = first_index
        source = name if isinstance(name, GlslSource) else self._read(name)
        self.files: list[str] = list(source.files)
        out = [source.version]
        if stage is not None:  # shared includes can tell the stages apart (#ifdef STAGE_VERTEX)
            out.append(f"#define STAGE_{stage.upper()} 1")
        for key, value in sorted((defines or {}).items()):
            out.append(f"#define {key} {value}".rstrip())
        for k, line, text in source.pieces:
            out += [self._line(line, first_index + k), text]
        self.text = "\n".join(out) + "\n"

    def _read(self, name: str) -> GlslSource:
        path = self.root / name
        if not path.is_file():
            raise ShaderError(f"shader file not found: {self._display(path)}")
        return read_glsl(path, search=(self.root / "include", own_include()), display=self._display)

    @property
    def indices(self) -> range:
        """The source-string numbers of this stage's files."""
        return range(self.first_index, self.first_index + len(self.files))

    def file(self, index: int) -> str | None:
        k = index - self.first_index
        return self.files[k] if 0 <= k < len(self.files) else None

    @staticmethod
    def _line(line: int, index: int) -> str:
        return f"#line {index * LINE_STRIDE + line} {index}"

    def _display(self, path: Path) -> str:
        return display_path(path, self.root)

    def rewrite_log(self, log: str) -> str:
        """Replace the driver's source-string numbers of this stage's files with
        the files' names."""
        return rewrite_log(log, [self])


def rewrite_log(log: str, sources: list[ShaderSource]) -> str:
    """Replace the (source-string, line) locations in a driver's log with file
    names and their own line numbers (see LINE_STRIDE)."""

    def where(number: str) -> str | None:
        k, line = divmod(int(number), LINE_STRIDE)
        name = next((f for f in (s.file(k) for s in sources) if f is not None), None)
        return f"{name}:{line}" if name else None

    def mesa(m):
        w = where(m.group(2))
        return f"{w}:{m.group(3)}" if w else m.group(0)

    def nv(m):
        w = where(m.group(2))
        return f"{w}:" if w else m.group(0)

    return _NV_LOC.sub(nv, _MESA_LOC.sub(mesa, log))


def check_stages(stages: Mapping[str, str]) -> dict[str, str]:
    """A program's stages, validated: a compute shader alone, or a vertex and a
    fragment shader with any of the stages between them."""
    stages = dict(stages)
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        raise ArgumentError(f"unknown shader stage {unknown[0]!r}; the stages are {', '.join(STAGES)}")
    if "compute" in stages:
        if len(stages) > 1:
            raise ArgumentError("a compute program has the compute stage only")
    elif "vertex" not in stages or "fragment" not in stages:
        raise ArgumentError("a program needs a vertex and a fragment stage (or a compute stage alone), "
                            f"got {', '.join(stages) or 'none'}")
    if ("tess_control" in stages) != ("tess_evaluation" in stages):
        raise ArgumentError("tessellation needs both the tess_control and the tess_evaluation stage")
    return {stage: stages[stage] for stage in STAGES if stage in stages}


def build_program(ctx: moderngl.Context, stages: Mapping[str, str], defines: dict | None = None,
                  root: Path | None = None):
    """Compile and link a program (a :class:`moderngl.Program`, or a
    :class:`moderngl.ComputeShader` for a compute stage), reporting errors by stage,
    file and line."""
    stages = check_stages(stages)
    sources: list[ShaderSource] = []
    for stage, name in stages.items():
        first = sources[-1].indices.stop if sources else 0
        sources.append(ShaderSource(name, defines, root, stage=stage, first_index=first))
    try:
        if "compute" in stages:
            return ctx.compute_shader(sources[0].text)
        return ctx.program(**{_MODERNGL_ARGUMENT[s.stage]: s.text for s in sources})
    except moderngl.Error as exc:
        raise ShaderError(describe_failure(str(exc), sources)) from None


def describe_failure(message: str, sources: list[ShaderSource]) -> str:
    """The driver's compile or link log, with its file numbers turned into names
    and a first line that names the failing stage and file (or, for a link error,
    the program's files)."""
    body = "\n".join(line for line in message.splitlines()
                     if line.strip() and not set(line.strip()) <= {"="} and line.strip() not in _LOG_NOISE)
    lines = rewrite_log(body, sources).strip()
    if "Linker failed" not in message:
        failing = _failing_stage(lines, sources) or _named_stage(message, sources)
        if failing is not None:
            first = lines.splitlines()[0] if lines else ""
            named = any(first.startswith(f + ":") for s in sources for f in s.files)
            where = first.split(": ", 1)[0] if named else failing.files[0]
            return f"GLSL compile error in the {failing.stage} stage, {where}:\n{lines}"
    linked = " + ".join(s.files[0] for s in sources)
    return f"GLSL link error ({linked}):\n{lines}"


def _named_stage(message: str, sources: list[ShaderSource]) -> ShaderSource | None:
    """The stage moderngl's message names (its heading line), where the log names no file."""
    headings = {line.strip() for line in message.splitlines()}
    return next((s for s in sources if _MODERNGL_ARGUMENT.get(s.stage, "compute_shader") in headings), None)


def _failing_stage(log: str, sources: list[ShaderSource]) -> ShaderSource | None:
    """The stage whose files the (rewritten) log names first."""
    for line in log.splitlines():
        for source in sources:
            if any(line.startswith(f + ":") for f in source.files):
                return source
    return None


class ProgramLibrary:
    """Compiles and caches the programs of one context, keyed by their stages and
    defines (a variant key gives both, see :mod:`renderer.render.variants`; a
    user's program gives its sources, so an edited file is another key).

    The library of a context lives as long as the context (:func:`library_of`): a
    pooled context keeps its compiled programs for the next renderer, and they are
    released only when the context is destroyed (:func:`release_library`)."""

    def __init__(self, ctx: moderngl.Context, root: Path | None = None):
        self.ctx = ctx
        self.root = root
        self._programs: dict = {}
        self.compiles = 0  # programs compiled (or tried) by this library
        self._initial: dict[int, dict[str, bytes]] = {}  # a user program's uniforms as linked, by its name
        # moderngl does not delete a program whose shaders failed to compile: a context
        # that saw a failure holds a stray object and should not be reused.
        self.failed = False

    @staticmethod
    def key(stages: Mapping[str, str], defines: dict | None = None) -> tuple:
        return (tuple(sorted(stages.items())), tuple(sorted((defines or {}).items())))

    def program(self, stages: Mapping[str, str], defines: dict | None = None):
        key = self.key(stages, defines)
        prog = self._programs.get(key)
        if prog is None:
            self.compiles += 1
            try:
                prog = build_program(self.ctx, stages, defines, self.root)
            except ShaderError:
                self.failed = True
                raise
            self._programs[key] = prog
            if any(isinstance(source, GlslSource) for source in stages.values()):  # a user's
                self._initial[prog.glo] = {name: prog[name].read() for name in prog
                                           if isinstance(prog[name], moderngl.Uniform)}
        return prog

    def initial(self, prog) -> dict[str, bytes]:
        """The values the uniforms of a user's program had when it was linked (its
        GLSL initializers, else zeros), by name: what a draw gives the uniforms its
        Program does not set, since one compiled program serves every Program of the
        same sources, in every renderer of the context, and keeps what the last one set."""
        return self._initial.get(prog.glo, {})

    def __contains__(self, key) -> bool:
        return key in self._programs

    def __len__(self) -> int:
        return len(self._programs)

    def release(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
        self._initial.clear()


_LIBRARY = "renderer.programs"  # the key of a context's library in its ``extra`` dict


def library_of(ctx: moderngl.Context, create: bool = True) -> ProgramLibrary | None:
    """The program library that lives with ``ctx`` (kept in ``ctx.extra``, so it
    travels with the context through the pool of :mod:`renderer.gl.context`), made
    on first use. None where ``ctx.extra`` holds something other than a dict (set
    by someone else), or where there is none yet and ``create`` is false."""
    extra = ctx.extra
    if extra is None and create:
        extra = ctx.extra = {}
    if not isinstance(extra, dict):
        return None
    library = extra.get(_LIBRARY)
    if library is None and create:
        library = extra[_LIBRARY] = ProgramLibrary(ctx)
    return library


def release_library(ctx: moderngl.Context) -> None:
    """Release the programs of ``ctx``'s library and forget it: what the context's
    destruction does first (it makes the context current)."""
    extra = ctx.extra
    library = extra.pop(_LIBRARY, None) if isinstance(extra, dict) else None
    if library is not None and len(library):
        with ctx:
            library.release()
