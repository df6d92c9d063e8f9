"""Argument types and shared options of the command line, and its exit codes."""

from __future__ import annotations

import argparse
import math
import re

from ..loaders.scene_file.tokens import parse_integer, parse_number
from ..render.methods import METHODS

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


def size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"[ \t]*([0-9]+)[ \t]*[xX][ \t]*([0-9]+)[ \t]*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def _whole_number_from(text: str, least: int) -> int:
    v = parse_integer(text.strip(" \t"))
    if v is None:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
    if v < least:
        raise argparse.ArgumentTypeError(f"must be at least {least}, got {v}")
    return v


def positive_int(text: str) -> int:
    return _whole_number_from(text, 1)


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


def whole_number(text: str) -> int:
    return _whole_number_from(text, 0)


METHOD_CHOICES = METHODS  # render/methods.py's, in its order
METHOD_HELP = ("raster: OpenGL's pipeline; raytrace: the course's HW3 ray tracer (shadows, mirrors, maxdepth); "
               "pathtrace: a path tracer (physically based light transport; see --spp); both tracers are compute "
               "shaders and refuse, by name, what they cannot draw; auto (default): ray-trace files with HW3-only "
               "commands that the ray tracer draws whole, rasterize the rest (never path-traces)")


def add_path_arguments(p: argparse.ArgumentParser, seed_flag: str = "--seed") -> None:
    """The path tracer's options (``--method pathtrace``); its seed's flag is
    ``seed_flag`` (``renderer dataset`` has a ``--seed`` of its own: the views')."""
    p.add_argument("--spp", type=positive_int, metavar="N",
                   help="pathtrace: samples per pixel (default 64; with --time-limit, at most N)")
    p.add_argument(seed_flag, dest="path_seed", type=whole_number, default=None, metavar="S",
                   help="pathtrace: the noise's seed, 0 to 2^32-1 (default 0; the same seed gives the same image)")
    p.add_argument("--max-bounces", type=whole_number, default=None, metavar="B",
                   help="pathtrace: scattering events per path (default 8; 1: direct light only)")
    p.add_argument("--time-limit", type=positive_float, metavar="SECONDS",
                   help="pathtrace: stop after the last whole pass that fits in SECONDS (instead of, or as well "
                        "as, --spp)")
    p.add_argument("--denoise", action="store_true",
                   help="pathtrace: denoise with Intel Open Image Denoise (pip install 'cse167-renderer[denoise]')")


def path_options(args) -> dict:
    """``render()``'s path-tracer keywords from :func:`add_path_arguments`' options;
    an error naming them where the method is not ``pathtrace``."""
    given = {"spp": args.spp, "seed": args.path_seed, "max_bounces": args.max_bounces, "time_limit": args.time_limit,
             "denoise": args.denoise or None}
    given = {k: v for k, v in given.items() if v is not None}
    if given and args.method != "pathtrace":
        from ..errors import RendererError

        flags = ", ".join("--" + k.replace("_", "-") if k != "seed" else "the seed" for k in given)
        raise RendererError(f"{flags}: the path tracer's options go with --method pathtrace")
    return given
