"""The first render of a second (and third) OffscreenRenderer in one process: each
gets the pooled context of the one before, and with it the compiled programs
(renderer/gl/programs.py's library_of), so it compiles nothing.

    python benchmarks/second_renderer.py [SCENE] [--size WxH] [--steady N] [--json]
    MESA_SHADER_CACHE_DISABLE=true python benchmarks/second_renderer.py   # what a cold Mesa cache costs

Each renderer's *first frame* is its creation plus its first render (what a caller
waits for from ``OffscreenRenderer(...)`` to the first image); its *steady frame*
the median of ``--steady`` renders after the first two. issue #26's target: the
second renderer's first frame within 3x its steady frame. ``--json`` ends the
output with one line ``RESULT {...}`` (for benchmarks/run.py).

Measures the checkout it is in (its folder's parent goes first on sys.path).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    sys.path.insert(0, str(ROOT))
    from renderer import OffscreenRenderer, load_scene

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "teapot_room.txt"))
    p.add_argument("--size", default="320x240")
    p.add_argument("--renderers", type=int, default=3)
    p.add_argument("--steady", type=int, default=10, help="renders after the second whose median is the steady frame")
    p.add_argument("--json", action="store_true", help="end with a RESULT line of JSON")
    args = p.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))
    scene = load_scene(args.scene)
    rows = []
    for k in range(1, max(2, args.renderers) + 1):
        t0 = time.perf_counter()
        with OffscreenRenderer(width, height) as r:
            library = r._frames.drawer.programs
            compiles = getattr(library, "compiles", None)
            held = len(library)
            t1 = time.perf_counter()
            r.render(scene)
            t2 = time.perf_counter()
            r.render(scene)
            t3 = time.perf_counter()
            compiled = library.compiles - compiles if compiles is not None else len(library) - held
            steady = []
            for _ in range(args.steady):
                t = time.perf_counter()
                r.render(scene)
                steady.append(time.perf_counter() - t)
        row = {"renderer": k, "create_ms": 1e3 * (t1 - t0), "first_render_ms": 1e3 * (t2 - t1),
               "first_frame_ms": 1e3 * (t2 - t0), "second_render_ms": 1e3 * (t3 - t2), "compiled": compiled,
               "steady_ms": 1e3 * statistics.median(steady) if steady else 1e3 * (t3 - t2)}
        row["first_over_steady"] = row["first_frame_ms"] / row["steady_ms"]
        rows.append(row)
        print(f"renderer {k}: create {row['create_ms']:.1f} ms, first render {row['first_render_ms']:.1f} ms "
              f"({compiled} programs compiled), second render {row['second_render_ms']:.1f} ms, steady "
              f"{row['steady_ms']:.1f} ms (median of {len(steady)}): first frame (create + first render) / steady "
              f"= {row['first_over_steady']:.2f}")
    if args.json:
        print("RESULT " + json.dumps({"scene": args.scene, "size": [width, height], "renderers": rows,
                                      "second": rows[1]}), flush=True)


if __name__ == "__main__":
    main()
