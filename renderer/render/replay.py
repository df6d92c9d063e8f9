"""Replaying the HW2 grader's key scripts headlessly: ``renderer replay``.

The course's grader runs ``transforms SCENE KEYSCRIPT``, then (key ``i``) feeds
the script's keys to the viewer's keyboard callbacks and saves the frame at each
``save`` as ``SCENE.KEYSCRIPT.NNN.png``. :func:`replay` does the same with
:class:`~renderer.course_controls.CourseControls` and one
:class:`~renderer.offscreen.OffscreenRenderer`.
"""

from __future__ import annotations

from pathlib import Path

from ..controls.course import CourseControls
from ..errors import RendererError
from ..loaders.keyscript import ESC, load_keyscript
from .options import DEFAULT_SIZE

__all__ = ["replay", "output_name"]


def output_name(scene_path, keyscript_path, index: int) -> str:
    """``demo.txt.input.txt.000.png``: the grader's name (``argv[1] + "." + argv[2]``
    and a 3-digit counter), from the files' base names."""
    return f"{Path(scene_path).name}.{Path(keyscript_path).name}.{index:03d}.png"


def replay(scene_path, keyscript_path, out_dir=".", samples: int = 1, size=None, lenient: bool = False,
           backend: str | None = None, on_write=None, budgets=None, sandbox: bool | None = None,
           asset_roots=()) -> list[Path]:
    """Run a key script on a scene and write a PNG at each ``save``; returns the
    paths written, in order.

    The script and the scene are both read before anything is rendered or
    written, so a bad script or scene writes nothing. ``size`` is ``(w, h)``, else
    the scene's ``size``, else 640x480. ``samples=1`` (the default) renders
    single-sampled, as the course's images are. An ESC key ends the replay (the
    course's viewer exits on ESC). ``on_write(path, width, height)`` is called after each file.
    ``budgets``, ``sandbox`` and ``asset_roots`` are those of
    :func:`~renderer.loaders.scene_file.load_scene` (and ``budgets`` of the renderer).
    """
    from ..io.images import save_png
    from .offscreen import OffscreenRenderer
    from ..loaders.scene_file import load_scene

    actions = load_keyscript(keyscript_path, lenient=lenient, budgets=budgets)
    scene = load_scene(scene_path, lenient=lenient, sandbox=sandbox, asset_roots=asset_roots, budgets=budgets)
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
    with OffscreenRenderer(width, height, samples=samples, backend=backend, budgets=budgets) as r:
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
