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
from ...io.files import ReadPolicy
from ...scene.budgets import DEFAULT_BUDGETS, Budgets
from ...scene.graph import Scene
from .commands import COMMANDS
from .state import State
from .tokens import MAX_LINE_LENGTH, Line, command_lines, read_source, short

__all__ = ["load_scene", "parse_scene", "read_policy", "sandbox_requested", "SceneWarning", "MAX_LINE_LENGTH",
           "COMMANDS"]


class SceneWarning(UserWarning):
    """A scene-file line that was skipped (``lenient=True``)."""


def sandbox_requested(sandbox: bool | None = None) -> bool:
    """``sandbox``, or when it is None the environment's ``RENDERER_SANDBOX``."""
    if sandbox is not None:
        return bool(sandbox)
    return os.environ.get("RENDERER_SANDBOX", "").strip().lower() in ("1", "true", "yes", "on")


def read_policy(scene_path, sandbox: bool | None = None, asset_roots=()) -> ReadPolicy:
    """Where a scene file's assets may be read from: anywhere, or (sandboxed) the
    scene file's folder tree and the ``asset_roots`` folders."""
    if not sandbox_requested(sandbox):
        return ReadPolicy()
    folder = os.path.dirname(os.path.abspath(os.fsdecode(os.fspath(scene_path))))
    return ReadPolicy.confined([folder, *asset_roots])


def load_scene(path, lenient: bool = False, *, sandbox: bool | None = None, asset_roots=(),
               budgets: Budgets | None = None) -> Scene:
    """Read a scene file. ``lenient=True`` skips unknown commands with a
    :class:`SceneWarning` instead of failing, as the course's parser did.

    ``sandbox=True`` (default: ``RENDERER_SANDBOX=1`` in the environment) confines
    every file the scene names (textures, meshes and the files they name) to the
    scene file's folder tree and the ``asset_roots`` folders, for scenes from
    people you do not trust; ``budgets`` (:class:`~renderer.scene.budgets.Budgets`)
    bounds what the file may make the process spend. The scene file itself must be
    a regular file of at most ``budgets.max_scene_bytes``."""
    try:
        name = os.fspath(path)
    except TypeError:
        raise SceneError(f"not a file path: {path!r}") from None
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    budgets = budgets or DEFAULT_BUDGETS
    data = read_source(name, "scene file", budgets.max_scene_bytes)
    text = _decode(data, name)
    return parse_scene(text, path=name, lenient=lenient, base_dir=Path(name).parent,
                       policy=read_policy(name, sandbox, asset_roots), budgets=budgets)


def parse_scene(text: str, path: str = "<string>", lenient: bool = False, base_dir=None,
                policy: ReadPolicy | None = None, budgets: Budgets | None = None) -> Scene:
    """Parse scene text. ``path`` is only used in messages and for ``scene.name``;
    relative ``mesh`` paths resolve against ``base_dir`` (default: the folder of
    ``path``, or the current folder for ``"<string>"``); ``policy`` says where
    assets may be read from (default: anywhere) and ``budgets`` bounds what the
    text may make the process spend."""
    path = str(path)
    if isinstance(text, (bytes, bytearray, memoryview)):
        text = _decode(bytes(text), path)
    if not isinstance(text, str):
        raise TypeError(f"parse_scene expects the scene text as a str, got {type(text).__name__}")
    if base_dir is None:
        base_dir = Path(path).parent if path != "<string>" else Path.cwd()
    with np.errstate(all="ignore"):
        return _read(text, State(path, Path(base_dir), policy, budgets), lenient)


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
