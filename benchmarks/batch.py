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
median of ``--repeats`` runs interleaved. Not part of the unit tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENE = ROOT / "scenes" / "teapot_room.txt"

# (size, samples, frames): small frames, where the per-frame work outside the
# rasterizer (Python, readback, PNG encoding) is serial and one worker leaves a core
# free; large ones, where llvmpipe's rasterizer threads keep both cores busy.
CASES = [((320, 240), 4, 240), ((1280, 960), 4, 48)]
QUICK_CASES = [((320, 240), 4, 60), ((1280, 960), 4, 12)]
# (workers, LP_NUM_THREADS; None = as render_many leaves it)
VARIANTS = [(1, None), (1, "1"), (1, "0"), (2, None), (2, "2"), (2, "0")]


def child(size: str, samples: int, frames: int, workers: int) -> None:
    sys.path.insert(0, str(ROOT))
    from renderer.render.batch import render_many

    w, h = map(int, size.split("x"))
    with tempfile.TemporaryDirectory() as out:
        job = {"scene": str(SCENE), "size": [w, h], "samples": samples, "path": {"kind": "orbit", "frames": frames},
               "output": out + "/{frame:04d}.png"}
        stamps = []
        t0 = time.perf_counter()
        res = render_many([job], workers=workers, on_result=lambda r: stamps.append(time.perf_counter()))
        wall = time.perf_counter() - t0
    k = len(stamps) // 5
    steady = (len(stamps) - 1 - k) / (stamps[-1] - stamps[k])
    print(json.dumps({"wall": wall, "fps": frames / wall, "steady": steady, "failed": res.failed}))


def measure(case, variant) -> dict:
    (w, h), samples, frames = case
    workers, lp = variant
    env = dict(os.environ)
    env.pop("LP_NUM_THREADS", None)
    if lp is not None:
        env["LP_NUM_THREADS"] = lp
    cmd = [sys.executable, __file__, "--child", f"{w}x{h}", str(samples), str(frames), str(workers)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    if res.returncode != 0:
        raise SystemExit(f"benchmark child failed: {res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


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
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        size, samples, frames, workers = args.child
        child(size, int(samples), int(frames), int(workers))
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
                print(f"{case[0][0]}x{case[0][1]} workers={v[0]} LP_NUM_THREADS={v[1] or '-'}: "
                      f"{m['fps']:.2f} frames/s whole, {m['steady']:.2f} steady", flush=True)
        rows[case] = {v: {"fps": statistics.median(r["fps"] for r in runs[v]),
                          "steady": statistics.median(r["steady"] for r in runs[v])} for v in VARIANTS}
    loads = (load_before, os.getloadavg())
    report(rows, cases, repeats, time.time() - started, args, loads)


def report(rows, cases, repeats, seconds, args, loads) -> None:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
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
        f"- Work: a turntable of `scenes/teapot_room.txt` (`{{\"kind\": \"orbit\"}}` path), 4x MSAA, written "
        "to PNG files by `render_many` (as `renderer batch`). Median of "
        f"{repeats} interleaved run{'s' * (repeats != 1)}, each its own process.",
        "- *whole*: frames / wall time of the whole batch, pool start-up (spawn, context, shader compile) "
        "included; *steady*: frames/s after the first fifth of the frames.",
        "- `LP_NUM_THREADS` `-`: not set by the caller. Then one worker runs llvmpipe's default "
        f"({cores} rasterizer threads, one per core), and `render_many`'s pool gives each of its N "
        f"workers `cores // N` = {max(1, (cores or 1) // 2)} (2 workers).",
        "",
        "| size | frames | workers | LP_NUM_THREADS | whole frames/s | steady frames/s | steady vs 1 worker (`-`) |",
        "|---|---:|---:|---|---:|---:|---:|",
    ]
    for case in cases:
        (w, h), _, frames = case
        base = rows[case][(1, None)]["steady"]
        for v in VARIANTS:
            r = rows[case][v]
            lines.append(f"| {w}x{h} | {frames} | {v[0]} | {v[1] or '-'} | {r['fps']:.2f} | {r['steady']:.2f} | "
                         f"{r['steady'] / base:.2f}x |")
    lines += ["", "## Reading it", "", NOTES.strip(), ""]
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")


NOTES = """
`LP_NUM_THREADS` is the number of rasterizer threads llvmpipe starts per context
(Mesa's default: one per core, up to 16); `0` rasterizes in the thread that calls
GL, with no threads of its own. Only the rasterizer (and fragment shading, which
llvmpipe runs in the same tiles) is threaded; the vertex stage, the draw calls, the
readback, our Python per frame and the PNG encoding run in one thread per worker.

- **Small frames** (320x240): most of a frame is the single-threaded part, so one
  worker leaves a core mostly idle and a second worker fills it; two workers give
  about twice the frames/s of one.
- **Large frames** (1280x960): the rasterizer is most of the frame, and one worker's
  llvmpipe already spreads it over both cores, so a second worker can only take the
  single-threaded remainder: well under 2x (about 1.3x, the figure the issue
  measured for 100 dataset views). More llvmpipe threads than cores in total
  (`LP_NUM_THREADS=2` with 2 workers on 2 cores) only adds switching.
- Hence `render_many`'s default: each of N pool workers gets `LP_NUM_THREADS =
  cores // N` unless the environment sets it (a worker per core, one rasterizer
  thread each); one worker keeps llvmpipe's default. On a GPU the rasterizer is
  not on the CPU at all, and more workers than GPUs mostly overlap the CPU work.
- The *whole* figures include about 1.5-2.5 s of pool start-up (spawn, imports,
  the EGL context, the first shader compiles) that one worker in this process does
  not pay: for batches of a few seconds, `--workers 1` is as fast.
"""

if __name__ == "__main__":
    main()
