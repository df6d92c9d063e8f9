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
``illumination phong|blinn-phong|torrance-sparrow``, ``roughness r``, ``spot`` (a
spot light), ``mesh PATH`` (an OBJ/PLY/STL/glTF file read through trimesh), and
texturing: ``texture PATH [filter]|none``, ``texscale u v``, ``vertextex`` /
``tritex`` and ``vertexnormaltex`` / ``trinormaltex`` (vertices with texture
coordinates and the triangles that use them).

Every problem is reported as a :class:`~renderer.errors.SceneError` whose text is
``path:line: message``.

This package module holds the public API and the loop that reads a file; the work
is in :mod:`.tokens` (lines, words and argument checks), :mod:`.state` (the
graphics state and the Scene it becomes) and :mod:`.commands` (the command table;
a new command is one entry there). Mesh files are read by
:mod:`renderer.loaders.meshes`.
"""

from __future__ import annotations

import difflib
import os
import warnings
from pathlib import Path

import numpy as np

from ...errors import SceneError
from ...scene.graph import Scene
from .commands import COMMANDS
from .state import State
from .tokens import MAX_LINE_LENGTH, Line, command_lines, short

__all__ = ["load_scene", "parse_scene", "SceneWarning", "MAX_LINE_LENGTH", "COMMANDS"]


class SceneWarning(UserWarning):
    """A scene-file line that was skipped (``lenient=True``)."""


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
        return _read(text, State(path, Path(base_dir)), lenient)


def _decode(data: bytes, path: str) -> str:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SceneError(f"not a text scene file (not UTF-8 text: bad byte at offset {exc.start})", path) from None
    return text


def _read(text: str, state: State, lenient: bool) -> Scene:
    """Run each command line of ``text`` on ``state``; the Scene it ends with."""
    path = state.path
    for number, text_line, words in command_lines(text, path):
        cmd = words[0]
        try:
            command = COMMANDS.get(cmd)
            if command is None:
                _unknown(cmd, path, number, lenient)
                continue
            line = Line(path, number, text_line, words, command.expects)
            state.ncommands += 1
            if command.dialect is not None:
                state.dialects.add(command.dialect)
            command.run(state, line, command.check(line))
        except SceneError:
            raise
        except Exception as exc:  # a bug or an unforeseen input: still report the line
            raise SceneError(f"{cmd}: {exc}", path, number) from exc
    return state.finish()


def _unknown(cmd: str, path: str, number: int, lenient: bool):
    """An unknown command: an error, or with ``lenient`` a warning (at the caller of
    :func:`parse_scene`)."""
    hint = difflib.get_close_matches(cmd, COMMANDS, n=1, cutoff=0.7)
    if not hint:
        low = {c.lower(): c for c in COMMANDS}
        hint = [low[cmd.lower()]] if cmd.lower() in low else []
    message = f"unknown command {short(cmd)}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
    if not lenient:
        raise SceneError(message, path, number)
    warnings.warn(f"{path}:{number}: {message}; line skipped", SceneWarning, stacklevel=4)
