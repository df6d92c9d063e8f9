"""GLSL programs from the files in ``shaders/``, with any set of stages.

A program is given as a mapping of stage -> file name: ``vertex`` and ``fragment``
(optionally ``tess_control``, ``tess_evaluation`` and ``geometry`` between them), or
``compute`` alone. Shader files may ``#include "name.glsl"`` other files (looked up
beside the including file, then in the root's ``include/``, then in our own
``shaders/include/``). A stage's file is a name under the root (``shaders/`` by
default) or an absolute path: a user's own shader anywhere on disk, which can
include our lighting, material and light blocks all the same, and whose errors name
it by its own path (relative to the current folder where it is under it).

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

#: The stages of a graphics program, in pipeline order, as moderngl names them.
GRAPHICS_STAGES = ("vertex", "tess_control", "tess_evaluation", "geometry", "fragment")
STAGES = (*GRAPHICS_STAGES, "compute")
_MODERNGL_ARGUMENT = {"vertex": "vertex_shader", "tess_control": "tess_control_shader",
                      "tess_evaluation": "tess_evaluation_shader", "geometry": "geometry_shader",
                      "fragment": "fragment_shader"}

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."
_MESA_LOC = re.compile(r"\b(\d+):(\d+)\((\d+)\)")
_NV_LOC = re.compile(r"\b(\d+)\((\d+)\)\s*:")
LINE_STRIDE = 10_000  # lines per file in a program's numbering; no shader file is that long
_LOG_NOISE = {"GLSL Compiler failed", "GLSL Linker failed", "compute_shader", *_MODERNGL_ARGUMENT.values()}


def shader_root() -> Path:
    """The folder that holds the GLSL files: ``shaders/`` of a source checkout or
    editable install, else the copy installed as package data."""
    package = Path(__file__).resolve().parents[1]
    source = package.parent / "shaders"
    if (source / "mesh.vert").is_file():
        return source
    installed = package / "shaders"  # pyproject maps shaders/ to the renderer.shaders package
    if (installed / "mesh.vert").is_file():
        return installed
    raise ShaderError(f"the GLSL files are missing: looked in {source} and {installed}; reinstall the package")


class ShaderSource:
    """One shader stage assembled from its file and includes. ``first_index`` is
    the source-string number of its own file; its includes take the next ones."""

    def __init__(self, name: str, defines: dict | None = None, root: Path | None = None, *,
                 stage: str | None = None, first_index: int = 0):
        self.root = root or shader_root()
        self.name = name
        self.stage = stage
        self.first_index = first_index
        self.files: list[str] = []
        path = self.root / name
        if not path.is_file():
            raise ShaderError(f"shader file not found: {self._display(path)}")
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        if not lines or not lines[0].lstrip().startswith("#version"):
            raise ShaderError(f"{self._display(path)}:1: the first line must be a #version directive")
        out = [lines[0]]
        if stage is not None:  # shared includes can tell the stages apart (#ifdef STAGE_VERTEX)
            out.append(f"#define STAGE_{stage.upper()} 1")
        for key, value in sorted((defines or {}).items()):
            out.append(f"#define {key} {value}".rstrip())
        index = self._register(path)
        out.append(self._line(2, index))
        out += self._expand(path, lines[1:], index, first_line=2, active=(path,))
        self.text = "\n".join(out) + "\n"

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

    def _register(self, path: Path) -> int:
        self.files.append(self._display(path))
        return self.first_index + len(self.files) - 1

    def _expand(self, path: Path, lines: list[str], index: int, first_line: int, active: tuple) -> list[str]:
        out = []
        if len(lines) >= LINE_STRIDE - 1:
            raise ShaderError(f"{self._display(path)}: longer than {LINE_STRIDE - 2} lines")
        for offset, line in enumerate(lines):
            m = _INCLUDE.match(line)
            if not m:
                out.append(line)
                continue
            lineno = first_line + offset
            target = self._resolve(path, m.group(1))
            if target is None:
                raise ShaderError(f"{self._display(path)}:{lineno}: include file {m.group(1)!r} not found")
            if target in active:
                raise ShaderError(f"{self._display(path)}:{lineno}: {m.group(1)!r} includes itself")
            child = self._register(target)
            out.append(self._line(1, child))
            out += self._expand(target, target.read_text(encoding="utf-8").splitlines(), child, 1, active + (target,))
            out.append(self._line(lineno + 1, index))
        return out

    def _resolve(self, including: Path, name: str) -> Path | None:
        for folder in (including.parent, self.root / "include", _own_include()):
            candidate = (folder / name).resolve()
            if candidate.is_file():
                return candidate
        return None

    def rewrite_log(self, log: str) -> str:
        """Replace the driver's source-string numbers of this stage's files with
        the files' names."""
        return rewrite_log(log, [self])


def display_path(path: Path, root: Path) -> str:
    """How messages name a shader file: ``shaders/<name>`` under the root, else its
    path relative to the current folder where it is under it, else the absolute path."""
    path = Path(path)
    try:
        return "shaders/" + path.relative_to(root).as_posix()
    except ValueError:
        pass
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except (ValueError, OSError):
        return str(path)


def _own_include() -> Path:
    """Our ``shaders/include/``, searched last by every shader (a user's too)."""
    try:
        return shader_root() / "include"
    except ShaderError:
        return Path("/nonexistent")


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
    defines (a variant key gives both, see :mod:`renderer.render.variants`)."""

    def __init__(self, ctx: moderngl.Context, root: Path | None = None):
        self.ctx = ctx
        self.root = root
        self._programs: dict = {}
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
            try:
                prog = build_program(self.ctx, stages, defines, self.root)
            except ShaderError:
                self.failed = True
                raise
            self._programs[key] = prog
        return prog

    def __contains__(self, key) -> bool:
        return key in self._programs

    def __len__(self) -> int:
        return len(self._programs)

    def release(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
