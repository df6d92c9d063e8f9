"""Reliability: bounded resources, many renderers and threads, determinism, and
interrupted or bad runs that leave no broken output. Soaks are short here; run the
full versions with ``pytest --soak``."""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from renderer import Camera, Material, PointLight, Scene, shapes, transforms as T
from renderer.errors import SceneError

from conftest import REPO, count_live_gl_objects


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def scene_and_camera(angle=0.0):
    scene = Scene(background=(0.1, 0.1, 0.2))
    scene.add(shapes.sphere(0.6, 24, 16), material=Material(diffuse=(0.9, 0.3, 0.2), specular=(1, 1, 1), shininess=40))
    scene.add(shapes.cube(0.4), material=Material(diffuse=(0.2, 0.6, 0.9)), matrix=T.translate(0.8, 0, 0))
    scene.add(PointLight((2, 2, 3), (1, 1, 1)))
    eye = (3 * np.sin(np.radians(angle)), 0.5, 3 * np.cos(np.radians(angle)))
    return scene, Camera.perspective(40).look_at(eye, (0, 0, 0), (0, 1, 0))


def render_once(angle=0.0, size=(48, 40), samples=1):
    from renderer.render.offscreen import OffscreenRenderer

    scene, camera = scene_and_camera(angle)
    with OffscreenRenderer(*size, samples=samples) as r:
        return r.render(scene, camera)


def test_create_render_close_cycles_keep_memory_bounded(gl_available, request):
    from renderer.gl.context import POOL_SIZE, pooled_context_count
    from renderer.render.offscreen import OffscreenRenderer

    cycles = 1000 if request.config.getoption("--soak") else 150
    scene, camera = scene_and_camera()
    first = None
    fresh = None
    for i in range(cycles):
        with OffscreenRenderer(64, 64, samples=1, backend="egl") as r:
            if i in (0, cycles - 1):  # what a new renderer holds, before and after the cycles
                with r.ctx:
                    counts = count_live_gl_objects(r.ctx)
                fresh = fresh or counts
                assert counts == fresh
            r.render(scene, camera)
        if i == 20:  # after warm-up
            gc.collect()
            first = rss_mb()
    gc.collect()
    growth = rss_mb() - first
    print(f"{cycles} create/render/close cycles: resident memory grew {growth:.2f} MB after warm-up")
    assert growth < 3.0
    assert pooled_context_count() <= POOL_SIZE * 2
    print(f"GL objects of a new renderer: {fresh}")
    assert fresh["Framebuffer"] == 1 and fresh["Buffer"] == 0 and fresh["Program"] == 0


def test_many_frames_in_one_renderer_keep_memory_and_gl_objects_bounded(make_renderer, request):
    frames = 10_000 if request.config.getoption("--soak") else 1000
    r = make_renderer(64, 64, backend="egl")
    scene, camera = scene_and_camera()
    for _ in range(50):
        r.render(scene, camera)
    gc.collect()
    first = rss_mb()
    with r.ctx:
        before = count_live_gl_objects(r.ctx)
    for i in range(frames):
        scene.nodes[1].matrix = T.translate(0.8, 0, 0) @ T.rotate((0, 1, 0), i)
        r.render(scene, camera)
    gc.collect()
    growth = rss_mb() - first
    print(f"{frames} frames: resident memory grew {growth:.2f} MB")
    assert growth < 2.0
    with r.ctx:
        assert count_live_gl_objects(r.ctx) == before  # nothing made per frame is left behind
    assert len(r._frames.drawer.meshes) == 2 and len(r._frames.drawer.programs) == 2  # one variant and its spot-light twin


def test_dropped_meshes_release_their_gl_objects(make_renderer):
    r = make_renderer(32, 32, backend="egl")
    _, camera = scene_and_camera()
    with r.ctx:
        before = count_live_gl_objects(r.ctx)
    for i in range(50):
        scene = Scene()
        scene.add(shapes.sphere(0.5, 8 + i % 5, 8), material=Material(diffuse=(1, 1, 1)))
        r.render(scene, camera)
        del scene
        gc.collect()
    r.render(Scene(), camera)
    assert len(r._frames.drawer.meshes) == 0
    assert r._frames.drawer.meshes.uploads == 50
    with r.ctx:
        after = count_live_gl_objects(r.ctx)
    # only the programs compiled on the first frame remain (a variant and its spot twin)
    assert after == {**before, "Program": before["Program"] + len(r._frames.drawer.programs),
                     "Buffer": before["Buffer"] + 1}  # and the lights' uniform buffer


def test_several_renderers_alive_at_once_each_render_correctly(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    expected = {a: render_once(a) for a in (0, 40, 80)}
    renderers = {a: OffscreenRenderer(48, 40, samples=1) for a in expected}
    try:
        for _ in range(3):
            for angle, r in renderers.items():
                scene, camera = scene_and_camera(angle)
                assert np.array_equal(r.render(scene, camera), expected[angle])
    finally:
        for r in renderers.values():
            r.close()


def test_renderers_in_several_threads(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    angles = (0, 30, 60, 90)
    expected = {a: render_once(a) for a in angles}
    errors = []

    def own_renderer(angle):
        try:
            with OffscreenRenderer(48, 40, samples=1) as r:
                scene, camera = scene_and_camera(angle)
                for _ in range(5):
                    assert np.array_equal(r.render(scene, camera), expected[angle])
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=own_renderer, args=(a,)) for a in angles]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors

    # one renderer shared by several threads: calls are serialized, each correct
    shared = OffscreenRenderer(48, 40, samples=1)
    try:
        def use_shared(angle):
            try:
                scene, camera = scene_and_camera(angle)
                for _ in range(5):
                    assert np.array_equal(shared.render(scene, camera), expected[angle])
            except BaseException as exc:
                errors.append(exc)

        threads = [threading.Thread(target=use_shared, args=(a,)) for a in angles]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        shared.close()
    assert not errors, errors


def _render_in_worker(angle):
    return render_once(angle)


def test_a_process_pool_of_renderers(gl_available):
    angles = [0, 45, 90, 135]
    expected = [render_once(a) for a in angles]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        images = pool.map(_render_in_worker, angles)
    for got, want in zip(images, expected):
        assert np.array_equal(got, want)


def test_the_same_scene_gives_identical_bytes_in_one_process_and_in_two(gl_available, tmp_path):
    a, b = render_once(20, samples=4), render_once(20, samples=4)
    assert np.array_equal(a, b)
    outs = []
    for k in range(2):
        out = tmp_path / f"o{k}.png"
        res = subprocess.run([sys.executable, "-m", "renderer", "render", str(REPO / "scenes" / "spheres.txt"),
                              "-o", str(out), "--size", "120x90"], capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_ctrl_c_during_a_render_leaves_no_file(gl_available, tmp_path, shared_dir):
    out = tmp_path / "big.png"
    proc = subprocess.Popen([sys.executable, "-m", "renderer", "render",
                             str(shared_dir / "hw3" / "hw3-submissionscenes" / "scene5.test"), "-o", str(out),
                             "--size", "3000x2000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the render finished before the interrupt")
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert os.listdir(tmp_path) == []  # neither the image nor a temporary file


@pytest.mark.parametrize("content,match", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles"),
    ("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "NaN|no triangles"),
])
def test_bad_meshes_are_scene_errors(tmp_path, content, match):
    from renderer.loaders.scene_file import parse_scene

    (tmp_path / "m.obj").write_text(content)
    with pytest.raises(SceneError, match=match) as info:
        parse_scene("camera 0 0 3 0 0 0 0 1 0 40\nmesh m.obj\n", path=str(tmp_path / "s.txt"))
    assert "s.txt:2:" in str(info.value)
