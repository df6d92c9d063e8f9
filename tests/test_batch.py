"""Many renders: jobs files, ``renderer batch``, resume, interrupts, worker crashes,
``render_many`` with any executor, progress, and the turntable's orbit."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image

from cli_inproc import run_cli
from conftest import REPO
from renderer.math import transforms
from renderer.render.batch import OUTPUTS, OutputKind, png_complete, register_output, render_many

SCENES = REPO / "scenes"
TESTS = REPO / "tests"


def run(*args, cwd=None):
    """``renderer ARGS`` in this process (tests/cli_inproc.py), from ``cwd`` (default:
    the checkout). With ``--workers 2`` the batch still spawns its worker processes
    (from this one: they find tests/batch_scenes.py on the sys.path spawn hands them);
    only the tests of the batch process itself (its signals) start it as a child."""
    return run_cli(*args, cwd=cwd or REPO)


def cli_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(TESTS), env.get("PYTHONPATH", "")])
    return env


def write_jobs(path: Path, jobs) -> Path:
    path.write_text("".join((j if isinstance(j, str) else json.dumps(j)) + "\n" for j in jobs))
    return path


def no_temporary_files(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.startswith(".") and ".tmp" in p.name]


# -------------------------------------------------------------------------------------


def test_good_and_bad_jobs_then_a_rerun_skips_what_is_done_and_redoes_a_truncated_file(gl_available, tmp_path):
    jobs = write_jobs(tmp_path / "jobs.jsonl", [
        {"scene": str(SCENES / "spheres.txt"), "size": [80, 60], "samples": 1, "output": "out/spheres.png",
         "outputs": ["color", "depth"]},
        {"scene": str(SCENES / "teapot_room.txt"), "size": [80, 60], "path": {"kind": "orbit", "frames": 4},
         "output": "out/teapot_{frame:02d}.png"},
        {"scene": "nowhere.txt", "output": "out/nowhere.png"},
        {"scene": str(SCENES / "spheres.txt"), "outputs": ["motion"], "output": "out/n.png"},
        "{this is not json",
        {"scene": str(SCENES / "spheres.txt"), "sampels": 4, "output": "out/typo.png"},
        {"scene": "batch_scenes:raises", "output": "out/raises.png"},
    ])
    res = run("batch", jobs, "--workers", "2")
    assert res.returncode == 1, res.stderr  # some failed
    out = tmp_path / "out"
    good = ["spheres.png", "spheres.depth.png"] + [f"teapot_{i:02d}.png" for i in range(4)]
    assert sorted(p.name for p in out.iterdir()) == sorted(good)
    assert all(png_complete(out / name) for name in good)
    err = res.stderr
    assert "Traceback" not in err
    assert "jobs.jsonl:3: " in err and "nowhere.txt" in err and "not found" in err
    assert "jobs.jsonl:4: unknown output 'motion': this renderer writes color, depth, distance, normals, instance" \
        in err
    assert "jobs.jsonl:5: not valid JSON" in err
    assert "jobs.jsonl:6: unknown field 'sampels'" in err
    assert "jobs.jsonl:7: ValueError: this factory always fails" in err
    summary = res.stdout.strip().splitlines()[-1]
    assert summary.startswith("renderer batch: 5 done, 0 skipped, 5 failed in ") and "frames/s" in summary

    before = {name: (out / name).read_bytes() for name in good}
    stamps = {name: (out / name).stat().st_mtime_ns for name in good}
    victim = out / "teapot_02.png"
    victim.write_bytes(before["teapot_02.png"][:-20])  # cut short, as a crash or a full disk would leave it
    assert not png_complete(victim)
    res = run("batch", jobs, "--workers", "2")
    assert res.returncode == 1
    assert "renderer batch: 1 done, 4 skipped, 5 failed" in res.stdout  # counted in frames
    assert victim.read_bytes() == before["teapot_02.png"]  # rendered again, the same bytes
    for name in good:
        if name != "teapot_02.png":
            assert (out / name).stat().st_mtime_ns == stamps[name]  # not touched

    # Only the good jobs: the exit status says all is well; --overwrite renders all again.
    ok = write_jobs(tmp_path / "ok.jsonl", json.loads("[" + ",".join(jobs.read_text().splitlines()[:2]) + "]"))
    res = run("batch", ok, "--workers", "1", "--quiet")
    assert res.returncode == 0 and "0 done, 5 skipped, 0 failed" in res.stdout and res.stderr == ""
    res = run("batch", ok, "--workers", "1", "--overwrite")
    assert res.returncode == 0 and "5 done, 0 skipped, 0 failed" in res.stdout


def test_a_missing_or_empty_jobs_file_is_one_line_and_exit_2(tmp_path):
    res = run("batch", tmp_path / "none.jsonl")
    assert res.returncode == 2 and "jobs file not found" in res.stderr and "Traceback" not in res.stderr
    (tmp_path / "empty.jsonl").write_text("\n# nothing here\n")
    res = run("batch", tmp_path / "empty.jsonl")
    assert res.returncode == 2 and "no jobs" in res.stderr


def test_batch_images_are_byte_identical_to_renderer_render(gl_available, tmp_path):
    cases = [("spheres.txt", "96x72", 4, True), ("teapot_room.txt", "90x60", 1, False),
             ("teapot_room.txt", "64x64", 4, False)]
    jobs = []
    for k, (scene, size, samples, depth) in enumerate(cases):
        w, h = map(int, size.split("x"))
        job = {"scene": str(SCENES / scene), "size": [w, h], "samples": samples, "output": f"batch/{k}.png"}
        args = ["render", SCENES / scene, "-o", tmp_path / f"single_{k}.png", "--size", size, "--samples", samples]
        if depth:
            job["outputs"] = ["color", "depth"]
            args += ["--depth", tmp_path / f"single_{k}.depth.png"]
        jobs.append(job)
        res = run(*args)
        assert res.returncode == 0, res.stderr
    jobs.append({"scene": str(SCENES / "spheres.txt"), "size": [96, 72], "shading": "flat",
                 "illumination": "phong", "srgb": True, "output": "batch/x.png"})
    res = run("render", SCENES / "spheres.txt", "-o", tmp_path / "single_x.png", "--size", "96x72", "--shading",
              "flat", "--illumination", "phong", "--srgb")
    assert res.returncode == 0, res.stderr
    res = run("batch", write_jobs(tmp_path / "jobs.jsonl", jobs), "--workers", "2")
    assert res.returncode == 0, res.stderr
    for k in range(len(cases)):
        assert (tmp_path / "batch" / f"{k}.png").read_bytes() == (tmp_path / f"single_{k}.png").read_bytes()
    assert (tmp_path / "batch" / "0.depth.png").read_bytes() == (tmp_path / "single_0.depth.png").read_bytes()
    assert (tmp_path / "batch" / "x.png").read_bytes() == (tmp_path / "single_x.png").read_bytes()


def test_render_many_returns_images_in_job_order_on_any_executor(gl_available, make_renderer):
    from renderer.loaders.scene_file import load_scene
    from renderer.scene.camera_paths import Orbit

    jobs = [{"scene": str(SCENES / "teapot_room.txt"), "size": [48, 36], "samples": 1,
             "path": {"kind": "orbit", "frames": 3}, "outputs": ["color", "depth"]},
            {"scene": str(SCENES / "spheres.txt"), "size": [40, 30], "samples": 1,
             "camera": {"eye": [0, -5, 4], "center": [0, 0, 0.5], "up": [0, 0, 1], "fovy": 50}},
            {"scene": "batch_scenes:not_a_scene"}]
    scene = load_scene(SCENES / "teapot_room.txt")
    r = make_renderer(48, 36, samples=1)
    want = []
    for cam in Orbit(3).cameras(scene, 48 / 36):
        want.append((r.render(scene, cam), r.render_depth(scene, cam)))
    spheres = load_scene(SCENES / "spheres.txt")
    from renderer.scene.camera_paths import camera_from_dict

    r2 = make_renderer(40, 30, samples=1)
    want_spheres = r2.render(spheres, camera_from_dict(jobs[1]["camera"]), method="auto")  # HW3: ray-traced
    for executor in (None, cf.ThreadPoolExecutor(2)):
        res = render_many(jobs, executor, workers=1)
        assert [(x.job, x.frame, x.status) for x in res] == [(0, 0, "done"), (0, 1, "done"), (0, 2, "done"),
                                                              (1, 0, "done"), (2, 0, "failed")]
        for x, (color, depth) in zip(res[:3], want):
            assert np.array_equal(x.images["color"], color)
            assert np.array_equal(x.images["depth"], depth)
        assert np.array_equal(res[3].images["color"], want_spheres)
        assert "returned int, not a Scene" in res[4].error
        assert res.done == 4 and res.failed == 1 and not res.ok
        if executor is not None:
            executor.shutdown()


def test_relative_paths_in_a_jobs_file_are_taken_from_its_folder(gl_available, tmp_path):
    folder = tmp_path / "project"
    folder.mkdir()
    (folder / "scene.txt").write_text((SCENES / "spheres.txt").read_text())
    jobs = write_jobs(folder / "jobs.jsonl", [{"scene": "scene.txt", "size": [32, 24], "output": "renders/a.png"}])
    res = run("batch", jobs, "--workers", "1", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert png_complete(folder / "renders" / "a.png", (32, 24))


def test_jobs_writing_one_file_are_refused(gl_available, tmp_path):
    jobs = [{"scene": str(SCENES / "spheres.txt"), "size": [16, 16], "output": str(tmp_path / "same.png")},
            {"scene": str(SCENES / "teapot_room.txt"), "size": [16, 16], "output": str(tmp_path / "same.png")},
            {"scene": str(SCENES / "spheres.txt"), "path": {"kind": "orbit", "frames": 3},
             "output": str(tmp_path / "f.png")}]
    res = render_many(jobs, workers=1)
    assert [x.status for x in res] == ["done", "failed", "failed"]
    assert "which job 0 also writes" in res[1].error
    assert "must contain {frame}: this path has 3 frames" in res[2].error


def wait_for(condition, proc, what: str, hang: float = 600.0):
    """Wait until ``condition()`` holds (a state of the batch, not a time); fail at
    once if ``proc`` ends first. ``hang`` only stops a test that would hang."""
    deadline = time.monotonic() + hang
    while not condition():
        if proc.poll() is not None:
            _, err = proc.communicate()
            raise AssertionError(f"the batch ended (exit {proc.returncode}) before {what}: {err}")
        assert time.monotonic() < deadline, f"no {what} after {hang:.0f} s"
        time.sleep(0.02)


def default_sigint():
    """In the child, before it runs: Ctrl-C's default action, as a terminal's
    foreground job has it (a background job of a non-interactive shell inherits
    SIGINT ignored, and Python then keeps ignoring it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_an_interrupted_batch_leaves_no_partial_files(gl_available, tmp_path):
    """Ctrl-C (to the whole process group, as a terminal sends it) and SIGTERM (to
    the batch alone, as a job scheduler would) while both workers are inside a
    frame: the batch starts nothing new, lets the frames it handed out finish
    whole, says why it stopped, leaves no partial or temporary file, and a rerun
    renders the rest. The signal comes at a state, not after a time, so that no
    machine is too slow or too fast for it: batch_scenes.gated holds every frame
    from the fourth on until the test, having sent the signal, opens the gate."""
    frames, hold_from = 20, 3
    camera = {"eye": [0, 0, 4], "center": [0, 0, 0], "up": [0, 1, 0], "fovy": 40}
    jobs = write_jobs(tmp_path / "jobs.jsonl", [
        {"scene": "batch_scenes:gated", "scene_args": {"index": i, "hold_from": hold_from}, "size": [64, 48],
         "samples": 1, "camera": camera, "output": f"out/{i:02d}.png"} for i in range(frames)])
    out = tmp_path / "out"
    for how in ("ctrl-c", "sigterm"):
        gate = tmp_path / f"gate-{how}"
        gate.mkdir()
        before = sorted(out.glob("*.png"))
        proc = subprocess.Popen([sys.executable, "-m", "renderer", "batch", str(jobs), "--workers", "2"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env={**cli_env(), "BATCH_GATE": str(gate)}, start_new_session=True,
                                preexec_fn=default_sigint)
        try:
            wait_for(lambda: len(list(gate.glob("waiting-*"))) == 2, proc, "both workers inside a frame")
            held = {int(p.name.split("-")[1]) for p in gate.glob("waiting-*")}
            at_signal = sorted(out.glob("*.png"))
            # the first run has written the frames before the gate, the second nothing (all it has left is held)
            first = [f"{i:02d}.png" for i in range(hold_from)]
            assert [p.name for p in at_signal] == (first if how == "ctrl-c" else [p.name for p in before])
            if how == "ctrl-c":
                os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends the whole group
            else:
                proc.send_signal(signal.SIGTERM)  # to the batch process alone
            (gate / "open").touch()  # the frames in flight go on
            _, err = proc.communicate(timeout=600)  # only against a hang
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if how == "ctrl-c":
            assert proc.returncode == 130 and "interrupted" in err, err
        else:
            assert proc.returncode == 128 + signal.SIGTERM and "terminated (SIGTERM)" in err, err
        assert "Traceback" not in err
        files = sorted(out.glob("*.png"))
        # the held frames finish; beyond them only what the batch had already handed
        # its workers (it keeps 2 frames a worker in flight): nothing started after
        finished = {int(f.stem) for f in files if f not in at_signal}
        print(f"{how}: frames held {sorted(held)}, finished after the signal {sorted(finished)}")
        assert held <= finished and len(finished) <= 4 and len(files) < frames, (held, finished)
        assert all(png_complete(f, (64, 48)) for f in files)
        assert no_temporary_files(tmp_path)
    res = run("batch", jobs, "--workers", "2", "--quiet")  # and the rest resumes (no gate: nothing held)
    assert res.returncode == 0 and f"{frames - len(files)} done, {len(files)} skipped" in res.stdout, res.stdout


def test_a_worker_that_dies_fails_its_frame_and_the_others_go_on(gl_available, tmp_path):
    jobs = [{"scene": str(SCENES / "spheres.txt"), "size": [32, 24], "path": {"kind": "orbit", "frames": 3},
             "output": str(tmp_path / "a_{frame}.png")},
            {"scene": "batch_scenes:crash", "output": str(tmp_path / "crash.png")},
            {"scene": str(SCENES / "teapot_room.txt"), "size": [32, 24], "path": {"kind": "orbit", "frames": 3},
             "output": str(tmp_path / "b_{frame}.png")}]
    res = render_many(jobs, workers=2)
    assert [(x.job, x.status) for x in res] == [(0, "done")] * 3 + [(1, "failed")] + [(2, "done")] * 3
    assert "worker process died" in res[3].error
    assert not (tmp_path / "crash.png").exists() and no_temporary_files(tmp_path)


def test_more_outputs_plug_in(gl_available, tmp_path):
    def render_inverse(r, scene, camera, task):
        return 255 - r.render(scene, camera)[:, :, :3]

    def write(path, data):
        from renderer.io.images import save_png

        save_png(path, data)

    register_output(OutputKind("inverse", render_inverse, lambda a, task: a, write, png_complete))
    try:
        res = render_many([{"scene": str(SCENES / "teapot_room.txt"), "size": [32, 24], "outputs": ["color", "inverse"],
                            "output": str(tmp_path / "{output}.png")}], workers=1)
        assert res.ok, res[0].error
        color = np.asarray(Image.open(tmp_path / "color.png"))
        assert np.array_equal(np.asarray(Image.open(tmp_path / "inverse.png")), 255 - color)
    finally:
        del OUTPUTS["inverse"]


def test_progress_is_log_lines_off_a_terminal_and_nothing_when_quiet(gl_available, tmp_path, monkeypatch):
    import io

    from renderer.render import progress

    stream = io.StringIO()
    p = progress.make_progress("auto", total=10, initial=2, stream=stream)
    assert isinstance(p, progress.LogProgress)
    p.interval = 0.0
    for _ in range(3):
        p.update()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3 and lines[-1].startswith("renderer: 5/10 frames (50 %), ") and "frames/s" in lines[-1]

    class Tty(io.StringIO):
        def isatty(self):
            return True

    bar = progress.make_progress("auto", total=4, stream=Tty())
    assert isinstance(bar, progress.BarProgress)  # tqdm, on a terminal
    bar.update(4)
    bar.close()
    assert isinstance(progress.make_progress(None, total=4), progress.NoProgress)

    monkeypatch.setattr(progress, "LOG_INTERVAL", 0.0)
    job = {"scene": str(SCENES / "spheres.txt"), "size": [24, 16], "path": {"kind": "orbit", "frames": 3},
           "output": str(tmp_path / "{frame}.png")}
    jobs = write_jobs(tmp_path / "jobs.jsonl", [job])
    res = run("batch", jobs, "--workers", "1", "--quiet")
    assert res.returncode == 0 and res.stderr == "" and len(res.stdout.splitlines()) == 1


def test_dask_and_tqdm_are_imported_only_when_used():
    code = ("import sys, renderer.render.batch, renderer.cli; "
            "print(sorted(m for m in ('dask', 'distributed', 'tqdm', 'imageio', 'imageio_ffmpeg') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=cli_env())
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_turntable_projected_centre_follows_the_orbit(gl_available, tmp_path):
    """Two markers either side of the scene's centre: in every frame each is drawn where
    the orbit's camera projects it, and the centre projects to the image's middle."""
    import batch_scenes
    from renderer.scene.camera_paths import Orbit

    w, h, frames = 160, 120, 8
    res = run("turntable", "batch_scenes:markers", "--frames", frames, "--size", f"{w}x{h}", "--samples", "4",
              "--elevation", "20", "--workers", "1", "--out-dir", tmp_path / "tt")
    assert res.returncode == 0, res.stderr
    assert f"renderer turntable: {frames} done" in res.stdout
    scene = batch_scenes.markers()
    cams = Orbit(frames, elevation=20).cameras(scene, w / h)
    xs = []
    for i, cam in enumerate(cams):
        img = np.asarray(Image.open(tmp_path / "tt" / f"frame_{i:04d}.png")).astype(float)
        proj = cam.projection_matrix(w / h, 0.1, 100.0)
        centre = transforms.project((0, 0, 0), np.eye(4), cam.view, proj, (0, 0, w, h)).window
        assert np.allclose(centre[:2], (w / 2, h / 2))
        for channel, x in ((0, 1.0), (1, -1.0)):
            weight = img[:, :, channel] * (img[:, :, 2 - 2 * channel] < 40) * (img[:, :, 1 - channel] < 40)
            if weight.sum() < 255 * 4:
                continue  # hidden behind the other marker
            rows, cols = np.indices(weight.shape)
            got = np.array([(cols * weight).sum() / weight.sum() + 0.5, h - ((rows * weight).sum() / weight.sum()
                                                                              + 0.5)])
            want = transforms.project((x, 0, 0), np.eye(4), cam.view, proj, (0, 0, w, h)).window[:2]
            assert np.allclose(got, want, atol=0.75), (i, channel, got, want)
            if channel == 0:
                xs.append(got[0] - w / 2)
    # the red marker swings from one side of the centre to the other and back
    assert max(xs) > 10 and min(xs) < -10


def test_scheduler_without_dask_says_what_to_install(tmp_path, monkeypatch):
    jobs = write_jobs(tmp_path / "jobs.jsonl", [{"scene": str(SCENES / "spheres.txt"), "output": "a.png"}])
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed: its import fails, loaded or not
    res = run("batch", jobs, "--scheduler", "tcp://127.0.0.1:8786")
    assert res.returncode == 2
    assert "pip install 'cse167-renderer[dask]'" in res.stderr and "Traceback" not in res.stderr


def test_geometry_outputs_are_npy_files_as_renderer_render_writes_them(gl_available, tmp_path, make_renderer):
    from renderer.loaders.scene_file import load_scene
    from renderer.render.batch import npy_complete

    job = {"scene": str(SCENES / "teapot_room.txt"), "size": [48, 36], "samples": 1,
           "outputs": ["color", "depth", "normals", "instance", "distance"], "normal_space": "world",
           "output": str(tmp_path / "f.png")}
    res = render_many([job], workers=1)
    assert res.ok, res[0].error
    names = {o: tmp_path / n for o, n in (("color", "f.png"), ("depth", "f.depth.png"), ("normals", "f.normals.npy"),
                                          ("instance", "f.instance.npy"), ("distance", "f.distance.npy"))}
    assert res[0].files == {o: str(p) for o, p in names.items()}
    scene = load_scene(SCENES / "teapot_room.txt")
    want = make_renderer(48, 36, samples=1).render(scene, outputs=["normals", "instance", "distance"],
                                                   normal_space="world")
    for o in ("normals", "instance", "distance"):
        got = np.load(names[o])
        assert got.dtype == want[o].dtype and np.array_equal(got, want[o], equal_nan=True)
        assert npy_complete(names[o], (48, 36)) and not npy_complete(names[o], (36, 48))
    data = names["normals"].read_bytes()
    names["normals"].write_bytes(data[: len(data) // 2])  # truncated: redone on the next run
    assert not npy_complete(names["normals"])
    again = render_many([job], workers=1)
    assert again.done == 1 and np.array_equal(np.load(names["normals"]), want["normals"], equal_nan=True)
    assert render_many([job], workers=1).skipped == 1


def test_a_task_is_rendered_once_with_every_output_it_asks_for(gl_available, monkeypatch):
    """Colour, depth, normals and ids of a rasterized job: one render() (one colour
    pass and one geometry pass), not one a kind; an HW3 file's colour is still
    ray-traced by itself, and its geometry outputs come from one more render."""
    from renderer.render.offscreen import OffscreenRenderer

    calls = []
    real_render, real_depth = OffscreenRenderer.render, OffscreenRenderer.render_depth

    def render(self, *args, **kwargs):
        calls.append(("render", kwargs.get("outputs")))
        return real_render(self, *args, **kwargs)

    def render_depth(self, *args, **kwargs):
        calls.append(("render_depth", None))
        return real_depth(self, *args, **kwargs)

    monkeypatch.setattr(OffscreenRenderer, "render", render)
    monkeypatch.setattr(OffscreenRenderer, "render_depth", render_depth)
    job = {"scene": str(SCENES / "teapot_room.txt"), "size": [32, 24], "samples": 1,
           "outputs": ["color", "depth", "normals", "instance"]}
    res = render_many([job], workers=1)
    assert res.ok, res[0].error
    assert calls == [("render", ["color", "depth", "normals", "instance"])]
    calls.clear()
    traced = {**job, "scene": str(SCENES / "spheres.txt")}  # HW3: its colour is ray-traced
    res = render_many([traced], workers=1)
    assert res.ok, res[0].error
    assert calls == [("render", None), ("render", ["depth", "normals", "instance"])]


def test_one_worker_writes_on_a_thread_while_the_next_frame_renders_bounded(gl_available, tmp_path, monkeypatch):
    """With one worker the PNGs are compressed and written on a writer thread, at
    most WRITE_AHEAD rendered frames waiting; a write error fails that frame (and
    no other), and the error is reported in its result."""
    import dataclasses
    import threading

    from renderer.errors import OutputError
    from renderer.render import batch

    rendered, written, threads, most, failed = [], [], set(), [0], []
    real_render = batch.render_outputs
    real_write = OUTPUTS["color"].write

    def render_outputs(*args, **kwargs):
        rendered.append(1)
        return real_render(*args, **kwargs)

    def write(path, data):
        threads.add(threading.current_thread().name)
        most[0] = max(most[0], len(rendered) - len(written))
        time.sleep(0.02)  # a slow disk: rendering goes ahead, as far as it may
        if Path(path).name == "0002.png" and not failed:
            failed.append(path)
            written.append(path)  # a write that ends (in an error) is done with its frame too
            raise OutputError(f"cannot write output {path}: no space left on the device")
        real_write(path, data)
        written.append(path)

    monkeypatch.setattr(batch, "render_outputs", render_outputs)
    monkeypatch.setitem(OUTPUTS, "color", dataclasses.replace(OUTPUTS["color"], write=write))
    job = {"scene": str(SCENES / "teapot_room.txt"), "size": [32, 24], "samples": 1,
           "path": {"kind": "orbit", "frames": 8}, "output": str(tmp_path / "{frame:04d}.png")}
    res = render_many([job], workers=1)
    assert res.workers == 1 and res.done == 7 and res.failed == 1
    assert res[2].status == "failed" and "no space left" in res[2].error
    assert threads and all(t.startswith("frame-writer") for t in threads)
    assert 1 < most[0] <= 1 + batch.WRITE_AHEAD  # rendering went ahead of the writes, as far as allowed
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{i:04d}.png" for i in range(8) if i != 2]
    assert all(png_complete(tmp_path / f"{i:04d}.png") for i in range(8) if i != 2)
    again = render_many([job], workers=1)
    assert again.done == 1 and again.skipped == 7  # the failed frame is rendered again


def test_a_batch_fsyncs_once_at_the_end_unless_told_per_file(gl_available, tmp_path, monkeypatch):
    """Files are renamed into place without an fsync each and synced once (every
    file, then its folder) when the batch ends; RENDERER_FSYNC=file syncs each
    before it is put in place."""
    from renderer.io import files

    synced, each = [], []
    real_sync_files, real_fsync = files.sync_files, os.fsync

    def sync_files(paths):
        paths = list(paths)
        synced.extend(paths)
        return real_sync_files(paths)

    def fsync(fd):
        each.append(fd)
        return real_fsync(fd)

    monkeypatch.setattr(files, "sync_files", sync_files)
    monkeypatch.setattr(os, "fsync", fsync)
    job = {"scene": str(SCENES / "teapot_room.txt"), "size": [32, 24], "samples": 1,
           "path": {"kind": "orbit", "frames": 3}, "output": str(tmp_path / "a" / "{frame:04d}.png")}
    assert render_many([job], workers=1).done == 3
    assert sorted(Path(p).name for p in synced) == ["0000.png", "0001.png", "0002.png"]
    assert len(each) == 3 + 1  # at the end: each file once, then the folder
    synced.clear(), each.clear()
    monkeypatch.setenv("RENDERER_FSYNC", "file")
    job["output"] = str(tmp_path / "b" / "{frame:04d}.png")
    assert render_many([job], workers=1).done == 3
    assert synced == [] and len(each) == 3  # before each rename, none after


def test_many_files_are_made_durable_by_one_sync_of_the_file_systems(tmp_path, monkeypatch):
    """From SYNC_ALL_FILES files on, one os.sync() (one journal commit) instead of an
    fsync a file and a folder; fewer are synced one by one."""
    from renderer.io import files

    calls = {"sync": 0, "fsync": 0}
    monkeypatch.setattr(os, "sync", lambda: calls.__setitem__("sync", calls["sync"] + 1))
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.__setitem__("fsync", calls["fsync"] + 1), real_fsync(fd)))
    paths = []
    for i in range(files.SYNC_ALL_FILES):
        paths.append(tmp_path / f"{i}.png")
        paths[-1].write_bytes(b"x")
    assert files.sync_files(paths + [tmp_path / "gone.png"]) == files.SYNC_ALL_FILES
    assert calls == {"sync": 1, "fsync": 0}
    assert files.sync_files(paths[:3]) == 3
    assert calls == {"sync": 1, "fsync": 3 + 1}  # each file, then their folder


def test_a_small_batch_gets_one_worker_a_large_one_a_worker_a_core(monkeypatch):
    from renderer.render import batch

    monkeypatch.setattr(batch, "cores", lambda: 2)
    small = [{"size": [320, 240]}] * 100  # 7.7 M pixels: a dataset of 100 views
    assert batch.default_workers(small) == 1
    assert batch.default_workers([{"size": [1920, 1080]}] * 36) == 2  # 75 M
    assert batch.default_workers([{"size": [320, 240], "method": "pathtrace", "spp": 1024}] * 36) == 2
    assert batch.default_workers([{"size": None}] * 36) == 1  # the default size
    assert batch.default_workers() == 2
