"""Reader for the key scripts of the course's HW2 grader (``input.txt``).

The grader (``UCSD/grader.cpp`` of the HW2 skeleton) reads one command a line::

    # a comment
    alias left '100'        # a name (more than 1 character) for one or more keys
    alias esc "27"
    input r                 # press keys, in order
    save                    # save the current frame as PREFIX.NNN.png
    inputsave + + left      # press keys, then save

A key is written as ``'N'`` (single quotes: a GLUT *special* key code, e.g. 100
left, 101 up, 102 right, 103 down), ``"N"`` (double quotes: a normal key by its
ASCII code, e.g. ``"27"`` for ESC), a single character (that key), or an alias
defined on an earlier line. The program is not reset between saves.

:func:`parse_keyscript` turns such text into a list of :class:`Action` s. Where
the grader printed a message and went on (an unknown command, a key it cannot
read), this reader raises a :class:`~renderer.errors.SceneError` naming the file
and the line; ``lenient=True`` warns
(:class:`~renderer.loaders.scene_file.SceneWarning`) and skips instead, as the
grader did.

One extension: ``#`` after a space also starts a comment (as in this project's
scene files). The grader would have pressed a ``#`` key, which the HW2 viewer
ignores, and rejected the words after it, so the frames saved are the same; to
press ``#`` write ``"35"``.
"""

from __future__ import annotations

import difflib
import os
import re
import warnings
from dataclasses import dataclass

from ..errors import SceneBudgetError, SceneError
from ..scene.budgets import DEFAULT_BUDGETS, Budgets, raise_hint
from .scene_file import SceneWarning
from .scene_file.tokens import read_source, split_words

__all__ = ["Action", "parse_keyscript", "load_keyscript", "SPECIAL_KEYS", "ESC"]

#: GLUT's special key codes (``glutSpecialFunc``), by the names actions use.
SPECIAL_KEYS = {
    **{i: f"f{i}" for i in range(1, 13)},
    100: "left", 101: "up", 102: "right", 103: "down",
    104: "page_up", 105: "page_down", 106: "home", 107: "end", 108: "insert",
}
ESC = "\x1b"
COMMANDS = ("alias", "input", "inputsave", "save")
_COMMENT = re.compile(r"(?:^|[ \t])#")
_QUOTED = re.compile(r"""(['"])([0-9]+)\1""")


@dataclass(frozen=True)
class Action:
    """One step of a key script: ``kind`` is ``"press"`` or ``"save"``.

    For a press, ``key`` is what :meth:`CourseControls.press` takes: ``"left"``,
    ``"up"``, ``"right"``, ``"down"`` (or another name of :data:`SPECIAL_KEYS`, or
    ``"special:N"``) for a special key, else the key's character (``"\\x1b"`` for
    ESC); ``code`` is the GLUT code and ``special`` tells which callback the grader
    would call. ``line`` is the script line the action comes from."""

    kind: str
    key: str | None = None
    code: int | None = None
    special: bool = False
    line: int | None = None

    def __str__(self) -> str:
        if self.kind == "save":
            return "save"
        return f"press {self.key!r}" + (f" (special {self.code})" if self.special else "")


def load_keyscript(path, lenient: bool = False, budgets: Budgets | None = None) -> list[Action]:
    """Read a key script file (see :func:`parse_keyscript`): a regular file of at
    most ``budgets.max_scene_bytes``."""
    name = os.fsdecode(os.fspath(path))
    budgets = budgets or DEFAULT_BUDGETS
    data = read_source(name, "key script", budgets.max_scene_bytes)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SceneError(f"not a text key script (not UTF-8 text: bad byte at offset {exc.start})", name) from None
    return parse_keyscript(text, path=name, lenient=lenient, budgets=budgets)


def parse_keyscript(text: str, path: str = "<string>", lenient: bool = False,
                    budgets: Budgets | None = None) -> list[Action]:
    """Parse key-script text into actions. Errors are :class:`SceneError` s whose
    text is ``path:line: message``; a script that expands to more than
    ``budgets.max_key_presses`` actions is refused (at the line that would pass it)
    before it is expanded. Lines end at LF, CR LF or CR; words are separated by ASCII
    spaces and tabs."""
    if not isinstance(text, str):
        raise TypeError(f"parse_keyscript expects the script text as a str, got {type(text).__name__}")
    path = str(path)
    most = (budgets or DEFAULT_BUDGETS).max_key_presses
    actions: list[Action] = []
    aliases: dict[str, list[Action]] = {}

    def room(lineno: int, more: int) -> None:
        if len(actions) + more > most:
            raise SceneBudgetError(f"the key script expands to more than {most} key presses and saves (the budget); "
                                   + raise_hint("max_key_presses"), path, lineno)

    for lineno, raw in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), start=1):
        m = _COMMENT.search(raw)
        words = split_words(raw[: m.start()] if m else raw)
        if not words:
            continue

        def problem(message: str) -> None:
            if not lenient:
                raise SceneError(message, path, lineno)
            warnings.warn(f"{path}:{lineno}: {message}; skipped", SceneWarning, stacklevel=3)

        cmd, args = words[0], words[1:]
        relined: dict[str, list[Action]] = {}  # an alias's keys at this line (frozen: one list serves each use)
        if cmd == "alias":
            if not args:
                problem("alias expects a name and one or more keys, e.g. alias left '100'")
                continue
            name, values = args[0], args[1:]
            if len(name) <= 1:
                problem(f"alias names must be longer than 1 character, got {name!r} "
                        "(a single character is already that key)")
                continue
            if name[0] in "'\"":
                problem(f"alias names must not start with a quote, got {name}")
                continue
            if not values:
                problem(f"alias {name} expects one or more keys after the name, e.g. alias {name} '100'")
                continue
            keys = []
            for word in values:
                key, message = _key(word, lineno)
                if key is None and word in aliases:
                    message = (f"alias {name}: {word} is an alias; an alias is made of keys, not of other "
                               "aliases (the grader does not expand them)")
                if key is None:
                    problem(message if message.startswith("alias") else f"alias {name}: {message}")
                else:
                    keys.append(key)
            if keys:
                aliases[name] = keys
        elif cmd in ("input", "inputsave"):
            for word in args:
                if word in aliases:  # the grader looks aliases up first
                    room(lineno, len(aliases[word]))
                    if word not in relined:
                        relined[word] = [Action(a.kind, a.key, a.code, a.special, lineno) for a in aliases[word]]
                    actions.extend(relined[word])
                    continue
                key, message = _key(word, lineno)
                if key is None:
                    problem(message)
                else:
                    room(lineno, 1)
                    actions.append(key)
            if cmd == "inputsave":
                room(lineno, 1)
                actions.append(Action("save", line=lineno))
        elif cmd == "save":
            if args:
                problem(f"save takes no arguments, got {len(args)} (use inputsave KEYS... to press keys and save)")
            room(lineno, 1)
            actions.append(Action("save", line=lineno))
        else:
            hint = difflib.get_close_matches(cmd.lower(), COMMANDS, n=1, cutoff=0.6)
            problem(f"unknown command {cmd!r} (expected alias, input, inputsave or save"
                    + (f"; did you mean {hint[0]!r}?)" if hint else ")"))
    return actions


def _key(word: str, lineno: int) -> tuple[Action | None, str]:
    """A key token as an action, or None and why not."""
    if word[0] in "'\"":
        m = _QUOTED.fullmatch(word)
        if not m:
            kind = "special key code" if word[0] == "'" else "key code"
            return None, (f"bad {kind} {word}: expected a whole number between matching quotes, "
                          f"e.g. {word[0]}100{word[0]}")
        code = int(m.group(2))
        if word[0] == "'":
            return Action("press", SPECIAL_KEYS.get(code, f"special:{code}"), code, True, lineno), ""
        if code > 255:
            return None, f"key code {word} is not a character code (0 to 255)"
        return Action("press", chr(code), code, False, lineno), ""
    if len(word) == 1 and ord(word) < 128:
        return Action("press", word, ord(word), False, lineno), ""
    return None, (f"unknown key {word!r}: not an alias defined above, a 'N' special key code, "
                  "a \"N\" key code or a single character")
