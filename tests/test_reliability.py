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


SIZE = (64, 48)
# Marker colours: pure primaries and secondaries, which nothing else in the scene can
# produce exactly (its lit sphere and cube have every channel above 0, and the
# background is (26, 26, 51)).
PALETTE = [(0, 1, 1), (1, 0, 1), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 0)]


def markers(k: int):
    """Two small self-lit spheres for scene ``k``: (position in the camera's frame,
    colour). They stand 1.5 and 1.7 units before the camera, in front of everything
    else (nothing of the sphere and cube comes nearer than 1.89), at places and in
    colours that differ from one ``k`` to the next."""
    return [((-0.45 + 0.12 * k, 0.28 - 0.04 * k, -1.5), PALETTE[k % 6]),
            ((0.4 - 0.05 * k, -0.3 + 0.1 * k, -1.7), PALETTE[(k + 3) % 6])]


MARKER = shapes.sphere(0.06)


def scene_and_camera(angle=0.0, k=None):
    """A lit sphere and cube seen from ``angle`` degrees about y and, unless ``k``
    is None, scene ``k``'s markers (see :func:`markers`), placed through the inverse
    of this camera's view."""
    scene = Scene(background=(0.1, 0.1, 0.2))
    scene.add(shapes.sphere(0.6, 24, 16), material=Material(diffuse=(0.9, 0.3, 0.2), specular=(1, 1, 1), shininess=40))
    scene.add(shapes.cube(0.4), material=Material(diffuse=(0.2, 0.6, 0.9)), matrix=T.translate(0.8, 0, 0))
    scene.add(PointLight((2, 2, 3), (1, 1, 1)))
    eye = (3 * np.sin(np.radians(angle)), 0.5, 3 * np.cos(np.radians(angle)))
    camera = Camera.perspective(40, near=0.5, far=10).look_at(eye, (0, 0, 0), (0, 1, 0))
    to_world = np.linalg.inv(camera.view)
    for position, colour in markers(k) if k is not None else []:
        scene.add(MARKER, material=Material(ambient=(0, 0, 0), emission=colour), matrix=to_world @ T.translate(*position))
    return scene, camera


def check_markers(image, angle=0.0, k=0):
    """Each marker of scene ``k`` is where transforms.project puts its centre for the
    camera at ``angle`` (its centre pixel has exactly the marker's colour), and that
    colour is nowhere else but within 3 pixels of it: an independent expectation
    (the matrices are checked against GL's reference pages in test_transforms), so
    a renderer that draws nothing, ignores the camera, or mixes up another thread's
    scene or camera fails it."""
    _, camera = scene_and_camera(angle, k)
    h, w = image.shape[:2]
    to_world = np.linalg.inv(camera.view)
    for position, colour in markers(k):
        centre = to_world @ np.array([*position, 1.0])
        win = T.project(centre[:3], np.eye(4), camera.view, camera.projection_matrix(w / h), (0, 0, w, h)).window
        col, row = int(win[0]), h - 1 - int(win[1])
        want = tuple(255 * c for c in colour)
        assert tuple(image[row, col, :3]) == want, (angle, k, (row, col), image[row, col, :3], want)
        rows, cols = np.nonzero(np.all(image[:, :, :3] == want, axis=2))
        assert np.all(np.abs(rows - row) <= 3) and np.all(np.abs(cols - col) <= 3), (angle, k, colour)


def render_once(angle=0.0, size=SIZE, samples=1, k=0):
    from renderer.render.offscreen import OffscreenRenderer

    scene, camera = scene_and_camera(angle, k)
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
                # the programs its context keeps compiled (for this scene, after the first cycle)
                assert counts.pop("Program") == len(r._frames.drawer.programs)
                fresh = fresh or counts
                assert counts == fresh
            if i == 1:
                compiled = r._frames.drawer.programs.compiles
            r.render(scene, camera)
            if i == cycles - 1:
                assert r._frames.drawer.programs.compiles == compiled  # the cycles compiled nothing again
        if i == 20:  # after warm-up
            gc.collect()
            first = rss_mb()
    gc.collect()
    growth = rss_mb() - first
    print(f"{cycles} create/render/close cycles: resident memory grew {growth:.2f} MB after warm-up")
    assert growth < 3.0
    assert pooled_context_count() <= POOL_SIZE * 2
    print(f"GL objects of a new renderer: {fresh}")
    assert fresh["Framebuffer"] == 1 and fresh["Buffer"] == 0


def test_many_frames_in_one_renderer_keep_memory_and_gl_objects_bounded(make_renderer, request):
    from renderer.gl.context import release_pooled_contexts

    frames = 10_000 if request.config.getoption("--soak") else 1000
    release_pooled_contexts()  # a new context: its library holds only what this scene compiles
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
    # the one variant the frames need (its companions come only when the lights change)
    assert len(r._frames.drawer.meshes) == 2 and len(r._frames.drawer.programs) == 1


def test_dropped_meshes_release_their_gl_objects(make_renderer):
    r = make_renderer(32, 32, backend="egl")
    _, camera = scene_and_camera()
    with r.ctx:
        before = count_live_gl_objects(r.ctx)
    kept = len(r._frames.drawer.programs)  # compiled by earlier renderers on this (pooled) context
    for i in range(50):
        scene = Scene()
        scene.add(shapes.sphere(0.5, 8 + i % 5, 8), material=Material(diffuse=(1, 1, 1)))
        r.render(scene, camera)
        del scene  # freed by reference counting: no cycle holds a scene's mesh
    gc.collect()
    r.render(Scene(), camera)
    assert len(r._frames.drawer.meshes) == 0
    assert r._frames.drawer.meshes.uploads == 50
    with r.ctx:
        after = count_live_gl_objects(r.ctx)
    # only the programs compiled on the first frame remain (a variant and its spot twin)
    assert after == {**before, "Program": before["Program"] + len(r._frames.drawer.programs) - kept,
                     "Buffer": before["Buffer"] + 1}  # and the lights' uniform buffer


def test_several_renderers_alive_at_once_each_render_correctly(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    views = {a: k for k, a in enumerate((0, 40, 80))}
    expected = {a: render_once(a, k=k) for a, k in views.items()}
    for a, k in views.items():
        check_markers(expected[a], a, k)
    renderers = {a: OffscreenRenderer(*SIZE, samples=1) for a in expected}
    try:
        for _ in range(3):
            for angle, r in renderers.items():
                scene, camera = scene_and_camera(angle, views[angle])
                image = r.render(scene, camera)
                check_markers(image, angle, views[angle])
                assert np.array_equal(image, expected[angle])
    finally:
        for r in renderers.values():
            r.close()


def test_renderers_in_several_threads(gl_available):
    """Each thread draws its own scene (markers in its own places and colours) from
    its own camera: every image is checked against the projection of its markers,
    so crossed scenes, cameras or frames between threads fail, not only against the
    same renderer's single-threaded output."""
    from renderer.render.offscreen import OffscreenRenderer

    views = {a: k for k, a in enumerate((0, 30, 60, 90))}
    expected = {a: render_once(a, k=k) for a, k in views.items()}
    assert len({im.tobytes() for im in expected.values()}) == len(views)  # four different images
    errors = []

    def own_renderer(angle):
        try:
            with OffscreenRenderer(*SIZE, samples=1) as r:
                scene, camera = scene_and_camera(angle, views[angle])
                for _ in range(5):
                    image = r.render(scene, camera)
                    check_markers(image, angle, views[angle])
                    assert np.array_equal(image, expected[angle])
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=own_renderer, args=(a,)) for a in views]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors

    # one renderer shared by several threads: calls are serialized, each correct
    shared = OffscreenRenderer(*SIZE, samples=1)
    try:
        def use_shared(angle):
            try:
                scene, camera = scene_and_camera(angle, views[angle])
                for _ in range(5):
                    image = shared.render(scene, camera)
                    check_markers(image, angle, views[angle])
                    assert np.array_equal(image, expected[angle])
            except BaseException as exc:
                errors.append(exc)

        threads = [threading.Thread(target=use_shared, args=(a,)) for a in views]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        shared.close()
    assert not errors, errors


def _render_in_worker(view):
    angle, k = view
    return render_once(angle, k=k)


def test_a_process_pool_of_renderers(gl_available):
    views = [(a, k) for k, a in enumerate((0, 45, 90, 135))]
    expected = [render_once(a, k=k) for a, k in views]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        images = pool.map(_render_in_worker, views)
    for (angle, k), got, want in zip(views, images, expected):
        check_markers(got, angle, k)
        assert np.array_equal(got, want)


def spheres_floor_colour(col, row, w, h):
    """scenes/spheres.txt's floor (z = 0) at pixel (col, row), by the lighting
    equation evaluated here: the file's camera, lights and floor material."""
    cam = Camera.perspective(40, near=0.5, far=50).look_at((0, -6, 3.5), (0, 0, 0.6), (0, 0, 1))
    inv = np.linalg.inv(cam.projection_matrix(w / h) @ cam.view)
    ndc = np.array([(col + 0.5) / w * 2 - 1, 1 - (row + 0.5) / h * 2])
    a, b = (inv @ np.array([*ndc, z, 1.0]) for z in (-1.0, 1.0))
    a, b = a[:3] / a[3], b[:3] / b[3]
    p = a + (b - a) * (a[2] / (a[2] - b[2]))
    n, v = np.array([0.0, 0, 1]), (cam.eye - p) / np.linalg.norm(cam.eye - p)
    colour = np.full(3, 0.05)
    lights = [(np.array([0.3, -0.5, 1]), (0.25, 0.25, 0.3), None),
              (np.array([-2.0, -2, 3]), (1.0, 0.85, 0.7), (1, 0.1, 0.05)),
              (np.array([2.5, 1, 2]), (0.5, 0.6, 0.9), (1, 0.1, 0.05))]
    for pos, rgb, att in lights:
        to_light = pos if att is None else pos - p
        d = np.linalg.norm(to_light)
        l = to_light / d
        k = 1.0 if att is None else 1 / (att[0] + att[1] * d + att[2] * d * d)
        hv = (l + v) / np.linalg.norm(l + v)
        colour += k * np.array(rgb) * (0.6 * max(n @ l, 0) + 0.1 * max(n @ hv, 0) ** 10)
    return np.clip(colour, 0, 1) * 255


def test_the_same_scene_gives_identical_bytes_in_one_process_and_in_two(gl_available, tmp_path):
    a, b = render_once(20, samples=4, k=1), render_once(20, samples=4, k=1)
    assert np.array_equal(a, b)
    check_markers(a, 20, 1)  # multisampled: a marker's centre pixel is fully covered, so exact
    outs = []
    for k in range(2):
        out = tmp_path / f"o{k}.png"
        res = subprocess.run([sys.executable, "-m", "renderer", "render", str(REPO / "scenes" / "spheres.txt"),
                              "-o", str(out), "--size", "120x90", "--method", "raster", "--no-shadows"],
                             capture_output=True, text=True)  # an HW3 file: rasterized without shadows, as below
        assert res.returncode == 0, res.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    # and they are the scene, not merely the same: the floor where nothing stands
    # on it is lit as the equation says (an all-black or unlit renderer is the same
    # twice as well)
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "o0.png").convert("RGB")).astype(float)
    for col, row in ((4, 86), (115, 86), (60, 88), (10, 60)):
        assert image[row, col] == pytest.approx(spheres_floor_colour(col, row, 120, 90), abs=1.5), (col, row)


# Runs the command line with OffscreenRenderer.render (or the PNG encoder) stopped
# half-way, and says so on stdout: the test interrupts it exactly there, on any
# machine however fast or slow (a sleep before the interrupt would let a fast GPU
# finish; a pause of fixed length could end before a loaded machine's test sends
# it). It stays there until the interrupt comes. Ctrl-C has its default action, as
# in a terminal's foreground job, whatever this run inherits (a background job of a
# non-interactive shell has SIGINT ignored, and Python then keeps it so).
_PAUSED_RUN = """
import signal, sys, time
import PIL.Image
from renderer.render import offscreen

signal.signal(signal.SIGINT, signal.default_int_handler)


def pause():
    print("paused", flush=True)
    while True:  # until the interrupt
        time.sleep(0.05)


where = sys.argv.pop(1)
if where == "render":
    real_render = offscreen.OffscreenRenderer.render

    def render(self, *args, **kwargs):
        image = real_render(self, *args, **kwargs)  # the GL work is done, the call not returned
        pause()
        return image

    offscreen.OffscreenRenderer.render = render
else:
    real_save = PIL.Image.Image.save

    def save(self, fp, *args, **kwargs):
        import io
        whole = io.BytesIO()
        real_save(self, whole, *args, **kwargs)
        fp.write(whole.getvalue()[: len(whole.getvalue()) // 2])  # half the file written
        fp.flush()
        pause()

    PIL.Image.Image.save = save
from renderer.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("where", ["render", "write"])
def test_ctrl_c_during_a_render_leaves_no_file(gl_available, tmp_path, where):
    out = tmp_path / "out.png"
    proc = subprocess.Popen([sys.executable, "-c", _PAUSED_RUN, where, "render", str(REPO / "scenes" / "spheres.txt"),
                             "-o", str(out), "--size", "200x150"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=REPO)
    try:
        line = proc.stdout.readline()
        assert line.strip() == "paused", (line, proc.stderr.read() if proc.poll() is not None else "")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=600)  # only against a hang: the run ends on the interrupt
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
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


def test_releasing_the_cache_survives_an_object_dying_meanwhile():
    """ResourceCache.release walks its entries; an object of the cache that dies
    while it does (here, dropped by another entry's release, as a garbage
    collection can at any allocation) must neither break the walk nor escape it."""
    from renderer.gl.resource_cache import ResourceCache

    class Obj:
        pass

    released = []
    keep = {}

    class Entry:
        def __init__(self, obj):
            self.name = obj.name

        def release(self):
            released.append(self.name)
            keep.pop("b", None)  # the last reference to b: it dies now

    cache = ResourceCache(Entry)
    a, b = Obj(), Obj()
    a.name, b.name = "a", "b"
    cache.get(a), cache.get(b)
    keep["b"] = b
    del b
    cache.release()
    assert sorted(released) == ["a", "b"] and len(cache) == 0
    assert cache.collect() == 0  # nothing left queued to release twice
