"""``renderer replay``: the HW2 grader's key scripts, replayed headlessly."""

from __future__ import annotations

import sys

from ..render.replay import replay
from .arguments import EXIT_OK, positive_int, size
from .safety import add_untrusted_arguments, budgets_from


def add_replay_parser(subparsers):
    """Add the ``replay`` subcommand to an argparse subparsers object."""
    p = subparsers.add_parser(
        "replay", help="replay an HW2 grader key script, writing a PNG at each save",
        description="Run an HW2 grader key script (alias/input/save/inputsave lines, as the course's input.txt) "
                    "on a scene with the HW2 viewer's keyboard controls, and write SCENE.KEYSCRIPT.NNN.png "
                    "at each save, as the course's grader does.")
    p.add_argument("scene", metavar="SCENE", help="scene file")
    p.add_argument("keyscript", metavar="KEYSCRIPT", help="key script (e.g. the course's input.txt)")
    p.add_argument("--out-dir", default=".", metavar="DIR", help="folder for the images (default: the current folder)")
    p.add_argument("--samples", type=positive_int, default=1, metavar="N",
                   help="multisample count (default 1: single-sampled, as the course's images)")
    p.add_argument("--size", type=size, metavar="WxH", help="image size (default: the scene's `size`, else 640x480)")
    p.add_argument("--lenient", action="store_true",
                   help="warn about and skip unknown commands and keys (in the scene and the key script) "
                        "instead of failing, as the course's programs did")
    add_untrusted_arguments(p)
    return p


def cmd_replay(args) -> int:
    samples = args.samples

    def report(path, width, height):
        print(f"wrote {path} ({width}x{height}, samples={samples})", flush=True)

    written = replay(args.scene, args.keyscript, out_dir=args.out_dir, samples=samples, size=args.size,
                     lenient=args.lenient, on_write=report, budgets=budgets_from(args), sandbox=args.sandbox,
                     asset_roots=args.asset_root)
    if not written:
        print(f"renderer: {args.keyscript} has no save: nothing written", file=sys.stderr)
    return EXIT_OK

