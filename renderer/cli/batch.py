"""``renderer batch JOBS``: the jobs of a JSON Lines file, on local worker processes
or a Dask cluster; and the registration of ``batch``, ``turntable`` and ``dataset``."""

from __future__ import annotations

from pathlib import Path

from ..errors import RendererError
from .arguments import EXIT_FAILURE, EXIT_OK
from .many import add_worker_arguments, factory_path, run_jobs


def add_many_parsers(subparsers) -> None:
    """Add the subcommands ``batch``, ``turntable`` and ``dataset``."""
    from .dataset import add_dataset_parser
    from .turntable import add_turntable_parser

    add_batch_parser(subparsers)
    add_turntable_parser(subparsers)
    add_dataset_parser(subparsers)


def many_commands() -> dict:
    """Command name -> handler of the subcommands :func:`add_many_parsers` adds."""
    from .dataset import cmd_dataset
    from .turntable import cmd_turntable

    return {"batch": cmd_batch, "turntable": cmd_turntable, "dataset": cmd_dataset}


def add_batch_parser(subparsers):
    p = subparsers.add_parser(
        "batch", help="render the jobs of a JSON Lines file (resumable, in parallel, or on a Dask cluster)",
        description="Render every job of a JSON Lines file, one job a line: {\"scene\": FILE or \"module:function\", "
                    "\"camera\": {...} or \"path\": {\"kind\": \"orbit\"|\"keyframes\"|\"random\", ...}, "
                    "\"size\": [w, h], \"samples\": N, \"outputs\": [\"color\", \"depth\"], "
                    "\"output\": \"out/{name}_{frame:04d}.png\"}. Relative paths are taken from the jobs file's "
                    "folder. Frames whose files are complete are skipped, so a rerun resumes; a failing job "
                    "is reported and the others go on. Exit status 0 if every frame is there, 1 if any failed.")
    p.add_argument("jobs", metavar="JOBS", help="jobs file (JSON Lines)")
    add_worker_arguments(p)
    return p


def cmd_batch(args) -> int:
    from ..render.batch import read_jobs

    from .many import sandboxed
    from .safety import budgets_from

    path = Path(args.jobs)
    jobs = read_jobs(path, budgets_from(args).max_scene_bytes)
    if not sandboxed(args):  # a jobs file is code: its factories import from beside it
        factory_path(path.parent)
    if not jobs:
        raise RendererError(f"{path}: no jobs")
    labelled = []
    for label, job in jobs:
        if isinstance(job, dict) and "output" not in job:
            from ..render.batch import JobError

            job = JobError("a job in a jobs file needs an output (a file name pattern)")
        labelled.append((label, job))
    result = run_jobs(labelled, args, base_dir=path.parent, command="batch")
    return EXIT_OK if result.ok else EXIT_FAILURE
