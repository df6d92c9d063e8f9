"""Argument types and shared options of the command line, and its exit codes."""

from __future__ import annotations

import argparse
import math
import re

from ..loaders.scene_file.tokens import parse_integer, parse_number

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


def size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"[ \t]*([0-9]+)[ \t]*[xX][ \t]*([0-9]+)[ \t]*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def positive_int(text: str) -> int:
    v = parse_integer(text.strip(" \t"))
    if v is None:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


def positive_float(text: str) -> float:
    v = parse_number(text.strip(" \t"))
    if v is None:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}")
    if not (v > 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def add_stereo_arguments(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--stereo", choices=("side-by-side", "anaglyph"),
                   help=f"{what} the left and right eyes (off-axis frusta) side by side (each eye at the "
                        "full size, so twice as wide) or as a red-cyan anaglyph")
    p.add_argument("--interocular", type=positive_float, metavar="D",
                   help="distance between the eyes, in scene units (default: convergence / 30)")
    p.add_argument("--convergence", type=positive_float, metavar="Z",
                   help="depth of zero parallax, in scene units (default: the depth of the scene's centre)")
