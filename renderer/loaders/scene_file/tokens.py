"""Reading scene-file text into command lines, and checking their arguments.

:func:`command_lines` turns the text into numbered lines of words: a leading
byte-order mark is dropped, control characters (binary data) are refused, CR LF and
a lone CR end lines as LF does, lines longer than :data:`MAX_LINE_LENGTH` are
refused, and ``#`` starts a comment at the start of a line or after a space.
Words are separated by ASCII spaces and tabs only, and numbers are read as the
course's C parser reads them (:func:`parse_number`): ASCII decimal and exponent forms,
no digit separators (``1_000``), no other scripts' digits, no other white space.

A :class:`Line` is one command line together with the text of what its command
expects; its methods make the :class:`~renderer.errors.SceneError` s that name the
file and the line (``"<cmd> expects <what>, got N"`` for a wrong argument count) and
check single values. The checkers below them (:func:`numbers`,
:func:`coordinates`, :func:`colour`, :func:`count`, :func:`indices`, :func:`word`,
:func:`no_arguments`, :func:`rest_of_line`) each take a Line and return its
arguments checked; they are what the command table names as a command's arguments.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator

from ...errors import FileAccessError, SceneBudgetError, SceneError
from ...io.files import read_bytes
from ...scene.budgets import raise_hint

#: The longest line accepted, in characters.
MAX_LINE_LENGTH = 64 * 1024

F32_MAX = 3.4e38  # coordinates beyond this do not survive the float32 vertex arrays
_BINARY = re.compile(r"[\x00-\x08\x0e-\x1f\x7f]")
_COMMENT = re.compile(r"(?:^|[ \t])#")
_SEPARATORS = re.compile(r"[ \t]+")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


def split_words(line: str) -> list[str]:
    """The words of a line: separated by ASCII spaces and tabs, nothing else."""
    if line.isascii() and "\x0b" not in line and "\x0c" not in line:
        return line.split()  # the same, faster (other ASCII white space is refused as binary)
    return [w for w in _SEPARATORS.split(line) if w]


def parse_number(token: str) -> float | None:
    """``token`` as a float if it is an ASCII decimal or exponent form (``12``,
    ``-0.5``, ``.5``, ``1e-3``), else None. (``float()`` also takes ``1_000``,
    Arabic-Indic digits and surrounding white space, which the course's C parser
    does not.)"""
    return float(token) if _NUMBER.fullmatch(token) else None


def parse_integer(token: str) -> int | None:
    """``token`` as an int if it is ASCII digits with an optional sign, else None."""
    digits = token[1:] if token[:1] in ("+", "-") else token
    return int(token) if digits.isascii() and digits.isdigit() else None


def command_lines(text: str, path: str) -> Iterator[tuple[int, str, list[str]]]:
    """The lines of ``text`` that hold a command: (line number, the line, its words
    without a trailing comment)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    bad = _BINARY.search(text)
    if bad is not None:
        line = text.count("\n", 0, bad.start()) + 1
        raise SceneError(f"not a text scene file (control character {bad.group()!r}; binary data?)", path, line)
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    for number, line in enumerate(text.split("\n"), 1):
        if len(line) > MAX_LINE_LENGTH:
            raise SceneError(f"line is too long ({len(line)} characters; at most {MAX_LINE_LENGTH})", path, number)
        words = split_words(line)
        if not words or words[0][0] == "#":
            continue
        if "#" in line:
            for i, word in enumerate(words):
                if word[0] == "#":
                    del words[i:]
                    break
        yield number, line, words


def short(token: str) -> str:
    """A token as messages quote it (long ones cut)."""
    return repr(token if len(token) <= 40 else token[:37] + "...")


def fmt(values) -> str:
    """Numbers as messages show them."""
    return " ".join(f"{v:g}" for v in values)


def unquote(name: str) -> str:
    """A path argument without the matching quotes around it, if any."""
    if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
        return name[1:-1]
    return name


class Line:
    """One command line: ``cmd``, its ``args`` (words) and ``text`` (the whole line),
    where it is (``path``, ``number``) and what the command ``expects``."""

    __slots__ = ("path", "number", "text", "cmd", "args", "expects")

    def __init__(self, path: str, number: int, text: str, words: list[str], expects: str):
        self.path = path
        self.number = number
        self.text = text
        self.cmd = words[0]
        self.args = words[1:]
        self.expects = expects

    def error(self, message: str) -> SceneError:
        return SceneError(message, self.path, self.number)

    def budget_error(self, message: str) -> SceneBudgetError:
        return SceneBudgetError(f"{self.cmd}: {message}", self.path, self.number)

    def expect_error(self, got: int | None = None) -> SceneError:
        """``<cmd> expects <what>, got N``; N is the number of arguments unless given."""
        return self.error(f"{self.cmd} expects {self.expects}, got {len(self.args) if got is None else got}")

    def floats(self, tokens) -> list[float]:
        joined = "".join(tokens)
        values = None
        if joined.isascii() and "_" not in joined and "\x0b" not in joined and "\x0c" not in joined:
            try:  # for ASCII words without "_", float() reads exactly the decimal and exponent forms
                values = [float(t) for t in tokens]  # (and nan, inf: refused below)
            except ValueError:
                pass
        if values is None:
            values = [parse_number(t) for t in tokens]
        if None in values:
            bad = tokens[values.index(None)]
            if _NON_FINITE.fullmatch(bad):
                raise self.error(f"{self.cmd}: {short(bad)} is not a finite number (NaN and infinity are not allowed)")
            raise self.error(f"{self.cmd}: {short(bad)} is not a number")
        if not all(map(math.isfinite, values)):
            bad = next(t for t, v in zip(tokens, values) if not math.isfinite(v))
            raise self.error(f"{self.cmd}: {short(bad)} is not a finite number (NaN and infinity are not allowed)")
        return values

    def integer(self, token: str, what: str) -> int:
        n = parse_integer(token)
        if n is not None:
            return n
        v = self.floats([token])[0]
        if v != int(v):
            raise self.error(f"{self.cmd}: {short(token)} is not an integer ({what})")
        return int(v)

    def positive(self, what: str, value: float) -> float:
        if value <= 0:
            raise self.error(f"{self.cmd}: {what} must be positive, got {value:g}")
        if value > F32_MAX:
            raise self.error(f"{self.cmd}: {what} is too large, got {value:g}")
        return value

    def check_colour(self, rgb) -> None:
        if min(rgb) < 0:
            raise self.error(f"{self.cmd}: colour components must not be negative, got {fmt(rgb)}")


# ------------------------------------------------------------------------------------
# the argument checkers the command table names


def numbers(*counts: int):
    """Finite numbers, as many as one of ``counts``."""

    def check(line: Line) -> list[float]:
        if len(line.args) not in counts:
            raise line.expect_error()
        return line.floats(line.args)

    return check


def coordinates(count: int):
    """``count`` numbers within single precision (they become float32 vertices)."""
    check_count = numbers(count)

    def check(line: Line) -> list[float]:
        values = check_count(line)
        for token, v in zip(line.args, values):
            if abs(v) > F32_MAX:
                raise line.error(f"{line.cmd}: {short(token)} is too large (beyond single precision, about 3.4e38)")
        return values

    return check


_three_or_four = numbers(3, 4)


def colour(line: Line) -> tuple[float, float, float]:
    """r g b (and an alpha, ignored), none negative."""
    rgb = tuple(_three_or_four(line)[:3])
    line.check_colour(rgb)
    return rgb


def colour_alpha(line: Line) -> tuple[float, ...]:
    """r g b, optionally an alpha in [0, 1], none negative (alpha kept)."""
    values = tuple(_three_or_four(line))
    line.check_colour(values[:3])
    if len(values) == 4 and not 0.0 <= values[3] <= 1.0:
        raise line.error(f"{line.cmd}: alpha must be in [0, 1], got {fmt(values[3:])}")
    return values


def count(line: Line) -> int:
    """One whole number, not negative."""
    if len(line.args) != 1:
        raise line.expect_error()
    n = line.integer(line.args[0], "a count")
    if n < 0:
        raise line.error(f"{line.cmd}: must not be negative, got {n}")
    return n


def indices(line: Line) -> tuple[int, int, int]:
    """Three whole numbers (vertex indices; their range is the command's to check)."""
    return index_list(3)(line)


def index_list(n: int):
    """``n`` whole numbers (vertex indices; their range is the command's to check)."""

    def check(line: Line) -> tuple[int, ...]:
        args = line.args
        if len(args) != n:
            raise line.expect_error()
        if all(t.isascii() and t.isdigit() for t in args):  # the usual case: plain digits (parse_integer's)
            return tuple(map(int, args))
        return tuple(line.integer(t, "a vertex index") for t in args)  # "1.0" is an index too

    return check


def name_and_numbers(line: Line) -> tuple[str, list[float]]:
    """A name, then 1 to 4, 9 or 16 finite numbers."""
    if len(line.args) - 1 not in (1, 2, 3, 4, 9, 16):
        raise line.expect_error()
    return line.args[0], line.floats(line.args[1:])


def word(choices=None):
    """One word, one of ``choices`` if given."""

    def check(line: Line) -> str:
        if len(line.args) != 1:
            raise line.expect_error()
        w = line.args[0]
        if choices is not None and w not in choices:
            raise line.error(f"{line.cmd}: expects one of {', '.join(choices)}, got {short(w)}")
        return w

    return check


def no_arguments(line: Line) -> None:
    if line.args:
        raise line.expect_error()


def rest_of_line(line: Line) -> str:
    """The text after the command word, without a trailing comment: a path may
    contain spaces."""
    text = line.text
    m = _COMMENT.search(text, text.index(line.cmd) + len(line.cmd))
    if m is not None:
        text = text[: m.start()]
    return text.strip(" \t")[len(line.cmd):].strip(" \t")


def read_source(name: str, what: str, max_bytes: int) -> bytes:
    """The bytes of a scene file or key script (``what``): a regular file of at most
    ``max_bytes`` (the ``max_scene_bytes`` budget), else one :class:`SceneError`
    naming the file."""
    try:
        return read_bytes(name, what, max_bytes, hint=raise_hint("max_scene_bytes"))
    except FileAccessError as exc:
        problem = exc.problem.replace("not a regular file", f"not a {what}")
        raise SceneError(problem if problem.startswith("is ") else f"{what} {problem}", name) from None
