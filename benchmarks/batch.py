#!/usr/bin/env python
"""Throughput of many frames: ``render_many`` with 1 worker against N workers, and
what llvmpipe's own threads (``LP_NUM_THREADS``) do to each, on this machine.

    python benchmarks/batch.py                 # ~4 minutes on 2 cores; writes benchmarks/BATCH.md
    python benchmarks/batch.py --quick         # a smoke run, ~1 minute
    python benchmarks/batch.py --out /tmp/batch.md --repeats 5

Each measurement is a process of its own (``LP_NUM_THREADS`` is read when Mesa
starts), rendering a turntable of the bundled teapot scene to PNG files through
``render_many``, as ``renderer batch`` does. Reported: frames/s over the whole
batch (pool start-up, context creation and shader compilation included) and in the
steady state (the frames after the first fifth, which excludes the start-up), the
best of ``--repeats`` runs interleaved. Not part of the unit tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from machine import cpu_model  # noqa: E402
SCENE = ROOT / "scenes" / "teapot_room.txt"

# (scene, size, samples, frames). teapot_room: small frames, where one worker's
# llvmpipe threads already keep more than one core busy part of the time, and large
# ones, where its rasterizer is most of the frame; W2 (1000 objects, a draw call
# each): frames that are mostly single-threaded, so one worker leaves a core free.
SCENES = {"teapot_room": str(SCENE), "W2": "many_objects:scene"}
CASES = [("teapot_room", (320, 240), 4, 120), ("teapot_room", (1280, 960), 4, 24), ("W2", (320, 240), 4, 32)]
QUICK_CASES = [("teapot_room", (320, 240), 4, 60), ("teapot_room", (1280, 960), 4, 12), ("W2", (320, 240), 4, 12)]
# (workers, LP_NUM_THREADS; None = as render_many leaves it)
VARIANTS = [(1, None), (1, "1"), (1, "0"), (2, None), (2, "2"), (2, "0")]


def child(scene: str, size: str, samples: int, frames: int, workers: int) -> None:
    sys.path[:0] = [str(ROOT), str(HERE)]  # the pool's workers inherit it: many_objects imports there
    from renderer.render.batch import render_many

    w, h = map(int, size.split("x"))
    with tempfile.TemporaryDirectory() as out:
        job = {"scene": SCENES[scene], "size": [w, h], "samples": samples, "path": {"kind": "orbit", "frames": frames},
               "output": out + "/{frame:04d}.png"}
        stamps = []
        t0 = time.perf_counter()
        res = render_many([job], workers=workers, on_result=lambda r: stamps.append(time.perf_counter()))
        wall = time.perf_counter() - t0
    k = len(stamps) // 5
    steady = (len(stamps) - 1 - k) / (stamps[-1] - stamps[k])
    print(json.dumps({"wall": wall, "fps": frames / wall, "steady": steady, "failed": res.failed}))


def measure(case, variant) -> dict:
    scene, (w, h), samples, frames = case
    workers, lp = variant
    env = dict(os.environ)
    env.pop("LP_NUM_THREADS", None)
    if lp is not None:
        env["LP_NUM_THREADS"] = lp
    cmd = [sys.executable, __file__, "--child", scene, f"{w}x{h}", str(samples), str(frames), str(workers)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise SystemExit(f"benchmark child failed: {res.stderr[-2000:]}")
    m = json.loads(res.stdout.strip().splitlines()[-1])
    # CPU time of the child and of its pool workers (which it waited for): what a frame
    # costs, whatever else runs on the machine.
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    m["cpu_per_frame"] = cpu / frames
    m["busy"] = cpu / m["wall"]
    return m


def gl_renderer() -> str:
    sys.path.insert(0, str(ROOT))
    from renderer.render.offscreen import OffscreenRenderer

    with OffscreenRenderer(8, 8) as r:
        return f"{r.limits.get('renderer', '?')}; {r.limits.get('version', '?')}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer frames and one run each")
    ap.add_argument("--repeats", type=int, default=None, help="runs of each measurement (default 3, quick 1)")
    ap.add_argument("--out", default=str(HERE / "BATCH.md"), help="report file (default benchmarks/BATCH.md)")
    ap.add_argument("--child", nargs=5, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        scene, size, samples, frames, workers = args.child
        child(scene, size, int(samples), int(frames), int(workers))
        return
    cases = QUICK_CASES if args.quick else CASES
    repeats = args.repeats or (1 if args.quick else 3)
    started = time.time()
    load_before = os.getloadavg()
    rows = {}
    for case in cases:
        runs = {v: [] for v in VARIANTS}
        for _ in range(repeats):  # interleaved, so a slow spell of the machine hits every variant alike
            for v in VARIANTS:
                m = measure(case, v)
                runs[v].append(m)
                print(f"{case[0]} {case[1][0]}x{case[1][1]} workers={v[0]} LP_NUM_THREADS={v[1] or '-'}: "
                      f"{m['fps']:.2f} frames/s whole, {m['steady']:.2f} steady, {1000 * m['cpu_per_frame']:.0f} "
                      f"CPU ms/frame, {m['busy']:.2f} cores busy, load {os.getloadavg()[0]:.1f}", flush=True)
        rows[case] = {v: {"fps": max(r["fps"] for r in runs[v]), "steady": max(r["steady"] for r in runs[v]),
                          "median": statistics.median(r["steady"] for r in runs[v]),
                          "cpu": statistics.median(r["cpu_per_frame"] for r in runs[v]),
                          "busy": max(r["busy"] for r in runs[v]),
                          "ratios": [r["steady"] / b["steady"] for r, b in zip(runs[v], runs[(1, None)])]}
                      for v in VARIANTS}
    loads = (load_before, os.getloadavg())
    report(rows, cases, repeats, time.time() - started, args, loads)


def report(rows, cases, repeats, seconds, args, loads) -> None:
    cpu = cpu_model("?")
    cores = os.cpu_count()
    lines = [
        "# Batch throughput",
        "",
        f"Measured {datetime.datetime.now():%Y-%m-%d %H:%M} with `python benchmarks/batch.py"
        f"{' --quick' if args.quick else ''}` in {seconds / 60:.1f} min.",
        "",
        f"- CPU: {cpu}, {cores} cores (`os.cpu_count()`)",
        f"- GL: {gl_renderer()}",
        f"- Python {platform.python_version()}, {platform.system()} {platform.release()}",
        f"- Load average (1 min) before and after: {loads[0][0]:.1f}, {loads[1][0]:.1f} (other programs "
        "sharing the cores make every figure lower and noisier; compare rows of one run)",
        "- Work: turntables (`{\"kind\": \"orbit\"}` paths) of `scenes/teapot_room.txt` and of the 1000-object "
        "workload W2 (`many_objects.py`), 4x MSAA, written to PNG files by `render_many` (as `renderer batch`). "
        "Best of "
        f"{repeats} interleaved run{'s' * (repeats != 1)}, each its own process (the best is the figure least "
        "lowered by other programs on the cores; the median is given too).",
        "- *whole*: frames / wall time of the whole batch, pool start-up (spawn, context, shader compile) "
        "included; *steady*: frames/s after the first fifth of the frames.",
        "- `LP_NUM_THREADS` `-`: not set by the caller. Then one worker runs llvmpipe's default "
        f"({cores} rasterizer threads, one per core), and `render_many`'s pool gives each of its N "
        f"workers `cores // N` = {max(1, (cores or 1) // 2)} (2 workers).",
        "- *vs 1 worker*: the steady frames/s over that of 1 worker (`-`) in the same round of runs, the median "
        "over the rounds (pairing runs a few seconds apart cancels most of the machine's slow spells).",
        "- *CPU ms/frame*: user + system time of the process and its pool workers over the whole run, start-up "
        "included, per frame (median); "
        "*cores busy*: that CPU time over the wall time (best run): how much of the machine a variant can use.",
        "",
        "| scene | size | frames | workers | LP_NUM_THREADS | whole frames/s | steady frames/s | steady, median | "
        "vs 1 worker | CPU ms/frame | cores busy |",
        "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for case in cases:
        scene, (w, h), _, frames = case
        for v in VARIANTS:
            r = rows[case][v]
            lines.append(f"| {scene} | {w}x{h} | {frames} | {v[0]} | {v[1] or '-'} | {r['fps']:.2f} | "
                         f"{r['steady']:.2f} | {r['median']:.2f} | {statistics.median(r['ratios']):.2f}x | {1000 * r['cpu']:.0f} | "
                         f"{r['busy']:.2f} |")
    lines += ["", "## Reading it", "", NOTES.strip(), ""]
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")


NOTES = """
`LP_NUM_THREADS` is the number of rasterizer threads llvmpipe starts for a context
(Mesa's default: one per core); `0` rasterizes in the thread that calls GL, with no
threads of its own. Only binned rasterization and fragment shading run on those
threads; the vertex stage, the draw calls, the readback, our Python per frame and
the PNG encoding run on the worker's own thread.

- **One worker already uses more than one core.** With llvmpipe's default threads a
  single worker keeps 1.2 (small teapot frames) to 1.4 (large ones, W2) of the 2
  cores busy: its rasterizer threads work while its own thread prepares the next
  draws. That is why the default is faster than `LP_NUM_THREADS=1` or `0` for one
  worker (1.0-1.1x for small frames, 1.2-1.4x for large frames and W2), and it is
  also the core a second worker would have used.
- **So two workers give about 2 / (cores one worker keeps busy)**: 1.7-1.9x for the
  small teapot frames, 1.5-1.6x for the large ones, 1.5x for W2, whatever
  `LP_NUM_THREADS` the two workers run (they keep both cores busy with 0, 1 or 2
  threads each; the differences are within the noise, and runs differ by about
  10 %). 1.6x or more is reached where one worker leaves most of a core free (the
  small frames), and against a single-threaded worker (`LP_NUM_THREADS=0`, about
  1.1 cores busy) in every row: 1.7-2.0x.
- Hence `render_many`'s defaults: as many workers as cores, each with
  `LP_NUM_THREADS = cores // workers` unless the environment sets it (1 here), so
  that N workers never start N x cores rasterizer threads; `--workers 1` keeps
  llvmpipe's own threading, the fastest single worker.
- *whole* includes about 1-2.5 s of pool start-up (spawn, imports, an EGL context
  and the first shader compiles per worker), which `--workers 1` does not pay: for
  a batch of a few seconds one worker is as fast.
"""

if __name__ == "__main__":
    main()
