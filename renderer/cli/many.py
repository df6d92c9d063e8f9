"""What ``renderer batch``, ``turntable`` and ``dataset`` share: the worker and frame
options, loading the scene, running jobs with progress, the summary line."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from ..render.options import DEFAULT_SIZE
from ..scene.material import ILLUMINATIONS, SHADINGS
from .arguments import METHOD_CHOICES, add_path_arguments, path_options, positive_int, size


def add_worker_arguments(p: argparse.ArgumentParser) -> None:
    """The worker options, and those of untrusted input (--sandbox, --asset-root,
    --timeout, the budgets)."""
    from .safety import add_untrusted_arguments

    add_untrusted_arguments(p)
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes, each with one OpenGL context for the whole run "
                        "(default: one per core, except 1 for a batch under 50 M pixels in all, frames x width x "
                        "height, x spp when path-traced; 1 renders in this process and writes the files on a "
                        "thread while the next frame renders)")
    p.add_argument("--scheduler", metavar="ADDRESS", type=_scheduler,
                   help="render on a Dask cluster instead (tcp://host:8786; needs cse167-renderer[dask]); "
                        "paths must be the same on the workers")
    p.add_argument("--overwrite", action="store_true",
                   help="render every frame again (default: frames whose files are complete are skipped)")
    p.add_argument("--quiet", action="store_true", help="no progress; only errors and the summary line")


def _scheduler(text: str) -> str:
    from ..errors import ArgumentError
    from ..render.batch import check_scheduler_address

    try:
        return check_scheduler_address(text)
    except ArgumentError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("--scheduler must", "must")) from None


def add_render_arguments(p: argparse.ArgumentParser, seed_flag: str = "--seed") -> None:
    """The frame options of ``renderer render`` that a whole run shares (the path
    tracer's seed as ``seed_flag``)."""
    p.add_argument("--size", type=size, metavar="WxH", help="image size (default: the scene's `size`, else 640x480)")
    p.add_argument("--samples", type=positive_int, default=4, metavar="N", help="multisample count (default 4)")
    p.add_argument("--shading", choices=SHADINGS, help="where lighting is evaluated, for every object")
    p.add_argument("--illumination", choices=ILLUMINATIONS, help="the specular formula, for every object")
    p.add_argument("--srgb", action="store_true", help="encode colours with the sRGB transfer function")
    p.add_argument("--lenient", action="store_true", help="warn about and skip unknown scene-file commands")
    p.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend")
    p.add_argument("--method", choices=METHOD_CHOICES, default="auto",
                   help="raster, raytrace (the course's HW3 ray tracer), pathtrace (the path tracer: --spp ...), or "
                        "auto (default: ray-trace HW3 files)")
    add_path_arguments(p, seed_flag)
    p.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=None,
                   help="shadow maps when rasterizing (default: the scene's `shadows` line; on for HW3 files)")


def render_options(args) -> dict:
    """The job fields of :func:`add_render_arguments`' options."""
    job = {"samples": args.samples, "srgb": args.srgb, "lenient": args.lenient, "method": args.method,
           **path_options(args)}
    for name in ("size", "shading", "illumination", "backend", "shadows"):
        if getattr(args, name) is not None:
            job[name] = list(args.size) if name == "size" else getattr(args, name)
    return job


def sandboxed(args) -> bool:
    """Whether ``--sandbox`` (or ``RENDERER_SANDBOX=1``) is in force."""
    from ..loaders.scene_file import sandbox_requested

    return sandbox_requested(getattr(args, "sandbox", None))


def load_cli_scene(args):
    """The scene of ``args.scene`` (a file, or ``module:function``; under
    ``--sandbox`` a file only) and the image size."""
    from ..errors import RendererError
    from ..render.batch import JobError, Sandbox, _load_scene, _scene_source
    from .safety import budgets_from

    box = Sandbox(tuple(args.asset_root)) if sandboxed(args) else None
    if box is None:
        factory_path()
    try:
        kind, source = _scene_source(args.scene, None, box)
    except JobError as exc:
        raise RendererError(str(exc)) from None
    budgets = budgets_from(args)
    scene = _load_scene({"scene_kind": kind, "scene": source, "scene_args": {}, "lenient": args.lenient,
                         "sandbox": box is not None, "asset_roots": list(args.asset_root),
                         "budgets": dataclasses.asdict(budgets)})
    width, height = args.size or getattr(scene, "size", None) or DEFAULT_SIZE
    return scene, (width, height)


def check_frame_count(count: int, args) -> None:
    """Refuse ``--frames`` or ``--views`` over the ``max_frames`` budget, before the
    scene is loaded or a frame planned."""
    from ..errors import BudgetError
    from ..scene.budgets import raise_hint
    from .safety import budgets_from

    limit = budgets_from(args).max_frames
    if count > limit:
        raise BudgetError(f"{count} frames is over the budget of {limit} frames per job; " + raise_hint("max_frames"))


def make_out_dir(folder: Path, what: str) -> None:
    """Make the output folder ``folder`` (and its parents), or say in one line why
    it cannot be (a file is there, no permission)."""
    from ..errors import OutputError

    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{what} {folder} is not a folder (a file is there); name a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make {what} {folder}: {exc.strerror or exc}") from None


def factory_path(*folders) -> None:
    """Put the current folder (and ``folders``) on ``sys.path``, as ``python -m``
    does, so that ``module:function`` scene factories beside the user's files import
    under the ``renderer`` script too; spawned workers inherit the path."""
    for folder in (Path.cwd(), *folders):
        text = str(Path(folder).absolute())
        if text not in sys.path:
            sys.path.insert(0, text)


def run_jobs(jobs, args, base_dir=None, command: str = "batch"):
    """Run ``jobs`` with the options of :func:`add_worker_arguments`: progress on
    stderr (a bar on a terminal, log lines otherwise, none with ``--quiet``), each
    failure on stderr as it happens, and the summary line on stdout at the end."""
    from ..render.batch import connect_scheduler, render_many
    from ..render.progress import make_progress

    client = None
    executor, workers = None, args.workers
    if args.scheduler:
        client = connect_scheduler(args.scheduler)
        executor = client.get_executor()
        workers = sum(client.nthreads().values()) or None
    bar = {}

    def on_result(r):
        if r.status == "failed":
            bar["p"].write(f"renderer: {r.describe()}")

    def make(total, initial):
        p = make_progress("quiet" if args.quiet else "auto", total=total, initial=initial, stream=sys.stderr)
        bar["p"] = p
        return p

    from .safety import budgets_from, terminations_raise

    try:
        # Files are being written all along: SIGTERM and SIGHUP raise (Terminated), so that
        # the workers finish their frames and no temporary file is left.
        with terminations_raise():
            result = render_many(jobs, executor, workers=workers, overwrite=args.overwrite, base_dir=base_dir,
                                 progress=make, on_result=on_result, sandbox=sandboxed(args),
                                 asset_roots=args.asset_root, budgets=budgets_from(args))
    finally:
        if client is not None:
            client.close()
    print(f"renderer {command}: {result.summary()}", flush=True)
    return result
