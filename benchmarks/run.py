#!/usr/bin/env python
"""Runs the benchmark suite: every workload with our renderer, the bare-moderngl
floor, pyrender and PyVista (VTK) (each when installed), side by side, and writes a
Markdown report.

    python benchmarks/run.py                      # everything at 4x and 1x, both sizes
    python benchmarks/run.py --quick              # a smoke run of everything, a few minutes
    python benchmarks/run.py --suite              # also time the test suite (minutes)
    python benchmarks/run.py --workloads W1,W3 --sizes 512x512 --out /tmp/r.md
    python benchmarks/run.py --workloads none --no-dataset --no-raytrace   # the first-frame rows only

It ends with one table, "Targets of issue #26": every target with its measured
ratio, its threshold and pass/FAIL. See benchmarks/README.md for what each number
means. Not part of the unit tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))  # this checkout's renderer, before an installed (editable) one

from machine import cpu_model  # noqa: E402
from workloads import DESCRIPTIONS, WORKLOADS  # noqa: E402

VARIANTS = ("floor", "ours", "pyrender", "pyvista")
# The targets of issue #11: ours/floor <= 1.10 on single meshes, <= 1.25 on 1000 objects;
# pyrender/ours >= 2 on single meshes, >= 4 on 1000 objects; faster than PyVista everywhere.
# Issue #26 tightens the 1000-object ones (W2, W6) to ours/floor <= 1.0, at 4x and 1x.
OURS_OVER_FLOOR = {"W1": 1.10, "W2": 1.0, "W3": 1.10, "W4": 1.25, "W6": 1.0}
PYRENDER_OVER_OURS = {"W1": 2.0, "W2": 4.0, "W3": 2.0, "W4": 2.0, "W5": 2.0, "W6": 4.0}
PYVISTA_OVER_OURS = {"W1": 1.0, "W2": 1.0, "W3": 1.0, "W4": 1.0, "W5": 1.0, "W6": 1.0}
TURNTABLE_TARGET = 0.9
W3_RSS_TARGET = 1.2
# The other targets of issue #26.
SECOND_RENDERER_TARGET = 3.0      # second renderer's first frame / its steady frame, at most
FIRST_FRAME_TARGET = 1.0          # pyrender script's process / `renderer render`'s, at least
MANY_TARGET = 1.5                 # ours fps / pyrender loop fps (dataset, turntable), at least
RAYTRACE_TARGET = 1.0             # ours rays/s / Embree's, at least
SUITE_SECONDS = 90.0              # `python3 -m pytest -q`, at most
FULL_HD = (1920, 1080)
RAYTRACE_SCENE = ROOT.parent / "shared" / "cse167x" / "hw3" / "hw3-submissionscenes" / "scene7.test"  # raytrace.py's
TEAPOT_ROOM = ROOT / "scenes" / "teapot_room.txt"
TEAPOT_ROOM_BACKGROUND = (0.08, 0.09, 0.12)  # its `background` line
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


def timed_process(cmd: list[str], out_png: Path | None, timeout: float, env: dict | None = None,
                  check=None) -> tuple[float, float]:
    """Wall time from process start to exit (its files on disk) and its peak RSS
    (MiB). It fails unless the process exits 0 and ``out_png`` (where given) is a
    file that is not empty and ``check()`` (where given) returns None."""
    return timed_command(cmd, timeout, env=env, out_png=out_png, check=check)[:2]


def timed_command(cmd: list[str], timeout: float, env: dict | None = None, out_png: Path | None = None,
                  check=None, cwd: Path = ROOT, allow_failure: bool = False) -> tuple[float, float, str, int]:
    """(wall seconds from start to exit, peak RSS MiB, its stdout, exit status);
    stdout and stderr go to files (no pipe to fill)."""
    if out_png is not None and out_png.exists():
        out_png.unlink()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, env=env or child_env(), cwd=str(cwd))
        deadline = t + timeout
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() > deadline:
                proc.kill()
                proc.wait()
                raise RuntimeError(f"{' '.join(map(str, cmd))} timed out after {timeout:.0f} s")
            time.sleep(0.002)
        wall = time.perf_counter() - t
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout = out.read().decode(errors="replace")
        stderr = err.read().decode(errors="replace")
    problem = None
    if proc.returncode != 0 and not allow_failure:
        problem = f"exit {proc.returncode}"
    elif out_png is not None and (not out_png.exists() or out_png.stat().st_size == 0):
        problem = f"no {out_png.name} written"
    elif check is not None:
        problem = check()
    if problem:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({problem}): {(stderr or stdout).strip()[-500:]}")
    return wall, usage.ru_maxrss / 1024.0, stdout, proc.returncode


def show_command(cmd: list[str], tmp: Path | None = None) -> str:
    """A command as the report shows it: this interpreter as `python`, this
    checkout's files relative to its root, the run's temporary folder as TMP."""
    out = []
    for part in map(str, cmd):
        if part == sys.executable:
            part = "python"
        if tmp is not None:
            part = part.replace(str(tmp), "TMP")
        part = part.replace(str(ROOT) + os.sep, "")
        out.append(part)
    return " ".join(out)


def result_line(stdout: str) -> dict | None:
    for line in stdout.splitlines()[::-1]:
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    return None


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
def parse_size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.lower().split("x"))
    if w <= 0 or h <= 0:
        raise ValueError(text)
    return w, h


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="few frames and runs: a smoke test of the suite")
    p.add_argument("--workloads", default=",".join(WORKLOADS),
                   help="comma-separated subset of W1..W6, or 'none' (no frame-time section)")
    p.add_argument("--sizes", default="512x512,1920x1080", help="comma-separated WxH list (default 512x512,1920x1080)")
    p.add_argument("--samples", default="4,1",
                   help="comma-separated MSAA sample counts (default 4,1). The first is the main one: every "
                        "workload, every variant (pyrender only at 4); each other count runs the workloads of "
                        "--other-samples-workloads with the floor and ours only")
    p.add_argument("--other-samples-workloads", default="W1,W2,W6",
                   help="workloads run at the sample counts after the first (default W1,W2,W6: those with "
                        "ours/floor targets at 4x and 1x in issue #26)")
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
    p.add_argument("--no-turntable", action="store_true", help="skip the in-process PngWriter turntable")
    g = p.add_argument_group("issue #26's other targets")
    g.add_argument("--no-first-frame", action="store_true",
                   help="skip the first-frame rows (second renderer; `renderer render` against the pyrender script)")
    g.add_argument("--first-frame-runs", type=int,
                   help="runs of second_renderer.py and whole processes of each side (default 5, --quick 2)")
    g.add_argument("--second-renderer-size", default="320x240", help="second_renderer.py's --size (default 320x240)")
    g.add_argument("--no-dataset", action="store_true",
                   help="skip `renderer dataset` and `renderer turntable` against the pyrender loop")
    g.add_argument("--dataset-views", type=int,
                   help="views of the dataset and frames of the turntable command (default 100, --quick 20)")
    g.add_argument("--dataset-size", default="320x240", help="their image size (default 320x240)")
    g.add_argument("--dataset-runs", type=int, help="whole-command runs of each side (default 3, --quick 1)")
    g.add_argument("--no-raytrace", action="store_true", help="skip raytrace.py (ours against Embree)")
    g.add_argument("--raytrace-scene", help="raytrace.py's scene (default its own: HW3 scene7)")
    g.add_argument("--raytrace-repeats", type=int, help="raytrace.py --repeats (default 3, --quick 1)")
    g.add_argument("--suite", action="store_true", help="also time the test suite (takes minutes)")
    g.add_argument("--suite-command", default="python3 -m pytest -q",
                   help="the suite's command, run in the repository root (default: python3 -m pytest -q)")
    p.add_argument("--python", help="interpreter with pyrender (default: /tmp/pyrender-venv/bin/python if it "
                   "exists, else this one); 'none' skips pyrender")
    p.add_argument("--pyvista-python", help="interpreter with pyvista (default: /tmp/pyvista-venv/bin/python if it "
                   "exists, else this one); 'none' skips pyvista")
    p.add_argument("--max-foreign-load", type=float, default=0.10,
                   help="re-run a measurement when other processes used more than this share of the CPUs")
    p.add_argument("--retries", type=int,
                   help="re-runs allowed for a measurement disturbed by other load (default 2, --quick 0)")
    p.add_argument("--out", default=str(HERE / "RESULTS.md"), help="Markdown report (default benchmarks/RESULTS.md)")
    p.add_argument("--json", help="also write the raw results as JSON")
    p.add_argument("--readme", metavar="README.md",
                   help="also rewrite the benchmark block of this README (between its run.py markers) from this run")
    p.add_argument("--profile-dir", help="cProfile our renderer's runs into DIR/<workload>_<size>.prof (slows them)")
    a = p.parse_args(argv)

    def workload_list(text, option):
        if text.strip().lower() == "none":
            return []
        names = [w.strip().upper() for w in text.split(",") if w.strip()]
        for w in names:
            if w not in WORKLOADS:
                p.error(f"{option}: unknown workload {w}; choose from {', '.join(WORKLOADS)} (or none)")
        return names

    a.workloads = workload_list(a.workloads, "--workloads")
    a.other_samples_workloads = workload_list(a.other_samples_workloads, "--other-samples-workloads")
    try:
        a.sizes = [parse_size(s) for s in a.sizes.split(",") if s.strip()]
    except ValueError:
        p.error("--sizes must be like 512x512,1920x1080")
    try:
        a.sample_counts = list(dict.fromkeys(int(v) for v in a.samples.split(",") if v.strip()))
        assert a.sample_counts and all(v >= 1 for v in a.sample_counts)
    except (ValueError, AssertionError):
        p.error("--samples must be like 4,1")
    a.samples = a.sample_counts[0]
    try:
        a.turntable_sizes = a.sizes if not a.turntable_sizes else [
            parse_size(s) for s in a.turntable_sizes.split(",") if s.strip()]
    except ValueError:
        p.error("--turntable-sizes must be like 512x512,1920x1080")
    try:
        a.second_renderer_size = parse_size(a.second_renderer_size)
        a.dataset_size = parse_size(a.dataset_size)
    except ValueError:
        p.error("--second-renderer-size and --dataset-size must be like 320x240")
    if a.turntable_workload not in ("W1", "W2", "W3", "W4", "W6"):
        p.error("--turntable-workload must be one of W1..W4, W6")
    q = a.quick
    a.frames = a.frames or (5 if q else 15)
    a.warmup = a.warmup if a.warmup is not None else (1 if q else 2)
    a.repeats = a.repeats or (1 if q else 2)
    a.w5_runs = a.w5_runs or (2 if q else 5)
    a.turntable_frames = a.turntable_frames or (20 if q else 100)
    a.first_frame_runs = a.first_frame_runs or (2 if q else 5)
    a.dataset_views = a.dataset_views or (20 if q else 100)
    a.dataset_runs = a.dataset_runs or (1 if q else 3)
    a.raytrace_repeats = a.raytrace_repeats or (1 if q else 3)
    a.retries = a.retries if a.retries is not None else (0 if q else 2)
    if not 0 <= a.png_level <= 9:
        p.error("--png-level must be 0..9")
    return a


def frame_variants(a, python_for, samples) -> list[str]:
    """The variants run at ``samples``: all that are installed at the main count
    (pyrender only at 4, the only count it renders), the floor and ours at the others."""
    out = []
    for v in VARIANTS:
        if not python_for.get(v):
            continue
        if v in ("pyrender", "pyvista") and samples != a.samples:
            continue
        if v == "pyrender" and samples != 4:
            continue
        out.append(v)
    return out


def measure_frames(a, python_for, workload, size, log, samples=None) -> dict:
    """{variant: best result} for one workload, size and sample count, variants interleaved."""
    w, h = size
    samples = a.samples if samples is None else samples
    best: dict[str, dict] = {}
    variants = frame_variants(a, python_for, samples)
    for rep in range(a.repeats):
        order = variants if rep % 2 == 0 else variants[::-1]
        for v in order:
            args = {"mode": "frames", "variant": v, "workload": workload, "width": w, "height": h,
                    "samples": samples, "warmup": a.warmup, "frames": a.frames, "max_seconds": a.max_seconds}
            if a.profile_dir and v == "ours":
                os.makedirs(a.profile_dir, exist_ok=True)
                suffix = "" if samples == a.samples else f"_{samples}x"
                args["profile"] = os.path.join(a.profile_dir, f"{workload}_{w}x{h}{suffix}.prof")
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
# issue #26's other targets: whole commands and scripts, each its own process


def median_run(runs: list[dict], key: str) -> dict:
    """The run whose ``key`` is the median (the upper of the two middle ones for an
    even count), so that every number reported with it is that one run's."""
    return sorted(runs, key=lambda r: r[key])[len(runs) // 2]


def measure_second_renderer(a, log) -> dict:
    """second_renderer.py --json, ``--first-frame-runs`` times (the median run's
    ratio counts), and once with Mesa's shader cache off."""
    w, h = a.second_renderer_size
    cmd = [sys.executable, str(HERE / "second_renderer.py"), str(TEAPOT_ROOM), "--size", f"{w}x{h}", "--json"]
    runs, cold = [], None
    for k in range(a.first_frame_runs + 1):
        env = child_env()
        if k == a.first_frame_runs:
            env["MESA_SHADER_CACHE_DISABLE"] = "true"
        try:
            _, _, stdout, _ = timed_command(cmd, 300, env=env)
            res = result_line(stdout)
            if res is None:
                raise RuntimeError("second_renderer.py printed no RESULT line")
        except Exception as exc:
            log(f"    second renderer FAILED: {exc}")
            return {"error": str(exc).splitlines()[0]}
        second = res["second"]
        log(f"    {'cold Mesa cache: ' if env.get('MESA_SHADER_CACHE_DISABLE') else ''}renderer 1 first frame "
            f"{res['renderers'][0]['first_frame_ms']:.1f} ms; renderer 2 first frame {second['first_frame_ms']:.1f} ms "
            f"(create {second['create_ms']:.1f} + first render {second['first_render_ms']:.1f}, "
            f"{second['compiled']} programs compiled), steady {second['steady_ms']:.1f} ms: "
            f"{second['first_over_steady']:.2f}x")
        if env.get("MESA_SHADER_CACHE_DISABLE"):
            cold = second
        else:
            runs.append({**second, "first_renderer_first_frame_ms": res["renderers"][0]["first_frame_ms"]})
    best = median_run(runs, "first_over_steady")
    return {"size": [w, h], "runs": runs, "median": best, "cold": cold, "ratio": best["first_over_steady"],
            "command": show_command(cmd)}


def ensure_glb(tmp: Path) -> Path:
    """The teapot room's meshes as the .glb the pyrender scripts read (prepared once)."""
    from pyrender_prepare import write_glb

    glb = tmp / "teapot_room.glb"
    if not glb.exists():
        write_glb(TEAPOT_ROOM, glb)
    return glb


def foreground(image, background) -> "np.ndarray":
    import numpy as np

    bg = np.asarray(background, float) * 255
    return np.abs(image[..., :3].astype(float) - bg).max(axis=-1) > 3


def compare_images(ours: Path, theirs: Path, background) -> str:
    """Sizes, modes and how far the drawn pixels overlap (the pixels off the
    background colour by more than 3 levels in either image)."""
    import numpy as np
    from PIL import Image

    with Image.open(ours) as o, Image.open(theirs) as t:
        desc = f"ours {o.mode} {o.size[0]}x{o.size[1]}, pyrender {t.mode} {t.size[0]}x{t.size[1]}"
        if o.size != t.size:
            return desc + " (sizes differ)"
        fo, ft = foreground(np.asarray(o.convert("RGB")), background), foreground(np.asarray(t.convert("RGB")), background)
        iou = (fo & ft).sum() / max(1, (fo | ft).sum())
        mo, mt = np.asarray(o.convert("RGB")).mean(), np.asarray(t.convert("RGB")).mean()
    return desc + f"; drawn pixels overlap {iou:.3f} (intersection / union); mean level ours {mo:.0f}, pyrender {mt:.0f}"


def measure_first_frame(a, pyr_python, tmp: Path, log) -> dict:
    """`renderer render scenes/teapot_room.txt -o X.png` against the pyrender script
    for the same room, as whole processes: one untimed run of each, then
    ``--first-frame-runs`` of each, interleaved; the medians count."""
    ours_png, pyr_png = tmp / "first_ours.png", tmp / "first_pyrender.png"
    cmds = {"ours": [sys.executable, "-m", "renderer", "render", str(TEAPOT_ROOM.relative_to(ROOT)), "-o", str(ours_png)]}
    if pyr_python:
        cmds["pyrender"] = [pyr_python, str(HERE / "pyrender_teapot_room.py"), str(pyr_png), str(ensure_glb(tmp))]
    walls = {v: [] for v in cmds}
    rss = {}
    errors = {}
    for run in range(a.first_frame_runs + 1):
        for v in (list(cmds) if run % 2 == 0 else list(cmds)[::-1]):
            if v in errors:
                continue
            try:
                wall, peak = timed_process(cmds[v], ours_png if v == "ours" else pyr_png, timeout=300)
            except Exception as exc:
                errors[v] = str(exc).splitlines()[0]
                log(f"    {v:8s} FAILED: {errors[v]}")
                continue
            if run == 0:
                log(f"    {v:8s} untimed warm-up run {wall:.2f} s")
                continue
            walls[v].append(wall)
            rss[v] = max(rss.get(v, 0.0), peak)
    out = {"commands": {v: show_command(c, tmp) for v, c in cmds.items()}, "errors": errors}
    for v in cmds:
        if walls[v]:
            out[v] = {"median_s": statistics.median(walls[v]), "runs_s": walls[v], "peak_rss_mib": rss[v]}
            log(f"    {v:8s} median {out[v]['median_s']:.2f} s process start to PNG ({len(walls[v])} runs), "
                f"peak RSS {rss[v]:.0f} MiB")
    if "ours" in out and "pyrender" in out:
        out["ratio"] = out["pyrender"]["median_s"] / out["ours"]["median_s"]
        try:
            out["images"] = compare_images(ours_png, pyr_png, TEAPOT_ROOM_BACKGROUND)
        except Exception as exc:  # reported, not fatal
            out["images"] = f"not compared: {exc}"
        log(f"    pyrender/ours {out['ratio']:.2f}; {out['images']}")
    return out


def count_files(folder: Path, pattern: str) -> int:
    return sum(1 for f in folder.glob(pattern) if f.is_file() and f.stat().st_size > 0)


def measure_many(a, kind: str, pyr_python, tmp: Path, log) -> dict:
    """`renderer dataset SCENE --views N --size WxH --depth` (kind "dataset") or
    `renderer turntable SCENE --frames N --size WxH` (kind "turntable") against
    pyrender_dataset.py writing the same files for the same cameras, as whole
    commands (process start to the last file written), each into an empty folder;
    ``--dataset-runs`` of each, interleaved; the medians count."""
    import shutil

    from pyrender_prepare import write_views

    n, (w, h) = a.dataset_views, a.dataset_size
    scene = str(TEAPOT_ROOM.relative_to(ROOT))
    ours_dir, pyr_dir = tmp / f"{kind}_ours", tmp / f"{kind}_pyrender"
    if kind == "dataset":
        ours_cmd = [sys.executable, "-m", "renderer", "dataset", scene, "--views", str(n), "--size", f"{w}x{h}",
                    "--depth", "--out", str(ours_dir), "--quiet"]
        expect = [("images/*.png", n), ("depth/*.png", n), ("transforms.json", 1)]
    else:
        ours_cmd = [sys.executable, "-m", "renderer", "turntable", scene, "--frames", str(n), "--size", f"{w}x{h}",
                    "--out-dir", str(ours_dir), "--quiet"]
        expect = [("frame_*.png", n)]
    cmds = {"ours": (ours_cmd, ours_dir)}
    if pyr_python:
        views_json = tmp / f"{kind}_views.json"
        write_views(kind, TEAPOT_ROOM, views_json, pyr_dir, n, (w, h), depth=(kind == "dataset"))
        cmds["pyrender"] = ([pyr_python, str(HERE / "pyrender_dataset.py"), str(views_json), str(ensure_glb(tmp))],
                            pyr_dir)

    def checker(folder):
        def check():
            for pattern, count in expect:
                got = count_files(folder, pattern)
                if got != count:
                    return f"{got} files {pattern} in {folder.name}, not {count}"
            return None
        return check

    walls = {v: [] for v in cmds}
    errors = {}
    for run in range(a.dataset_runs):
        for v in (list(cmds) if run % 2 == 0 else list(cmds)[::-1]):
            if v in errors:
                continue
            cmd, folder = cmds[v]
            shutil.rmtree(folder, ignore_errors=True)
            if v == "pyrender":
                folder.mkdir()
            try:
                wall, _ = timed_process(cmd, None, timeout=1200, check=checker(folder))
            except Exception as exc:
                errors[v] = str(exc).splitlines()[0]
                log(f"    {v:8s} FAILED: {errors[v]}")
                continue
            walls[v].append(wall)
            log(f"    {v:8s} {wall:.2f} s, {n / wall:.1f} frames/s (process start to the last file)")
    out = {"kind": kind, "frames": n, "size": [w, h], "errors": errors,
           "commands": {v: show_command(c[0], tmp) for v, c in cmds.items()}}
    for v in cmds:
        if walls[v]:
            med = statistics.median(walls[v])
            out[v] = {"median_s": med, "fps": n / med, "runs_s": walls[v]}
    if "ours" in out and "pyrender" in out:
        out["ratio"] = out["ours"]["fps"] / out["pyrender"]["fps"]
        out["files"] = compare_many(kind, ours_dir, pyr_dir)
        log(f"    ours/pyrender frames/s {out['ratio']:.2f}; {out['files']}")
    return out


def compare_many(kind: str, ours: Path, theirs: Path) -> str:
    """What the two wrote for view 0: the formats, and for depth how far apart."""
    import numpy as np
    from PIL import Image

    try:
        if kind == "turntable":
            frame = f"frame_{len(list(ours.glob('frame_*.png'))) // 3:04d}.png"
            return f"{frame}: " + compare_images(ours / frame, theirs / frame, TEAPOT_ROOM_BACKGROUND)
        parts = []
        with Image.open(ours / "images" / "0000.png") as o, Image.open(theirs / "images" / "0000.png") as t:
            parts.append(f"images/0000.png: ours {o.mode}, pyrender {t.mode}")
        with Image.open(ours / "depth" / "0000.png") as o, Image.open(theirs / "depth" / "0000.png") as t:
            do, dt = np.asarray(o).astype(float), np.asarray(t).astype(float)
            both = (do > 0) & (dt > 0)
            cover = both.sum() / max(1, ((do > 0) | (dt > 0)).sum())
            diff = np.abs(do - dt)[both]
            parts.append(f"depth/0000.png: ours {o.mode}, pyrender {t.mode}; drawn pixels overlap {cover:.3f}, "
                         f"|depth difference| median {np.median(diff) if diff.size else 0:.0f}, "
                         f"95th percentile {np.percentile(diff, 95) if diff.size else 0:.0f} (1/1000 units)")
        return "; ".join(parts)
    except Exception as exc:  # reported, not fatal
        return f"not compared: {exc}"


def measure_raytrace(a, log) -> dict:
    """raytrace.py --json: ours against Embree (rays per second, wall clock)."""
    cmd = [sys.executable, str(HERE / "raytrace.py"), "--repeats", str(a.raytrace_repeats), "--json"]
    scene = Path(a.raytrace_scene) if a.raytrace_scene else RAYTRACE_SCENE
    if not scene.exists():
        return {"skipped": f"not run: {scene} is missing (the course's HW3 scenes)"}
    cmd.insert(2, str(scene))
    try:
        _, _, stdout, _ = timed_command(cmd, 1800)
    except Exception as exc:
        log(f"    raytrace FAILED: {exc}")
        return {"error": str(exc).splitlines()[0]}
    res = result_line(stdout)
    if res is None:
        return {"error": "raytrace.py printed no RESULT line"}
    res["command"] = show_command(cmd)
    if not res.get("embree"):
        res["skipped"] = "not run: embreex is not installed (pip install embreex)"
        return res
    res["ratio"] = res["ours_rays_per_s"] / res["embree_rays_per_s"]
    log(f"    {Path(res['scene']).name} {res['width']}x{res['height']}: ours {res['ours_rays_per_s'] / 1e6:.2f} M rays/s "
        f"(trace {res['trace_s']:.3f} s), Embree {res['embree_rays_per_s'] / 1e6:.2f} M rays/s "
        f"(trace {res['embree_trace_s']:.3f} s), {res['rays']:,} rays: ours/Embree {res['ratio']:.2f}")
    return res


def measure_suite(a, log) -> dict:
    """The test suite as one whole command, in the repository root."""
    cmd = shlex.split(a.suite_command)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    try:
        wall, _, stdout, rc = timed_command(cmd, 3600, env=env, allow_failure=True)
    except Exception as exc:
        log(f"    suite FAILED: {exc}")
        return {"error": str(exc).splitlines()[0], "command": a.suite_command}
    summary = next((line.strip() for line in stdout.splitlines()[::-1] if line.strip()), "")
    log(f"    {a.suite_command}: {wall:.1f} s, exit {rc}: {summary}")
    return {"wall_s": wall, "exit": rc, "summary": summary, "command": a.suite_command}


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


def r2(x):
    return "-" if x is None else f"{x:.2f}"


def size_text(size) -> str:
    return f"{size[0]}x{size[1]}"


def command_line() -> str:
    return " ".join(["python benchmarks/run.py", *map(shlex.quote, sys.argv[1:])])


def frame_rows(results):
    """(workload, size, samples, {variant: result}) in the order they ran."""
    return [(wl, size, samples, res) for (wl, size, samples), res in results.items()]


def targets_table(a, results, extra) -> list[dict]:
    """One row per target of issue #26: target, measured, ratio, threshold,
    verdict, where it came from."""
    rows = []

    def row(target, measured, value, threshold, ok, source):
        rows.append({"target": target, "measured": measured, "ratio": value, "threshold": threshold,
                     "verdict": "-" if ok is None else ("pass" if ok else "**FAIL**"), "source": source})

    # 1 and 2: ours/floor of W2, W6 (<= 1.0) and W1 (<= 1.10) at 4x and 1x, at every size; 3: at full HD.
    full_hd = []
    for number, wl, name in (("1", "W2", "W2 1000 objects"), ("1", "W6", "W6 1000 nodes, one mesh"),
                             ("2", "W1", "W1 one sphere")):
        limit = OURS_OVER_FLOOR[wl]
        for samples in (4, 1):
            for size in a.sizes:
                label = f"{number}{' + 3' if size == FULL_HD else ''}. {name}: ours/floor, {samples}x, {size_text(size)}"
                source = f"Frame time: {wl} {size_text(size)} {samples}x"
                res = results.get((wl, size, samples))
                if res is None:
                    why = ("--workloads" if wl not in a.workloads else
                           "--samples" if samples not in a.sample_counts else "--other-samples-workloads")
                    row(label, f"not run ({why})", None, f"<= {limit:.2f}", None, source)
                    if size == FULL_HD:
                        full_hd.append(None)
                    continue
                o, f = res.get("ours"), res.get("floor")
                value = ratio(o, f)
                measured = f"ours {fmt_ms(o)} ms, floor {fmt_ms(f)} ms"
                ok = None if value is None else value <= limit
                row(label, measured, value, f"<= {limit:.2f}", ok, source)
                if size == FULL_HD:
                    full_hd.append(ok)
    if FULL_HD not in a.sizes:
        row("3. 1920x1080: the rows of 1 and 2 at full HD", "not run (--sizes without 1920x1080)", None,
            "all pass", None, "Frame time")
    else:
        measured = [ok for ok in full_hd if ok is not None]
        text = f"{sum(measured)} of {len(full_hd)} rows pass" + (
            f", {len(full_hd) - len(measured)} not measured" if len(measured) < len(full_hd) else "")
        # pass: every row measured and passing; FAIL: a row measured and failing; else not decided
        ok = all(measured) if len(measured) == len(full_hd) else (False if not all(measured) else None)
        row("3. 1920x1080: the rows of 1 and 2 at full HD", text, None, "all pass", ok, "Frame time, 1920x1080 rows")

    # 4a: the second renderer's first frame.
    sr = extra.get("second_renderer")
    label = "4a. first frame of a second OffscreenRenderer / its steady frame"
    if sr is None or "skipped" in sr:
        row(label, "not run (--no-first-frame)", None, f"<= {SECOND_RENDERER_TARGET:g}", None, "second_renderer.py")
    elif "error" in sr:
        row(label, f"error: {sr['error']}", None, f"<= {SECOND_RENDERER_TARGET:g}", False, "second_renderer.py")
    else:
        m = sr["median"]
        row(label, f"first frame {m['first_frame_ms']:.1f} ms (create {m['create_ms']:.1f} + first render "
                   f"{m['first_render_ms']:.1f}), steady {m['steady_ms']:.1f} ms; teapot_room "
                   f"{size_text(sr['size'])}, median of {len(sr['runs'])} runs",
            sr["ratio"], f"<= {SECOND_RENDERER_TARGET:g}", sr["ratio"] <= SECOND_RENDERER_TARGET, sr["command"])

    # 4b: `renderer render` against the shortest pyrender script, whole processes.
    ff = extra.get("first_frame")
    label = "4b. `renderer render scenes/teapot_room.txt` end to end: pyrender script time / ours"
    source = "`python -m renderer render scenes/teapot_room.txt -o X.png` vs `pyrender_teapot_room.py X.png`"
    if ff is None or "skipped" in ff:
        row(label, (ff or {}).get("skipped", "not run (--no-first-frame)"), None, f">= {FIRST_FRAME_TARGET:g}",
            None, source)
    elif "ratio" not in ff:
        row(label, "error: " + "; ".join(f"{k}: {v}" for k, v in ff.get("errors", {}).items()) if ff.get("errors")
            else "pyrender not run", None, f">= {FIRST_FRAME_TARGET:g}", False if ff.get("errors") else None, source)
    else:
        row(label, f"ours {ff['ours']['median_s']:.2f} s, pyrender {ff['pyrender']['median_s']:.2f} s "
                   f"(median of {len(ff['ours']['runs_s'])} processes each)",
            ff["ratio"], f">= {FIRST_FRAME_TARGET:g}", ff["ratio"] >= FIRST_FRAME_TARGET, source)

    # 5: dataset and turntable commands against the pyrender loop.
    for kind in ("dataset", "turntable"):
        m = extra.get(kind)
        n, size = a.dataset_views, size_text(a.dataset_size)
        what = (f"`renderer dataset teapot_room --views {n} --size {size} --depth`" if kind == "dataset" else
                f"`renderer turntable teapot_room --frames {n} --size {size}`")
        label = f"5. {what}: ours frames/s / pyrender loop's"
        source = f"Datasets and turntables: {kind}"
        if m is None or "skipped" in m:
            row(label, (m or {}).get("skipped", "not run (--no-dataset)"), None, f">= {MANY_TARGET:g}", None, source)
        elif "ratio" not in m:
            row(label, "error: " + "; ".join(f"{k}: {v}" for k, v in m.get("errors", {}).items()) if m.get("errors")
                else "pyrender not run", None, f">= {MANY_TARGET:g}", False if m.get("errors") else None, source)
        else:
            row(label, f"ours {m['ours']['fps']:.1f} frames/s ({m['ours']['median_s']:.2f} s), pyrender "
                       f"{m['pyrender']['fps']:.1f} frames/s ({m['pyrender']['median_s']:.2f} s); median of "
                       f"{len(m['ours']['runs_s'])} runs",
                m["ratio"], f">= {MANY_TARGET:g}", m["ratio"] >= MANY_TARGET, source)

    # 6: the ray tracer against Embree.
    rt = extra.get("raytrace")
    label = "6. ray tracer: ours rays/s / Embree's (HW3 scene7)"
    if rt is None:
        row(label, "not run (--no-raytrace)", None, f">= {RAYTRACE_TARGET:g}", None, "raytrace.py")
    elif "skipped" in rt:
        row(label, rt["skipped"], None, f">= {RAYTRACE_TARGET:g}", None, "raytrace.py")
    elif "error" in rt:
        row(label, f"error: {rt['error']}", None, f">= {RAYTRACE_TARGET:g}", False, "raytrace.py")
    else:
        row(label, f"ours {rt['ours_rays_per_s'] / 1e6:.2f} M rays/s, Embree {rt['embree_rays_per_s'] / 1e6:.2f} M "
                   f"rays/s ({rt['rays']:,} rays, {Path(rt['scene']).name} {rt['width']}x{rt['height']}, median of "
                   f"{rt['repeats']})", rt["ratio"], f">= {RAYTRACE_TARGET:g}", rt["ratio"] >= RAYTRACE_TARGET,
            rt["command"])

    # 7: the test suite.
    su = extra.get("suite")
    label = "7. the test suite: seconds / 90"
    if su is None:
        row(label, "not run (--suite)", None, "<= 1.00 (90 s)", None, f"`{a.suite_command}`")
    elif "error" in su:
        row(label, f"error: {su['error']}", None, "<= 1.00 (90 s)", False, f"`{su['command']}`")
    else:
        value = su["wall_s"] / SUITE_SECONDS
        row(label, f"{su['wall_s']:.1f} s, exit {su['exit']}: {su['summary']}", value, "<= 1.00 (90 s)",
            value <= 1.0 and su["exit"] == 0, f"`{su['command']}`")
    return rows


def targets_markdown(rows) -> list[str]:
    L = ["| target | measured | ratio | threshold | pass/FAIL | from |", "|---|---|---:|---|---|---|"]
    for r in rows:
        L.append(f"| {r['target']} | {r['measured']} | {r2(r['ratio'])} | {r['threshold']} | {r['verdict']} | "
                 f"{r['source']} |")
    return L


def report(a, results, turntables, notes, machine, started, elapsed, extra=None, target_rows=None) -> str:
    extra = extra or {}
    L = []
    L.append("# Benchmark results")
    L.append("")
    L.append(f"Measured {started:%Y-%m-%d %H:%M} with `{command_line()}` in {elapsed / 60:.1f} min.")
    L.append("")
    L += [f"- {m}" for m in machine]
    L.append(f"- Samples: {', '.join(f'{c}x' for c in a.sample_counts)} (MSAA). At {a.samples}x every workload "
             f"and variant (pyrender only renders 4x); at "
             f"{', '.join(f'{c}x' for c in a.sample_counts[1:]) or '-'} "
             f"{', '.join(w for w in a.other_samples_workloads if w in a.workloads and w != 'W5') or 'no workload'}, "
             f"the floor and ours. "
             f"Frame = render + readback to an (H, W, 4) uint8 numpy array. Median of {a.frames} frames after "
             f"{a.warmup} warm-up frames, best of {a.repeats} interleaved runs (each variant in its own process). "
             f"W5: median of {a.w5_runs} whole processes.")
    L += [f"- {n}" for n in notes]
    L.append("")
    if results:
        L.append("## Frame time")
        L.append("")
        L.append("| workload | size | MSAA | floor ms | ours ms | pyrender ms | pyvista ms | ours/floor | pyrender/ours | "
                 "pyvista/ours | target | pass/fail |")
        L.append("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|")
        for wl, size, samples, res in frame_rows(results):
            f, o, p, pv = res.get("floor"), res.get("ours"), res.get("pyrender"), res.get("pyvista")
            of, po, pvo = ratio(o, f), ratio(p, o), ratio(pv, o)
            t_of, t_po, t_pvo = OURS_OVER_FLOOR.get(wl), PYRENDER_OVER_OURS.get(wl), PYVISTA_OVER_OURS.get(wl)
            target = "; ".join(s for s in (t_of and f"ours/floor <= {t_of:.2f}",
                                           t_po and p and f"pyrender/ours >= {t_po:g}",
                                           t_pvo and pv and f"pyvista/ours >= {t_pvo:g}") if s)
            verdicts = [v for v in (verdict(of, t_of, True) if t_of else None,
                                    verdict(po, t_po, False) if (t_po and p) else None,
                                    verdict(pvo, t_pvo, False) if (t_pvo and pv) else None) if v]
            L.append(f"| {wl} {DESCRIPTIONS[wl]} | {size_text(size)} | {samples}x | {fmt_ms(f)} | {fmt_ms(o)} | "
                     f"{fmt_ms(p)} | {fmt_ms(pv)} | {r2(of)} | {r2(po)} | {r2(pvo)} | {target or '-'} | "
                     f"{' / '.join(verdicts) or '-'} |")
        L.append("")
        L.append("## Time to first frame and peak memory")
        L.append("")
        L.append("Time to first frame: from before the context is created to the first frame in numpy (context, upload, "
                 "shader compile, first draw); the scene is built before. Peak RSS: `ru_maxrss` of each variant's own "
                 "process.")
        L.append("")
        L.append("| workload | size | MSAA | first frame floor s | ours s | pyrender s | pyvista s | peak RSS floor MiB | "
                 "ours MiB | pyrender MiB | pyvista MiB | ours/floor RSS |")
        L.append("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        w3_rows = []
        for wl, size, samples, res in frame_rows(results):
            def tt(v):
                r = res.get(v)
                return "-" if not r or "error" in r or r.get("ttff_s") is None else f"{r['ttff_s']:.2f}"

            def mem(v):
                r = res.get(v)
                return "-" if not r or "error" in r else f"{r['peak_rss_mib']:.0f}"
            o, f = res.get("ours"), res.get("floor")
            rr = o["peak_rss_mib"] / f["peak_rss_mib"] if o and f and "error" not in o and "error" not in f else None
            if wl == "W3" and rr is not None:
                w3_rows.append((size, samples, rr))
            L.append(f"| {wl} | {size_text(size)} | {samples}x | {tt('floor')} | {tt('ours')} | {tt('pyrender')} | "
                     f"{tt('pyvista')} | {mem('floor')} | {mem('ours')} | {mem('pyrender')} | {mem('pyvista')} | "
                     f"{'-' if rr is None else f'{rr:.2f}'} |")
        L.append("")
        for size, samples, rr in w3_rows:
            L.append(f"W3 peak RSS at {size_text(size)}, {samples}x: ours/floor = {rr:.2f} (target <= {W3_RSS_TARGET}): "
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
                L.append(f"| {size_text(size)} | error: {t['error']} | | | | | | | |")
                continue
            L.append(f"| {size_text(size)} | {t['render_fps']:.2f} | {t['writer_fps']:.2f} | {t['ratio']:.2f} | "
                     f"{t['sync_fps']:.2f} | {t['encode_ms']:.1f} | {t['png_kib']:.0f} | >= {TURNTABLE_TARGET} | "
                     f"{verdict(t['ratio'], TURNTABLE_TARGET, False)} |")
        L.append("")
    L += extra_sections(a, extra)
    loads = [r.get("foreign_load", 0) for res in results.values() for r in res.values() if r and "error" not in r
             and r.get("foreign_load") is not None]
    loads += [t.get("foreign_load", 0) for t in turntables.values() if "error" not in t]
    if loads:
        L.append(f"Other processes' share of the CPUs during the kept frame-time and turntable measurements: at most "
                 f"{max(loads):.2f} (median {statistics.median(loads):.2f}); above ~0.1 the numbers are disturbed.")
        L.append("")
    if extra.get("loadavg"):
        before, after = extra["loadavg"]
        L.append(f"Load average (1 min) at the start and the end of the run: {before:.1f}, {after:.1f} (the whole-process "
                 "rows below the frame time have no other-load meter; a load above the run's own ~1-2 means others ran).")
        L.append("")
    if target_rows is not None:
        L.append("## Targets of issue #26")
        L.append("")
        L.append("Every target of issue #26 from this run: ratios are ours/floor (at most the threshold), pyrender's "
                 "time over ours, our frames/s over pyrender's loop's, our rays/s over Embree's (at least the "
                 "threshold), the second renderer's first frame over its steady frame and the suite's seconds over "
                 "90 (at most). `1 + 3` rows are target 1 or 2 at full HD (target 3).")
        L.append("")
        L += targets_markdown(target_rows)
        L.append("")
    return "\n".join(L)


def extra_sections(a, extra) -> list[str]:
    L = []
    sr, ff = extra.get("second_renderer"), extra.get("first_frame")
    if sr is not None or ff is not None:
        L.append("## First frame: a second renderer, a whole `renderer render`")
        L.append("")
    if sr is not None:
        if "error" in sr:
            L.append(f"`second_renderer.py`: error: {sr['error']}")
        else:
            L.append(f"`python benchmarks/second_renderer.py --size {size_text(sr['size'])}` (scenes/teapot_room.txt), "
                     f"{len(sr['runs'])} runs, each its own process: three OffscreenRenderers one after the other; the "
                     "second and third reuse the pooled context and its compiled programs. *First frame* = "
                     "`OffscreenRenderer(...)` + its first `render`; *steady* = the median of 10 renders after the "
                     "first two. Target: the second renderer's first frame <= "
                     f"{SECOND_RENDERER_TARGET:g} x its steady frame (the run with the median ratio counts).")
            L.append("")
            L.append("| run | renderer 1 first frame ms | renderer 2 create ms | first render ms | programs compiled | "
                     "first frame ms | steady ms | first / steady |")
            L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
            for k, r in enumerate(sr["runs"], 1):
                L.append(f"| {k} | {r['first_renderer_first_frame_ms']:.1f} | {r['create_ms']:.1f} | "
                         f"{r['first_render_ms']:.1f} | {r['compiled']} | {r['first_frame_ms']:.1f} | "
                         f"{r['steady_ms']:.1f} | {r['first_over_steady']:.2f} |")
            c = sr.get("cold")
            if c:
                L.append(f"| `MESA_SHADER_CACHE_DISABLE=true` | - | {c['create_ms']:.1f} | {c['first_render_ms']:.1f} | "
                         f"{c['compiled']} | {c['first_frame_ms']:.1f} | {c['steady_ms']:.1f} | "
                         f"{c['first_over_steady']:.2f} |")
        L.append("")
    if ff is not None:
        if "skipped" in ff:
            L.append(f"`renderer render` against the pyrender script: {ff['skipped']}")
        else:
            L.append("Whole processes, process start to PNG written: `renderer render` with the scene file's own size "
                     "(640x480) and 4x MSAA, against `pyrender_teapot_room.py`, the shortest pyrender script for the "
                     "same room (it loads the room's meshes, world matrices and colours from a .glb prepared "
                     "beforehand by `pyrender_prepare.py glb`, adds the file's camera and two lights, renders once at "
                     f"640x480 with pyrender's 4x MSAA and writes the PNG with imageio). One untimed run of each, then "
                     f"{a.first_frame_runs} of each, interleaved; medians. Target: pyrender / ours >= "
                     f"{FIRST_FRAME_TARGET:g}.")
            L.append("")
            L.append("| command | median s | runs s | peak RSS MiB |")
            L.append("|---|---:|---|---:|")
            for v in ("ours", "pyrender"):
                if v in ff:
                    L.append(f"| `{ff['commands'][v]}` | {ff[v]['median_s']:.2f} | "
                             f"{', '.join(f'{t:.2f}' for t in ff[v]['runs_s'])} | {ff[v]['peak_rss_mib']:.0f} |")
                elif v in ff.get("errors", {}):
                    L.append(f"| `{ff['commands'][v]}` | error: {ff['errors'][v]} | | |")
            if "ratio" in ff:
                L.append("")
                L.append(f"pyrender / ours = {ff['ratio']:.2f}. Images: {ff.get('images', '-')}.")
        L.append("")
    many = [(k, extra.get(k)) for k in ("dataset", "turntable") if extra.get(k) is not None]
    if many:
        L.append("## Datasets and turntables: whole commands against a pyrender loop")
        L.append("")
        L.append(f"Process start to the last file written, each run into an empty folder, {a.dataset_runs} runs of each "
                 "side interleaved, medians. Ours: the command as a user types it (its default workers and MSAA). "
                 "pyrender: `pyrender_dataset.py`, one OffscreenRenderer, the camera node moved per view to the same "
                 "cameras (our `RandomViews` / `Orbit` with the commands' defaults, computed beforehand by "
                 "`pyrender_prepare.py` with each view's near/far fitted as ours fits them), the room's meshes from the "
                 "same .glb; it writes the same files: RGB PNGs, 16-bit depth PNGs (depth x 1000) and a "
                 f"transforms.json for the dataset. Target: ours frames/s >= {MANY_TARGET:g} x pyrender's.")
        L.append("")
        L.append("| command | frames | size | ours s | ours frames/s | pyrender s | pyrender frames/s | ours/pyrender |")
        L.append("|---|---:|---|---:|---:|---:|---:|---:|")
        for kind, m in many:
            if "skipped" in m:
                L.append(f"| {kind} | {m['skipped']} | | | | | | |")
                continue
            o, p = m.get("ours"), m.get("pyrender")
            o_s, o_fps = ("error", "-") if not o else (f"{o['median_s']:.2f}", f"{o['fps']:.1f}")
            p_s, p_fps = ("-", "-") if not p else (f"{p['median_s']:.2f}", f"{p['fps']:.1f}")
            L.append(f"| `{m['commands']['ours']}` | {m['frames']} | {size_text(m['size'])} | {o_s} | {o_fps} | "
                     f"{p_s} | {p_fps} | {r2(m.get('ratio'))} |")
        L.append("")
        for kind, m in many:
            for v, err in m.get("errors", {}).items():
                L.append(f"- {kind}, {v}: error: {err}")
            if m.get("files"):
                L.append(f"- {kind}, what each wrote: {m['files']}")
            if "pyrender" in m.get("commands", {}):
                L.append(f"- {kind}, pyrender: `{m['commands']['pyrender']}`")
        L.append("")
    rt = extra.get("raytrace")
    if rt is not None:
        L.append("## Ray tracer against Embree")
        L.append("")
        if "skipped" in rt:
            L.append(rt["skipped"])
        elif "error" in rt:
            L.append(f"error: {rt['error']}")
        else:
            L.append(f"`{rt['command']}`: {Path(rt['scene']).name}, {rt['width']}x{rt['height']}, maxdepth "
                     f"{rt['maxdepth']}, {rt['triangles']:,} triangles; the same Whitted recursion, "
                     f"{rt['rays']:,} rays (the reference's count). Ours: the compute shader, scene buffers cached, "
                     f"trace {rt['trace_s']:.3f} s ({rt['trace_cpu_s']:.3f} CPU s), first render {rt['first_s']:.2f} s, "
                     f"numpy BVH build {rt['bvh_s']:.3f} s. Embree (embreex) + numpy shading: trace "
                     f"{rt['embree_trace_s']:.3f} s ({rt['embree_cpu_s']:.3f} CPU s), BVH build "
                     f"{rt['embree_bvh_s']:.3f} s. Rays/s (wall): ours {rt['ours_rays_per_s'] / 1e6:.2f} M, Embree "
                     f"{rt['embree_rays_per_s'] / 1e6:.2f} M: ours/Embree {rt['ratio']:.2f} (target >= "
                     f"{RAYTRACE_TARGET:g}). Images agree on {rt['agree']:.4%} of pixels within 2 levels.")
        L.append("")
    su = extra.get("suite")
    L.append("## Test suite")
    L.append("")
    if su is None:
        L.append(f"Not run (`--suite` times `{a.suite_command}` in the repository root).")
    elif "error" in su:
        L.append(f"`{su['command']}`: error: {su['error']}")
    else:
        L.append(f"`{su['command']}` in the repository root, one whole command: {su['wall_s']:.1f} s, exit "
                 f"{su['exit']} ({su['summary']}). Target: under {SUITE_SECONDS:g} s.")
    L.append("")
    return L


README_BEGIN = "<!-- benchmarks/run.py --readme: begin -->"
README_END = "<!-- benchmarks/run.py --readme: end -->"


def readme_block(a, results, target_rows, started, machine) -> str:
    """The README's benchmark block: the frame times of every workload, size and
    sample count, and the targets of issue #26, from this run."""
    L = [README_BEGIN, "",
         f"Measured {started:%Y-%m-%d} with `{command_line()}` ({machine[0].split(',')[0].replace('CPU: ', '')}, "
         f"{machine[1].replace('GL: ', '')}):", ""]
    L.append("| workload | size | MSAA | floor ms | ours ms | pyrender ms | PyVista ms | ours/floor | pyrender/ours | "
             "PyVista/ours |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    last = None
    for wl, size, samples, res in frame_rows(results):
        f, o, p, pv = res.get("floor"), res.get("ours"), res.get("pyrender"), res.get("pyvista")
        name = "" if (wl, samples) == last else (f"{wl} {DESCRIPTIONS[wl]}" if samples == a.samples else wl)
        last = (wl, samples)
        L.append(f"| {name} | {size_text(size)} | {samples}x | {fmt_ms(f)} | {fmt_ms(o)} | {fmt_ms(p)} | {fmt_ms(pv)} | "
                 f"{r2(ratio(o, f))} | {r2(ratio(p, o))} | {r2(ratio(pv, o))} |")
    L += ["", "The targets of issue #26, from the same run:", ""]
    L += targets_markdown(target_rows)
    L += ["", README_END]
    return "\n".join(L)


def update_readme(path: Path, block: str) -> None:
    text = path.read_text()
    if README_BEGIN not in text or README_END not in text:
        raise SystemExit(f"{path} has no {README_BEGIN} ... {README_END} block to rewrite")
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    path.write_text(head + block + tail)


def main(argv=None) -> int:
    a = parse_args(argv)
    started = datetime.datetime.now()
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]

    def log(msg):
        print(msg, flush=True)

    notes = []
    # Whole processes start from byte code, as after an install (pip compiles it); where
    # PYTHONDONTWRITEBYTECODE is set, each of our processes would compile the package
    # from source (about 0.15 s) while the peers' installed packages have theirs.
    import compileall

    compileall.compile_dir(str(ROOT / "renderer"), quiet=1)
    notes.append("byte code of renderer/ compiled before the runs (compileall), as an install does")
    py, note = peer_python("pyrender", a.python)
    notes.append(note)
    log(note)
    pvpy, note = peer_python("pyvista", a.pyvista_python)
    notes.append(note)
    log(note)
    if py and 4 not in a.sample_counts and a.workloads:
        notes.append(f"pyrender's frame times not measured: it always renders with 4x MSAA, these runs use "
                     f"{', '.join(map(str, a.sample_counts))}")
    python_for = {"floor": sys.executable, "ours": sys.executable, "pyrender": py, "pyvista": pvpy}

    results: dict = {}
    turntables: dict = {}
    extra: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-") as tmpdir:
        tmp = Path(tmpdir)
        for samples in a.sample_counts:
            for wl in a.workloads:
                if samples != a.samples and (wl == "W5" or wl not in a.other_samples_workloads):
                    continue
                for size in a.sizes:
                    log(f"{wl} {DESCRIPTIONS[wl]} at {size_text(size)}, {samples}x")
                    if wl == "W5":
                        results[(wl, size, samples)] = measure_w5(a, python_for, size, tmp, log)
                    else:
                        results[(wl, size, samples)] = measure_frames(a, python_for, wl, size, log, samples)
        if not a.no_turntable:
            for size in a.turntable_sizes:
                log(f"turntable {a.turntable_workload} at {size_text(size)}, {a.turntable_frames} frames")
                turntables[size] = measure_turntable(a, size, log)
        no_pyrender = {"skipped": "not run: no pyrender (see the notes: --python, or not importable)"} if not py else None
        if not a.no_first_frame:
            log(f"second renderer: second_renderer.py --size {size_text(a.second_renderer_size)}, "
                f"{a.first_frame_runs} runs + 1 with a cold Mesa cache")
            extra["second_renderer"] = measure_second_renderer(a, log)
            log(f"first frame: `renderer render scenes/teapot_room.txt` against pyrender_teapot_room.py, "
                f"{a.first_frame_runs} processes each")
            extra["first_frame"] = measure_first_frame(a, py, tmp, log)
            if no_pyrender and "ratio" not in extra["first_frame"]:
                extra["first_frame"].update(no_pyrender)
        if not a.no_dataset:
            for kind in ("dataset", "turntable"):
                log(f"{kind} command against pyrender_dataset.py: {a.dataset_views} frames at "
                    f"{size_text(a.dataset_size)}, {a.dataset_runs} runs each")
                extra[kind] = measure_many(a, kind, py, tmp, log)
                if no_pyrender and "ratio" not in extra[kind]:
                    extra[kind].update(no_pyrender)
        if not a.no_raytrace:
            log(f"ray tracer against Embree: raytrace.py --repeats {a.raytrace_repeats}")
            extra["raytrace"] = measure_raytrace(a, log)
        if a.suite:
            log(f"test suite: {a.suite_command}")
            extra["suite"] = measure_suite(a, log)
    extra["loadavg"] = (load_start, os.getloadavg()[0])

    for (wl, _, _), res in results.items():
        note = next((r.get("variant_note") for r in res.values() if r and r.get("variant_note")), None)
        if note and f"{wl}: {note}" not in notes:
            notes.append(f"{wl}: {note}")
    gl_r, gl_v = gl_strings()
    machine = machine_description(gl_r, gl_v)
    rows = targets_table(a, results, extra)
    text = report(a, results, turntables, notes, machine, started, time.perf_counter() - t_start, extra, rows)
    print()
    print(text)
    Path(a.out).write_text(text + "\n")
    log(f"\nwritten to {a.out}")
    if a.json:
        Path(a.json).write_text(json.dumps({
            "results": {f"{k[0]} {size_text(k[1])} {k[2]}x": v for k, v in results.items()},
            "turntable": {size_text(k): v for k, v in turntables.items()},
            **{k: v for k, v in extra.items()}, "targets": rows}, indent=1, default=str))
    if a.readme:
        update_readme(Path(a.readme), readme_block(a, results, rows, started, machine))
        log(f"README block rewritten in {a.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
