"""GLSL source text as plain data: one shader stage's file with its ``#include``s
expanded, read once (through :func:`renderer.io.files.read_bytes`, so a
:class:`~renderer.io.files.ReadPolicy` and a size bound apply to every file).

An ``#include "name.glsl"`` is looked up beside the including file first, then in
each of the ``search`` folders (ours: ``shaders/include/``), and only inside them (a
name that climbs out of a search folder is not found there). Files beside a user's
file are read under the policy, so a sandboxed shader cannot include a file outside
its folders; the message then does not say whether the file exists. Files found in
a search folder are ours and trusted (as are the files they include beside them).

The expansion is bounded: includes nest at most :data:`MAX_INCLUDE_DEPTH` levels,
a stage expands at most :data:`MAX_INCLUDES` includes, and its expanded text (with
the ``#line`` directives the GL layer adds) at most ``max_bytes``; each is checked
as the expansion goes, so a file that includes the next twice, many levels deep, is
refused at once rather than expanded exponentially. Each file is read once however
often it is included.

A :class:`GlslSource` keeps the text as pieces, each a run of lines of one file
with its first line number, so the GL layer can number every file's lines on its
own (``#line``) and name files in a driver's messages (see
:mod:`renderer.gl.programs`).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import BudgetError, FileAccessError, ShaderError
from ..io.files import ReadPolicy, read_bytes

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
MAX_INCLUDE_DEPTH = 16  # nested includes below a stage's own file (ours nest 3 deep)
MAX_INCLUDES = 1024  # include expansions in one stage (ours: about 15)
MAX_FILE_LINES = 9_998  # lines of one file: the GL layer numbers them within 10,000 per file
LINE_OVERHEAD = 24  # bytes counted per piece for the #line directive the GL layer puts before it


@dataclass(frozen=True)
class GlslSource:
    """One stage's source, its includes expanded: ``version`` is its first line (a
    ``#version`` directive); ``files`` how messages name each file, in the order
    they were included (the stage's own file first; a file included twice is there
    twice); ``pieces`` the text after the version line as (index in ``files``, the
    line number of the piece's first line, its lines joined by newlines).

    Equal sources (equal text from equally named files) are equal and hash alike,
    whoever read them: what a compiled program is cached by."""

    version: str
    files: tuple[str, ...]
    pieces: tuple[tuple[int, int, str], ...]

    @property
    def name(self) -> str:
        """How messages name the stage's own file."""
        return self.files[0]

    @property
    def text(self) -> str:
        """The expanded text, without line directives (what declares what)."""
        return "\n".join([self.version, *(text for _, _, text in self.pieces)]) + "\n"

    def __repr__(self) -> str:
        return f"<GlslSource {self.name} ({len(self.files)} files, {sum(len(t) for _, _, t in self.pieces)} bytes)>"


def shader_root() -> Path:
    """The folder that holds our GLSL files: ``shaders/`` of a source checkout or
    editable install, else the copy installed as package data."""
    package = Path(__file__).resolve().parents[1]
    source = package.parent / "shaders"
    if (source / "mesh.vert").is_file():
        return source
    installed = package / "shaders"  # pyproject maps shaders/ to the renderer.shaders package
    if (installed / "mesh.vert").is_file():
        return installed
    raise ShaderError(f"the GLSL files are missing: looked in {source} and {installed}; reinstall the package")


def own_include() -> Path:
    """Our ``shaders/include/``, searched last by every shader (a user's too)."""
    try:
        return shader_root() / "include"
    except ShaderError:
        return Path("/nonexistent")


def display_path(path, root: Path | None = None) -> str:
    """How messages name a shader file: ``shaders/<name>`` under ``root`` (default:
    our shaders folder), else its path relative to the current folder where it is
    under it, else the absolute path."""
    path = Path(path)
    if root is None:
        try:
            root = shader_root()
        except ShaderError:
            root = None
    if root is not None:
        try:
            return "shaders/" + path.relative_to(root).as_posix()
        except ValueError:
            pass
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except (ValueError, OSError):
        return str(path)


def read_glsl(path, *, what: str = "shader file", search=(), policy: ReadPolicy | None = None,
              max_bytes: int | None = None, hint: str = "",
              display: Callable[[Path], str] | None = None) -> GlslSource:
    """The stage whose own file is ``path`` (absolute, or relative to the current
    folder), its includes expanded (see the module docstring). ``policy`` governs
    the stage's file and the files beside it; ``max_bytes`` bounds each file and the
    expanded stage (``hint`` says how to raise it); ``display`` names files in
    messages (default :func:`display_path`).

    Raises :class:`FileAccessError` for a file that cannot or must not be read,
    :class:`BudgetError` for an expansion over ``max_bytes`` and
    :class:`ShaderError` for the rest (no ``#version`` first line, an include not
    found, one that includes itself, too deep or too many, not UTF-8 text)."""
    return _Reader(search, policy, max_bytes, hint, display or display_path).stage(Path(os.path.abspath(path)), what)


class _Reader:
    def __init__(self, search, policy, max_bytes, hint, display):
        self.search = [Path(os.path.abspath(folder)) for folder in search]
        self.policy = policy if policy is not None and policy.sandboxed else None
        self.max_bytes = max_bytes
        self.hint = hint
        self._display = display
        self._names: dict[Path, str] = {}
        self.lines: dict[Path, list[str]] = {}  # each file read once
        self.files: list[str] = []
        self.pieces: list[tuple[int, int, str]] = []
        self.size = 0
        self.stage_name = ""

    def display(self, path: Path) -> str:
        name = self._names.get(path)
        if name is None:
            name = self._names[path] = self._display(path)
        return name

    def stage(self, path: Path, what: str) -> GlslSource:
        lines = self.read(path, what, trusted=False)
        self.stage_name = self.display(path)
        if not lines or not lines[0].lstrip().startswith("#version"):
            raise ShaderError(f"{self.stage_name}:1: the first line must be a #version directive")
        self.add_size(len(lines[0]) + 1, path, 1)
        index = self.register(path)
        self.expand(path, lines, 1, index, active=(path,), trusted=False)
        return GlslSource(lines[0], tuple(self.files), tuple(self.pieces))

    def read(self, path: Path, what: str, trusted: bool) -> list[str]:
        lines = self.lines.get(path)
        if lines is None:
            data = read_bytes(path, what, self.max_bytes, None if trusted else self.policy, self.hint)
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise ShaderError(f"{self.display(path)}: is not UTF-8 text (byte {exc.start})") from None
            lines = self.lines[path] = text.splitlines()
            if len(lines) > MAX_FILE_LINES:
                raise ShaderError(f"{self.display(path)}: longer than {MAX_FILE_LINES} lines")
        return lines

    def register(self, path: Path) -> int:
        if len(self.files) > MAX_INCLUDES:
            raise ShaderError(f"{self.stage_name}: more than {MAX_INCLUDES} #include expansions")
        self.files.append(self.display(path))
        return len(self.files) - 1

    def add_size(self, n: int, path: Path, line: int) -> None:
        self.size += n
        if self.max_bytes is not None and self.size > self.max_bytes:
            raise BudgetError(f"{self.stage_name} with its includes expanded is over {self.max_bytes} bytes "
                              f"(reached at {self.display(path)}:{line})" + (f"; {self.hint}" if self.hint else ""))

    def piece(self, index: int, first_line: int, lines: list[str], path: Path) -> None:
        text = "\n".join(lines)
        self.add_size(len(text) + 1 + LINE_OVERHEAD, path, first_line)
        self.pieces.append((index, first_line, text))

    def expand(self, path: Path, lines: list[str], skip: int, index: int, active: tuple, trusted: bool) -> None:
        """Pieces for ``lines`` from line ``skip + 1`` on, each include in its place."""
        start = skip
        for k in range(skip, len(lines)):
            m = INCLUDE.match(lines[k])
            if not m:
                continue
            lineno = k + 1
            self.piece(index, start + 1, lines[start:k], path)
            where = f"{self.display(path)}:{lineno}"
            if len(active) > MAX_INCLUDE_DEPTH:
                raise ShaderError(f"{where}: includes nest deeper than {MAX_INCLUDE_DEPTH} levels "
                                  f"(from {self.stage_name})")
            target, target_trusted = self.resolve(path, m.group(1), trusted, where)
            if target in active:
                raise ShaderError(f"{where}: {m.group(1)!r} includes itself")
            try:
                child_lines = self.read(target, "include file", target_trusted)
            except FileAccessError as exc:
                raise _located(where, exc) from None
            child = self.register(target)
            self.expand(target, child_lines, 0, child, active + (target,), target_trusted)
            start = lineno
        self.piece(index, start + 1, lines[start:], path)

    def resolve(self, including: Path, name: str, trusted: bool, where: str) -> tuple[Path, bool]:
        """The file an include names, and whether it is ours: beside the including
        file (under the policy, unless that file is ours), else in a search folder."""
        beside = Path(os.path.normpath(including.parent / name))
        if not trusted and self.policy is not None:
            try:
                self.policy.check(beside, "include file")
            except FileAccessError as exc:
                raise _located(where, exc) from None
        if beside.is_file():
            return beside, trusted
        for folder in self.search:
            candidate = Path(os.path.normpath(folder / name))
            if folder in candidate.parents and candidate.is_file():  # never a name that climbs out of it
                return candidate, True
        raise ShaderError(f"{where}: include file {name!r} not found")


def _located(where: str, exc: FileAccessError) -> FileAccessError:
    """``exc`` with the including file and line in front (its ``problem`` kept)."""
    located = FileAccessError(f"{where}: {exc}")
    located.problem = getattr(exc, "problem", str(exc))
    return located
