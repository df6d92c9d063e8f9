#!/usr/bin/env python
"""Runs the benchmark suite: every workload with our renderer, the bare-moderngl
floor, pyrender and PyVista (VTK) (each when installed), side by side, and writes a
Markdown report.

    python benchmarks/run.py                      # everything, ~10 minutes on 2 cores
    python benchmarks/run.py --quick              # a smoke run, ~1-2 minutes
    python benchmarks/run.py --workloads W1,W3 --sizes 512x512 --out /tmp/r.md

See benchmarks/README.md for what each number means. Not part of the unit tests.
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
sys.path.insert(0, str(HERE))

from machine import cpu_model  # noqa: E402
from workloads import DESCRIPTIONS, WORKLOADS  # noqa: E402

VARIANTS = ("floor", "ours", "pyrender", "pyvista")
# The targets of issue #11: ours/floor <= 1.10 on single meshes, <= 1.25 on 1000 objects;
# pyrender/ours >= 2 on single meshes, >= 4 on 1000 objects; faster than PyVista everywhere.
OURS_OVER_FLOOR = {"W1": 1.10, "W2": 1.25, "W3": 1.10, "W4": 1.25, "W6": 1.25}
PYRENDER_OVER_OURS = {"W1": 2.0, "W2": 4.0, "W3": 2.0, "W4": 2.0, "W5": 2.0, "W6": 4.0}
PYVISTA_OVER_OURS = {"W1": 1.0, "W2": 1.0, "W3": 1.0, "W4": 1.0, "W5": 1.0, "W6": 1.0}
TURNTABLE_TARGET = 0.9
W3_RSS_TARGET = 1.2
DEFAULT_PYRENDER_PYTHON = "/tmp/pyrender-venv/bin/python"
DEFAULT_PYVISTA_PYTHON = "/tmp/pyvista-venv/bin/python"
# The optional peers: (runner module, default interpreter, option, venv and package to install).
PEERS = {
    "pyrender": ("pyrender_runner", DEFAULT_PYRENDER_PYTHON, "--python", "pyrender-venv", "pyrender"),
    "pyvista": ("pyvista_runner", DEFAULT_PYVISTA_PYTHON, "--pyvista-python", "pyvista-venv", "pyvista"),
}


# ------------------------------------------------------------------------------------
def child_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.setdefault("PYOPENGL_PLATFORM", "egl")
    return env


def run_child(python: str, args: dict, timeout: float) -> dict:
    cmd = [python, str(HERE / "child.py"), json.dumps(args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env(), timeout=timeout, cwd=str(ROOT))
    for line in proc.stdout.splitlines()[::-1]:
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    tail = (proc.stderr or proc.stdout).strip().splitlines()[-6:]
    raise RuntimeError(f"{args.get('variant', '')} {args.get('workload', '')} failed (exit {proc.returncode}):\n  "
                       + "\n  ".join(tail))


def timed_process(cmd: list[str], out_png: Path, timeout: float) -> tuple[float, float]:
    """Wall time from process start to exit (its PNG on disk) and its peak RSS (MiB)."""
    if out_png.exists():
        out_png.unlink()
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=child_env(), cwd=str(ROOT))
    deadline = t + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            raise RuntimeError(f"{' '.join(cmd)} timed out")
        time.sleep(0.002)
    wall = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace")
    proc.stderr.close()
    if proc.returncode != 0 or not out_png.exists() or out_png.stat().st_size == 0:
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {proc.returncode}): {err.strip()[-500:]}")
    return wall, usage.ru_maxrss / 1024.0


def peer_python(peer: str, choice: str | None) -> tuple[str | None, str]:
    """The interpreter that runs an optional peer (pyrender, pyvista), or None and why not."""
    module, default, option, venv, package = PEERS[peer]
    if choice == "none":
        return None, f"{peer} skipped ({option} none)"
    python = choice or (default if Path(default).exists() else sys.executable)
    try:
        proc = subprocess.run([python, "-c", f"import {module} as p; print(p.import_check())"],
                              capture_output=True, text=True, env=child_env(), timeout=120, cwd=str(ROOT))
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"{peer} skipped: {python}: {exc}"
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return None, (f"{peer} skipped: not importable with {python} ({last}); install it in a venv: "
                      f"python -m venv --system-site-packages /tmp/{venv} && /tmp/{venv}/bin/pip install {package}")
    return python, f"{peer} {proc.stdout.strip()} ({python})"


def machine_description(gl_renderer: str, gl_version: str) -> list[str]:
    cpu = cpu_model("unknown CPU")
    import moderngl
    import numpy

    return [f"CPU: {cpu}, {os.cpu_count()} cores (`os.cpu_count()`)",
            f"GL: {gl_renderer or '?'}; {gl_version or ''}".rstrip("; "),
            f"Python {platform.python_version()}, numpy {numpy.__version__}, moderngl {moderngl.__version__}, "
            f"{platform.system()} {platform.release()}"]


def gl_strings() -> tuple[str, str]:
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl", require=330)
        info = ctx.info
        ctx.release()
        return info.get("GL_RENDERER", ""), info.get("GL_VERSION", "")
    except Exception as exc:  # pragma: no cover - reported, not fatal
        return f"unavailable ({exc})", ""


# ------------------------------------------------------------------------------------
def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="few frames and runs: a smoke test of the suite")
    p.add_argument("--workloads", default=",".join(WORKLOADS), help="comma-separated subset of W1..W6")
    p.add_argument("--sizes", default="512x512,1920x1080", help="comma-separated WxH list")
    p.add_argument("--samples", type=int, default=4,
                   help="MSAA samples for ours, the floor and pyvista (pyrender is always 4)")
    p.add_argument("--frames", type=int, help="timed frames per run (default 15, --quick 5)")
    p.add_argument("--warmup", type=int, help="untimed frames after the first (default 2, --quick 1)")
    p.add_argument("--repeats", type=int, help="interleaved runs of each variant; the best median counts (default 2, --quick 1)")
    p.add_argument("--max-seconds", type=float, default=10.0, help="stop timing a run after this long (at least 3 frames)")
    p.add_argument("--w5-runs", type=int, help="process runs per variant for W5 (default 5, --quick 2)")
    p.add_argument("--turntable-frames", type=int, help="frames of the turntable (default 100, --quick 20)")
    p.add_argument("--turntable-workload", default="W1", help="the scene the turntable orbits (default W1)")
    p.add_argument("--turntable-sizes", help="comma-separated WxH list for the turntable (default: --sizes)")
    p.add_argument("--png-level", type=int, default=6, help="zlib compression level of the turntable PNGs (0-9)")
    p.add_argument("--png-workers", type=int, default=2, help="PngWriter threads")
    p.add_argument("--no-turntable", action="store_true")
    p.add_argument("--python", help="interpreter with pyrender (default: /tmp/pyrender-venv/bin/python if it "
                   "exists, else this one); 'none' skips pyrender")
    p.add_argument("--pyvista-python", help="interpreter with pyvista (default: /tmp/pyvista-venv/bin/python if it "
                   "exists, else this one); 'none' skips pyvista")
    p.add_argument("--max-foreign-load", type=float, default=0.10,
                   help="re-run a measurement when other processes used more than this share of the CPUs")
    p.add_argument("--retries", type=int, default=2, help="re-runs allowed for a measurement disturbed by other load")
    p.add_argument("--out", default=str(HERE / "RESULTS.md"), help="Markdown report (default benchmarks/RESULTS.md)")
    p.add_argument("--json", help="also write the raw results as JSON")
    p.add_argument("--profile-dir", help="cProfile our renderer's runs into DIR/<workload>_<size>.prof (slows them)")
    a = p.parse_args(argv)
    a.workloads = [w.strip().upper() for w in a.workloads.split(",") if w.strip()]
    for w in a.workloads:
        if w not in WORKLOADS:
            p.error(f"unknown workload {w}; choose from {', '.join(WORKLOADS)}")
    try:
        a.sizes = [tuple(int(v) for v in s.lower().split("x")) for s in a.sizes.split(",") if s.strip()]
        assert all(len(s) == 2 and s[0] > 0 and s[1] > 0 for s in a.sizes)
    except (ValueError, AssertionError):
        p.error("--sizes must be like 512x512,1920x1080")
    try:
        a.turntable_sizes = a.sizes if not a.turntable_sizes else [
            tuple(int(v) for v in s.lower().split("x")) for s in a.turntable_sizes.split(",") if s.strip()]
    except ValueError:
        p.error("--turntable-sizes must be like 512x512,1920x1080")
    if a.turntable_workload not in ("W1", "W2", "W3", "W4", "W6"):
        p.error("--turntable-workload must be one of W1..W4")
    q = a.quick
    a.frames = a.frames or (5 if q else 15)
    a.warmup = a.warmup if a.warmup is not None else (1 if q else 2)
    a.repeats = a.repeats or (1 if q else 2)
    a.w5_runs = a.w5_runs or (2 if q else 5)
    a.turntable_frames = a.turntable_frames or (20 if q else 100)
    if not 0 <= a.png_level <= 9:
        p.error("--png-level must be 0..9")
    return a


def measure_frames(a, python_for, workload, size, log) -> dict:
    """{variant: best result} for one workload and size, variants interleaved."""
    w, h = size
    best: dict[str, dict] = {}
    variants = [v for v in VARIANTS if python_for.get(v)]
    for rep in range(a.repeats):
        order = variants if rep % 2 == 0 else variants[::-1]
        for v in order:
            args = {"mode": "frames", "variant": v, "workload": workload, "width": w, "height": h,
                    "samples": a.samples, "warmup": a.warmup, "frames": a.frames, "max_seconds": a.max_seconds}
            if a.profile_dir and v == "ours":
                os.makedirs(a.profile_dir, exist_ok=True)
                args["profile"] = os.path.join(a.profile_dir, f"{workload}_{w}x{h}.prof")
            for attempt in range(a.retries + 1):
                try:
                    res = run_child(python_for[v], args, timeout=600)
                except Exception as exc:
                    log(f"    {v:8s} FAILED: {exc}")
                    res = {"error": str(exc).splitlines()[0]}
                    break
                log(f"    {v:8s} median {res['median_ms']:8.1f} ms  first frame {res['ttff_s']:5.2f} s  "
                    f"peak RSS {res['peak_rss_mib']:6.0f} MiB  other load {res['foreign_load']:.2f}")
                if res["foreign_load"] <= a.max_foreign_load:
                    break
                if attempt < a.retries:
                    log(f"    {v:8s} disturbed by other processes; again")
            prev = best.get(v)
            if prev is None or "error" in prev or ("error" not in res and res["median_ms"] < prev["median_ms"]):
                if prev is not None and "error" not in prev and "error" not in res:
                    res["ttff_s"] = min(res["ttff_s"], prev["ttff_s"])
                best[v] = res
            elif "error" not in res:
                prev["ttff_s"] = min(res["ttff_s"], prev["ttff_s"])
    return best


def measure_w5(a, python_for, size, tmp: Path, log) -> dict:
    from floor import save_arrays, scene_arrays
    from workloads import W5_SCENE, build

    w, h = size
    arrays_path = tmp / "w5_arrays.pkl"
    if not arrays_path.exists():
        save_arrays(arrays_path, scene_arrays(build("W5")))
    cmds = {
        "ours": [sys.executable, "-m", "renderer", "render", str(W5_SCENE), "-o", str(tmp / "w5_ours.png"),
                 "--size", f"{w}x{h}", "--samples", str(a.samples)],
        "floor": [sys.executable, str(HERE / "floor.py"), str(arrays_path), str(tmp / "w5_floor.png"),
                  str(w), str(h), str(a.samples)],
    }
    if python_for.get("pyrender"):
        cmds["pyrender"] = [python_for["pyrender"], str(HERE / "pyrender_runner.py"), str(arrays_path),
                            str(tmp / "w5_pyrender.png"), str(w), str(h), str(a.samples)]
    if python_for.get("pyvista"):
        cmds["pyvista"] = [python_for["pyvista"], str(HERE / "pyvista_runner.py"), str(arrays_path),
                           str(tmp / "w5_pyvista.png"), str(w), str(h), str(a.samples)]
    walls: dict[str, list] = {v: [] for v in cmds}
    rss: dict[str, float] = {}
    errors: dict[str, str] = {}
    for run in range(a.w5_runs):
        for v in (VARIANTS if run % 2 == 0 else VARIANTS[::-1]):
            if v not in cmds or v in errors:
                continue
            try:
                wall, peak = timed_process(cmds[v], tmp / f"w5_{v}.png", timeout=300)
            except Exception as exc:
                errors[v] = str(exc).splitlines()[0]
                log(f"    {v:8s} FAILED: {errors[v]}")
                continue
            walls[v].append(wall)
            rss[v] = max(rss.get(v, 0.0), peak)
    out = {}
    for v in cmds:
        if v in errors:
            out[v] = {"error": errors[v]}
        elif walls[v]:
            out[v] = {"median_ms": 1000 * statistics.median(walls[v]), "min_ms": 1000 * min(walls[v]),
                      "frames": len(walls[v]), "peak_rss_mib": rss[v], "ttff_s": None}
            log(f"    {v:8s} median {out[v]['median_ms']:8.1f} ms process start to PNG  peak RSS {rss[v]:6.0f} MiB")
    return out


def measure_turntable(a, size, log) -> dict:
    w, h = size
    args = {"mode": "turntable", "workload": a.turntable_workload, "width": w, "height": h, "samples": a.samples,
            "warmup": 3, "frames": a.turntable_frames, "png_level": a.png_level, "workers": a.png_workers}
    best = None
    for attempt in range(a.retries + 1):
        try:
            res = run_child(sys.executable, args, timeout=900)
        except Exception as exc:
            log(f"    turntable FAILED: {exc}")
            return {"error": str(exc).splitlines()[0]}
        res["ratio"] = res["writer_fps"] / res["render_fps"]
        log(f"    render {res['render_fps']:6.2f} fps, with PngWriter {res['writer_fps']:6.2f} fps "
            f"({res['ratio']:.2f}x), save_png in the loop {res['sync_fps']:6.2f} fps, other load {res['foreign_load']:.2f}")
        if best is None or res["foreign_load"] < best["foreign_load"]:
            best = res
        if res["foreign_load"] <= a.max_foreign_load:
            break
    return best


# ------------------------------------------------------------------------------------
def fmt_ms(r):
    if r is None:
        return "-"
    if "error" in r:
        return "error"
    return f"{r['median_ms']:.1f}"


def ratio(num, den):
    if not num or not den or "error" in num or "error" in den:
        return None
    return num["median_ms"] / den["median_ms"]


def verdict(value, target, at_most: bool):
    if value is None or target is None:
        return "-"
    ok = value <= target if at_most else value >= target
    return "pass" if ok else "**FAIL**"


def report(a, results, turntables, notes, machine, started, elapsed) -> str:
    L = []
    L.append("# Benchmark results")
    L.append("")
    L.append(f"Measured {started:%Y-%m-%d %H:%M} with `python benchmarks/{' '.join(['run.py', *sys.argv[1:]])}` "
             f"in {elapsed / 60:.1f} min.")
    L.append("")
    L += [f"- {m}" for m in machine]
    L.append(f"- Samples: {a.samples} (MSAA) for ours, the floor and pyvista; pyrender always uses 4. "
             f"Frame = render + readback to an (H, W, 4) uint8 numpy array. Median of {a.frames} frames after "
             f"{a.warmup} warm-up frames, best of {a.repeats} interleaved runs (each variant in its own process). "
             f"W5: median of {a.w5_runs} whole processes.")
    L += [f"- {n}" for n in notes]
    L.append("")
    L.append("## Frame time")
    L.append("")
    L.append("| workload | size | floor ms | ours ms | pyrender ms | pyvista ms | ours/floor | pyrender/ours | "
             "pyvista/ours | target | pass/fail |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|")
    for (wl, size), res in results.items():
        f, o, p, pv = res.get("floor"), res.get("ours"), res.get("pyrender"), res.get("pyvista")
        of, po, pvo = ratio(o, f), ratio(p, o), ratio(pv, o)
        t_of, t_po, t_pvo = OURS_OVER_FLOOR.get(wl), PYRENDER_OVER_OURS.get(wl), PYVISTA_OVER_OURS.get(wl)
        target = "; ".join(s for s in (t_of and f"ours/floor <= {t_of:.2f}", t_po and p and f"pyrender/ours >= {t_po:g}",
                                       t_pvo and pv and f"pyvista/ours >= {t_pvo:g}") if s)
        verdicts = [v for v in (verdict(of, t_of, True) if t_of else None,
                                verdict(po, t_po, False) if (t_po and p) else None,
                                verdict(pvo, t_pvo, False) if (t_pvo and pv) else None) if v]
        r2 = lambda x: '-' if x is None else f'{x:.2f}'
        L.append(f"| {wl} {DESCRIPTIONS[wl]} | {size[0]}x{size[1]} | {fmt_ms(f)} | {fmt_ms(o)} | {fmt_ms(p)} | "
                 f"{fmt_ms(pv)} | {r2(of)} | {r2(po)} | {r2(pvo)} | {target or '-'} | {' / '.join(verdicts) or '-'} |")
    L.append("")
    L.append("## Time to first frame and peak memory")
    L.append("")
    L.append("Time to first frame: from before the context is created to the first frame in numpy (context, upload, "
             "shader compile, first draw); the scene is built before. Peak RSS: `ru_maxrss` of each variant's own process.")
    L.append("")
    L.append("| workload | size | first frame floor s | ours s | pyrender s | pyvista s | peak RSS floor MiB | ours MiB | "
             "pyrender MiB | pyvista MiB | ours/floor RSS |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    w3_rows = []
    for (wl, size), res in results.items():
        def tt(v):
            r = res.get(v)
            return "-" if not r or "error" in r or r.get("ttff_s") is None else f"{r['ttff_s']:.2f}"

        def mem(v):
            r = res.get(v)
            return "-" if not r or "error" in r else f"{r['peak_rss_mib']:.0f}"
        o, f = res.get("ours"), res.get("floor")
        rr = o["peak_rss_mib"] / f["peak_rss_mib"] if o and f and "error" not in o and "error" not in f else None
        if wl == "W3" and rr is not None:
            w3_rows.append((size, rr))
        L.append(f"| {wl} | {size[0]}x{size[1]} | {tt('floor')} | {tt('ours')} | {tt('pyrender')} | {tt('pyvista')} | "
                 f"{mem('floor')} | {mem('ours')} | {mem('pyrender')} | {mem('pyvista')} | "
                 f"{'-' if rr is None else f'{rr:.2f}'} |")
    L.append("")
    for size, rr in w3_rows:
        L.append(f"W3 peak RSS at {size[0]}x{size[1]}: ours/floor = {rr:.2f} (target <= {W3_RSS_TARGET}): "
                 f"{verdict(rr, W3_RSS_TARGET, True)}")
    if w3_rows:
        L.append("")
    if turntables:
        L.append("## Turntable")
        L.append("")
        L.append(f"{a.turntable_frames} frames of {a.turntable_workload} with the camera orbiting, written to PNG files "
                 f"(compress level {a.png_level}) in a temporary folder: render only; render with "
                 f"`renderer.io.png_writer.PngWriter(max_workers={a.png_workers})` (encoding overlapped with rendering); "
                 f"render then `save_png` in the loop. Target: with PngWriter >= {TURNTABLE_TARGET} x render only.")
        L.append("")
        L.append("| size | render only fps | PngWriter fps | ratio | save_png in loop fps | one PNG encode+write ms | PNG KiB | target | pass/fail |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---|---|")
        for size, t in turntables.items():
            if "error" in t:
                L.append(f"| {size[0]}x{size[1]} | error: {t['error']} | | | | | | | |")
                continue
            L.append(f"| {size[0]}x{size[1]} | {t['render_fps']:.2f} | {t['writer_fps']:.2f} | {t['ratio']:.2f} | "
                     f"{t['sync_fps']:.2f} | {t['encode_ms']:.1f} | {t['png_kib']:.0f} | >= {TURNTABLE_TARGET} | "
                     f"{verdict(t['ratio'], TURNTABLE_TARGET, False)} |")
        L.append("")
    loads = [r.get("foreign_load", 0) for res in results.values() for r in res.values() if r and "error" not in r
             and r.get("foreign_load") is not None]
    loads += [t.get("foreign_load", 0) for t in turntables.values() if "error" not in t]
    if loads:
        L.append(f"Other processes' share of the CPUs during the kept measurements: at most {max(loads):.2f} "
                 f"(median {statistics.median(loads):.2f}); above ~0.1 the numbers are disturbed.")
        L.append("")
    return "\n".join(L)


def main(argv=None) -> int:
    a = parse_args(argv)
    started = datetime.datetime.now()
    t_start = time.perf_counter()

    def log(msg):
        print(msg, flush=True)

    notes = []
    py, note = peer_python("pyrender", a.python)
    if py and a.samples != 4:
        py, note = None, f"pyrender skipped: it always renders with 4x MSAA, these runs use {a.samples}"
    notes.append(note)
    log(note)
    pvpy, note = peer_python("pyvista", a.pyvista_python)
    notes.append(note)
    log(note)
    python_for = {"floor": sys.executable, "ours": sys.executable, "pyrender": py, "pyvista": pvpy}

    results: dict = {}
    turntables: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-") as tmpdir:
        tmp = Path(tmpdir)
        for wl in a.workloads:
            for size in a.sizes:
                log(f"{wl} {DESCRIPTIONS[wl]} at {size[0]}x{size[1]}")
                if wl == "W5":
                    results[(wl, size)] = measure_w5(a, python_for, size, tmp, log)
                else:
                    results[(wl, size)] = measure_frames(a, python_for, wl, size, log)
        if not a.no_turntable:
            for size in a.turntable_sizes:
                log(f"turntable {a.turntable_workload} at {size[0]}x{size[1]}, {a.turntable_frames} frames")
                turntables[size] = measure_turntable(a, size, log)

    for (wl, _), res in results.items():
        note = next((r.get("variant_note") for r in res.values() if r and r.get("variant_note")), None)
        if note and f"{wl}: {note}" not in notes:
            notes.append(f"{wl}: {note}")
    gl_r, gl_v = gl_strings()
    text = report(a, results, turntables, notes, machine_description(gl_r, gl_v), started,
                  time.perf_counter() - t_start)
    print()
    print(text)
    Path(a.out).write_text(text + "\n")
    log(f"\nwritten to {a.out}")
    if a.json:
        Path(a.json).write_text(json.dumps({"results": {f"{k[0]} {k[1][0]}x{k[1][1]}": v for k, v in results.items()},
                                            "turntable": {f"{k[0]}x{k[1]}": v for k, v in turntables.items()}},
                                           indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
