"""One measurement in its own process (so that peak memory is per variant):

    python benchmarks/child.py '{"mode": "frames", "variant": "ours", "workload": "W1", ...}'

prints one line ``RESULT {json}``. Modes: ``frames`` (time to first frame, then the
median of ``frames`` timed frames after ``warmup``), ``turntable`` (ours: render-only
frame rate against rendering while writing PNG files). Variants: ``ours``, ``floor``,
``pyrender`` and ``pyvista`` (the last two under their own venvs' interpreters).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))


def cpu_jiffies() -> tuple[int, int]:
    """(busy, total) jiffies of the whole machine, from /proc/stat."""
    with open("/proc/stat") as f:
        fields = [int(v) for v in f.readline().split()[1:]]
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return sum(fields) - idle, sum(fields)


class ForeignLoad:
    """How busy the machine was with other processes while a measurement ran: the
    machine's busy CPU time minus this process's own (llvmpipe threads included), as
    a fraction of all CPUs. Benchmarks on a shared machine are noise above ~0.1."""

    def __enter__(self):
        self.busy0, self.total0 = cpu_jiffies()
        self.own0 = _own_cpu()
        return self

    def __exit__(self, *exc):
        busy, total = cpu_jiffies()
        hz = os.sysconf("SC_CLK_TCK")
        own = (_own_cpu() - self.own0) * hz
        self.value = max(0.0, ((busy - self.busy0) - own) / max(1, total - self.total0))


def _own_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def open_variant(variant: str, spec, width: int, height: int, samples: int):
    """(prepared scene, opener) where opener() creates the context and uploads
    nothing yet, and render(view) draws a frame; preparation is not timed."""
    if variant == "ours":
        from renderer import OffscreenRenderer
        from workloads import to_renderer_scene

        scene, camera = to_renderer_scene(spec)

        class Ours:
            def __init__(self):
                self.r = OffscreenRenderer(width, height, samples=samples)

            def render(self, view=None):
                if view is not None:
                    camera.set_view(view)
                return self.r.render(scene, camera)

            def release(self):
                self.r.close()

        return Ours
    from floor import scene_arrays

    arrays = scene_arrays(spec)
    if variant == "floor":
        from floor import FloorRenderer

        return lambda: FloorRenderer(arrays, width, height, samples)
    if variant == "pyrender":
        from pyrender_runner import PyrenderRenderer, build_scene

        pscene = build_scene(arrays, width, height)
        return lambda: PyrenderRenderer(pscene, width, height, samples)
    if variant == "pyvista":
        from pyvista_runner import PyvistaRenderer, build_meshes

        meshes = build_meshes(arrays)  # the scene's meshes (VTK data), not timed
        return lambda: PyvistaRenderer(arrays, width, height, samples, meshes)
    raise ValueError(f"unknown variant {variant!r}")


def gl_renderer_string(r) -> str:
    try:
        if hasattr(r, "gl_renderer"):
            return r.gl_renderer()
        if hasattr(r, "r") and hasattr(r.r, "info"):
            return r.r.info.get("renderer") or ""
        if hasattr(r, "ctx"):
            return r.ctx.info.get("GL_RENDERER", "")
    except Exception:
        pass
    return ""


def run_frames(args: dict) -> dict:
    from workloads import build

    t_build = time.perf_counter()
    spec = build(args["workload"])
    opener = open_variant(args["variant"], spec, args["width"], args["height"], args["samples"])
    build_s = time.perf_counter() - t_build

    t0 = time.perf_counter()
    r = opener()
    first = r.render()
    ttff = time.perf_counter() - t0
    assert first.shape == (args["height"], args["width"], 4) and first.dtype.name == "uint8", first.shape
    for _ in range(args["warmup"]):
        r.render()
    times = []
    deadline = time.perf_counter() + args.get("max_seconds", 1e9)
    cpu0 = _own_cpu()
    with ForeignLoad() as load:
        for i in range(args["frames"]):
            t = time.perf_counter()
            image = r.render()
            times.append(time.perf_counter() - t)
            if i >= 2 and time.perf_counter() > deadline:
                break
    cpu_ms = 1000 * (_own_cpu() - cpu0) / len(times)
    result = {
        "median_ms": 1000 * statistics.median(times), "min_ms": 1000 * min(times), "frames": len(times),
        "cpu_ms": cpu_ms, "foreign_load": load.value,
        "ttff_s": ttff, "build_s": build_s, "peak_rss_mib": peak_rss_mib(), "triangles": spec.triangles,
        "variant_note": spec.variant, "gl_renderer": gl_renderer_string(r),
        "mean_level": float(image[..., :3].mean()),
    }
    if args.get("save"):
        from PIL import Image

        Image.fromarray(image).save(args["save"])
    r.release()
    return result


def run_turntable(args: dict) -> dict:
    from renderer.io.images import save_png
    from renderer.io.png_writer import PngWriter
    from workloads import build

    spec = build(args["workload"])
    n = args["frames"]
    views = [spec.orbit_view(i, n) for i in range(n)]
    r = open_variant("ours", spec, args["width"], args["height"], args["samples"])()
    for v in views[: args["warmup"]]:
        r.render(v)
    level, workers = args["png_level"], args["workers"]
    out = {"frames": n, "png_level": level, "workers": workers}
    with tempfile.TemporaryDirectory(prefix="bench-turntable-") as tmp, ForeignLoad() as load:
        def render_only():
            t = time.perf_counter()
            for v in views:
                r.render(v)
            return n / (time.perf_counter() - t)

        # Render-only runs before and after the writing runs, averaged, so that a
        # drift of the machine's speed does not bias the ratio.
        first = render_only()

        t = time.perf_counter()
        with PngWriter(max_workers=workers, compress_level=level) as writer:
            for i, v in enumerate(views):
                writer.write(os.path.join(tmp, f"overlap{i:04d}.png"), r.render(v))
        out["writer_fps"] = n / (time.perf_counter() - t)

        t = time.perf_counter()
        for i, v in enumerate(views):
            save_png(os.path.join(tmp, f"sync{i:04d}.png"), r.render(v), compress_level=level)
        out["sync_fps"] = n / (time.perf_counter() - t)
        last = render_only()
        out["render_fps"] = (first + last) / 2
        out["render_fps_runs"] = [first, last]

        image = r.render(views[0])
        t = time.perf_counter()
        for i in range(5):
            save_png(os.path.join(tmp, f"enc{i}.png"), image, compress_level=level)
        out["encode_ms"] = 1000 * (time.perf_counter() - t) / 5
        out["png_kib"] = os.path.getsize(os.path.join(tmp, "sync0000.png")) / 1024
    r.release()
    out["foreign_load"] = load.value
    out["peak_rss_mib"] = peak_rss_mib()
    return out


def main() -> None:
    args = json.loads(sys.argv[1])
    if args.get("profile"):
        import cProfile
        import pstats

        prof = cProfile.Profile()
        prof.enable()
    result = run_turntable(args) if args["mode"] == "turntable" else run_frames(args)
    if args.get("profile"):
        prof.disable()
        pstats.Stats(prof).dump_stats(args["profile"])
    print("RESULT " + json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
