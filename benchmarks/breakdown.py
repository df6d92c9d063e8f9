"""Where a frame's time goes, for ours and for the floor: the draw calls
(``VertexArray.render``), the readback (``Framebuffer.read``) and everything else,
which is Python (the scene traversal, the culling tests, uniform writes, the
draw loop):

    python benchmarks/breakdown.py W2 --samples 1 --size 512x512

Each variant in its own process, as in run.py; prints one line per variant.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def measure(workload: str, variant: str, width: int, height: int, samples: int, frames: int) -> dict:
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(HERE.parent))
    import moderngl

    spent = {"draw calls": 0.0, "readback": 0.0}
    calls = [0]

    def timed(original, key, count=False):
        def wrapper(self, *args, **kwargs):
            start = time.perf_counter()
            try:
                return original(self, *args, **kwargs)
            finally:
                spent[key] += time.perf_counter() - start
                if count:
                    calls[0] += 1
        return wrapper

    moderngl.VertexArray.render = timed(moderngl.VertexArray.render, "draw calls", count=True)
    moderngl.Framebuffer.read = timed(moderngl.Framebuffer.read, "readback")
    from workloads import build, to_renderer_scene

    spec = build(workload)
    if variant == "ours":
        from renderer import OffscreenRenderer

        scene, camera = to_renderer_scene(spec)
        r = OffscreenRenderer(width, height, samples=samples)
        frame = lambda: r.render(scene, camera)  # noqa: E731
    else:
        from floor import FloorRenderer, scene_arrays

        r = FloorRenderer(scene_arrays(spec), width, height, samples)
        frame = r.render
    for _ in range(3):
        frame()
    spent.update({"draw calls": 0.0, "readback": 0.0})
    calls[0] = 0
    cpu, start = time.process_time(), time.perf_counter()
    for _ in range(frames):
        frame()
    total = (time.perf_counter() - start) / frames
    out = {k: 1000 * v / frames for k, v in spent.items()}
    out.update(frame=1000 * total, cpu=1000 * (time.process_time() - cpu) / frames, calls=calls[0] // frames)
    out["python"] = out["frame"] - out["draw calls"] - out["readback"]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("workload", help="W1, W2, W3, W4 or W6")
    p.add_argument("--samples", type=int, default=4)
    p.add_argument("--size", default="512x512")
    p.add_argument("--frames", type=int, default=30)
    p.add_argument("--child", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    width, height = (int(v) for v in a.size.split("x"))
    if a.child:
        print(json.dumps(measure(a.workload, a.child, width, height, a.samples, a.frames)))
        return 0
    for variant in ("floor", "ours"):
        done = subprocess.run([sys.executable, __file__, a.workload, "--samples", str(a.samples), "--size", a.size,
                               "--frames", str(a.frames), "--child", variant], capture_output=True, text=True)
        if done.returncode != 0:
            print(f"{variant}: failed\n{done.stderr}", file=sys.stderr)
            return 1
        r = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"{a.workload} {a.size} {a.samples}x {variant:5s} frame {r['frame']:6.1f} ms (CPU {r['cpu']:6.1f}): "
              f"draw calls {r['draw calls']:6.1f} ({r['calls']}), readback {r['readback']:5.1f}, "
              f"Python {r['python']:5.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
