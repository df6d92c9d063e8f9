"""GLSL programs from the files in ``shaders/``.

Shader files may ``#include "name.glsl"`` other files (looked up beside the including
file, then in ``shaders/include/``). The assembled source carries ``#line`` directives
with one source-string number per file, so the driver's compile log can be rewritten
to name the real file and line: ``shaders/mesh.frag:12:5: error: ...``.
"""

from __future__ import annotations

import re
from pathlib import Path

import moderngl

from ..errors import ShaderError

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."
_MESA_LOC = re.compile(r"\b(\d+):(\d+)\((\d+)\)")
_NV_LOC = re.compile(r"\b(\d+)\((\d+)\)\s*:")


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
    """One shader stage assembled from its file and includes."""

    def __init__(self, name: str, defines: dict | None = None, root: Path | None = None):
        self.root = root or shader_root()
        self.name = name
        self.files: list[str] = []
        path = self.root / name
        if not path.is_file():
            raise ShaderError(f"shader file not found: {self._display(path)}")
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        if not lines or not lines[0].lstrip().startswith("#version"):
            raise ShaderError(f"{self._display(path)}:1: the first line must be a #version directive")
        out = [lines[0]]
        for key, value in sorted((defines or {}).items()):
            out.append(f"#define {key} {value}".rstrip())
        index = self._register(path)
        out.append(f"#line 2 {index}")
        out += self._expand(path, lines[1:], index, first_line=2, active=(path,))
        self.text = "\n".join(out) + "\n"

    def _display(self, path: Path) -> str:
        try:
            return "shaders/" + path.relative_to(self.root).as_posix()
        except ValueError:
            return str(path)

    def _register(self, path: Path) -> int:
        self.files.append(self._display(path))
        return len(self.files) - 1

    def _expand(self, path: Path, lines: list[str], index: int, first_line: int, active: tuple) -> list[str]:
        out = []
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
            out.append(f"#line 1 {child}")
            out += self._expand(target, target.read_text(encoding="utf-8").splitlines(), child, 1, active + (target,))
            out.append(f"#line {lineno + 1} {index}")
        return out

    def _resolve(self, including: Path, name: str) -> Path | None:
        for folder in (including.parent, self.root / "include"):
            candidate = (folder / name).resolve()
            if candidate.is_file():
                return candidate
        return None

    def rewrite_log(self, log: str) -> str:
        """Replace the driver's source-string numbers with file names."""

        def mesa(m):
            k = int(m.group(1))
            return f"{self.files[k]}:{m.group(2)}:{m.group(3)}" if k < len(self.files) else m.group(0)

        def nv(m):
            k = int(m.group(1))
            return f"{self.files[k]}:{m.group(2)}:" if k < len(self.files) else m.group(0)

        return _NV_LOC.sub(nv, _MESA_LOC.sub(mesa, log))


class ShaderLibrary:
    """Compiles and caches programs for one context."""

    def __init__(self, ctx: moderngl.Context, root: Path | None = None):
        self.ctx = ctx
        self.root = root
        self._programs: dict = {}
        # moderngl does not delete a program whose shaders failed to compile: a context
        # that saw a failure holds a stray object and should not be reused.
        self.failed = False

    def program(self, vertex: str, fragment: str, defines: dict | None = None) -> moderngl.Program:
        key = (vertex, fragment, tuple(sorted((defines or {}).items())))
        prog = self._programs.get(key)
        if prog is None:
            try:
                prog = build_program(self.ctx, vertex, fragment, defines, self.root)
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


def build_program(ctx: moderngl.Context, vertex: str, fragment: str, defines: dict | None = None,
                  root: Path | None = None) -> moderngl.Program:
    """Compile and link a program, reporting errors by file and line."""
    vs = ShaderSource(vertex, defines, root)
    fs = ShaderSource(fragment, defines, root)
    try:
        return ctx.program(vertex_shader=vs.text, fragment_shader=fs.text)
    except moderngl.Error as exc:
        raise ShaderError(_describe(str(exc), vs, fs)) from None


def _describe(message: str, vs: ShaderSource, fs: ShaderSource) -> str:
    stage = None
    if "vertex_shader" in message:
        stage = vs
    elif "fragment_shader" in message:
        stage = fs
    body = "\n".join(line for line in message.splitlines()
                     if line.strip() and not set(line.strip()) <= {"="} and line.strip() not in
                     ("vertex_shader", "fragment_shader", "GLSL Compiler failed", "GLSL Linker failed"))
    if stage is not None:
        lines = stage.rewrite_log(body).strip()
        first = lines.splitlines()[0] if lines else ""
        where = first.split(": ", 1)[0] if first.startswith("shaders/") else stage.files[0]
        return f"GLSL compile error in {where}:\n{lines}"
    linked = " + ".join([vs.files[0], fs.files[0]])
    return f"GLSL link error ({linked}):\n{fs.rewrite_log(body).strip()}"
