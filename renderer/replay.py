"""Replaying the HW2 grader's key scripts headlessly: ``renderer replay``.

The course's grader runs ``transforms SCENE KEYSCRIPT``, then (key ``i``) feeds
the script's keys to the viewer's keyboard callbacks and saves the frame at each
``save`` as ``SCENE.KEYSCRIPT.NNN.png``. :func:`replay` does the same with
:class:`~renderer.course_controls.CourseControls` and one
:class:`~renderer.offscreen.OffscreenRenderer`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .cli import DEFAULT_SIZE, EXIT_OK, _positive_int, _size
from .course_controls import CourseControls
from .errors import RendererError
from .keyscript import ESC, load_keyscript

__all__ = ["replay", "add_replay_parser", "cmd_replay", "output_name"]


def output_name(scene_path, keyscript_path, index: int) -> str:
    """``demo.txt.input.txt.000.png``: the grader's name (``argv[1] + "." + argv[2]``
    and a 3-digit counter), from the files' base names."""
    return f"{Path(scene_path).name}.{Path(keyscript_path).name}.{index:03d}.png"


def replay(scene_path, keyscript_path, out_dir=".", samples: int = 1, size=None, lenient: bool = False,
           backend: str | None = None, on_write=None) -> list[Path]:
    """Run a key script on a scene and write a PNG at each ``save``; returns the
    paths written, in order.

    The script and the scene are both read before anything is rendered or
    written, so a bad script or scene writes nothing. ``size`` is ``(w, h)``, else
    the scene's ``size``, else 640x480. ``samples=1`` (the default) renders
    single-sampled, as the course's images are. An ESC key ends the replay (the
    course's viewer exits on ESC). ``on_write(path, width, height)`` is called after each file.
    """
    from .image_io import save_png
    from .offscreen import OffscreenRenderer
    from .scene_file import load_scene

    actions = load_keyscript(keyscript_path, lenient=lenient)
    scene = load_scene(scene_path, lenient=lenient)
    controls = CourseControls.from_scene(scene)
    width, height = size or scene.size or DEFAULT_SIZE
    saves = 0
    for action in actions:
        if action.kind == "press" and action.key == ESC:
            break
        saves += action.kind == "save"
    if saves == 0:
        return []
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RendererError(f"cannot create output folder {out}: {exc.strerror or exc}") from None

    written: list[Path] = []
    with OffscreenRenderer(width, height, samples=samples, backend=backend) as r:
        for action in actions:
            if action.kind == "save":
                image = r.render(scene, controls.camera(), object_transform=controls.object_transform())
                path = save_png(out / output_name(scene_path, keyscript_path, len(written)), image[:, :, :3])
                written.append(path)
                if on_write is not None:
                    on_write(path, width, height)
            elif action.key == ESC:
                break
            else:
                controls.press(action.key)
    return written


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
    p.add_argument("--samples", type=_positive_int, default=1, metavar="N",
                   help="multisample count (default 1: single-sampled, as the course's images)")
    p.add_argument("--size", type=_size, metavar="WxH", help="image size (default: the scene's `size`, else 640x480)")
    p.add_argument("--lenient", action="store_true",
                   help="warn about and skip unknown commands and keys (in the scene and the key script) "
                        "instead of failing, as the course's programs did")
    return p


def cmd_replay(args) -> int:
    samples = args.samples

    def report(path, width, height):
        print(f"wrote {path} ({width}x{height}, samples={samples})", flush=True)

    written = replay(args.scene, args.keyscript, out_dir=args.out_dir, samples=samples, size=args.size,
                     lenient=args.lenient, on_write=report)
    if not written:
        print(f"renderer: {args.keyscript} has no save: nothing written", file=sys.stderr)
    return EXIT_OK

