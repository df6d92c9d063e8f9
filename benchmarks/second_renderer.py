"""The first render of a second (and third) OffscreenRenderer in one process: each
gets the pooled context of the one before, and with it the compiled programs
(renderer/gl/programs.py's library_of), so it compiles nothing.

    python benchmarks/second_renderer.py [SCENE] [--size WxH]
    MESA_SHADER_CACHE_DISABLE=true python benchmarks/second_renderer.py   # what a cold Mesa cache costs

Measures the checkout it is in (its folder's parent goes first on sys.path).
"""

from __future__ import annotations

import argparse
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
    args = p.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))
    scene = load_scene(args.scene)
    for k in range(1, args.renderers + 1):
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
        print(f"renderer {k}: create {1e3 * (t1 - t0):.1f} ms, first render {1e3 * (t2 - t1):.1f} ms "
              f"({compiled} programs compiled), second render {1e3 * (t3 - t2):.1f} ms")


if __name__ == "__main__":
    main()
