"""The interactive viewer, driven in a real GLFW window under Xvfb.

Events go through the callbacks registered with GLFW: each test takes the function
GLFW would call (``glfw.set_*_callback`` returns the one installed) and calls it
with the arguments GLFW would pass. The back buffer is read after each frame and
compared with what the geometry predicts and with ``OffscreenRenderer.render`` of
the same view (single-sampled on both sides, so equal to within one level).
"""

from __future__ import annotations

import math
import os
import select
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from renderer import Camera, DirectionalLight, Material, PointLight, Scene, shapes, transforms

from cli_inproc import run_cli
from conftest import no_gl

REPO = Path(__file__).resolve().parents[1]
SPHERES = REPO / "scenes" / "spheres.txt"


# --------------------------------------------------------------------------------------
def _die_with_parent() -> None:
    """In the Xvfb child: get SIGTERM when the test process dies, even if it crashes
    (a crash skips the fixture's teardown and would leave the server running)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL(None).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except Exception:
        pass


@pytest.fixture(scope="session")
def xvfb_display():
    """An Xvfb server on a free display (Xvfb picks it: -displayfd) for the whole
    session, with DISPLAY set to it; skipped where Xvfb is not installed."""
    exe = shutil.which("Xvfb")
    if exe is None:
        no_gl("Xvfb is not installed (apt-get install xvfb): the viewer tests need a display")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
                            pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
    os.close(write_fd)
    number = b""
    deadline = time.monotonic() + 10.0
    try:
        while not number.endswith(b"\n") and time.monotonic() < deadline:
            ready, _, _ = select.select([read_fd], [], [], 0.2)
            if ready:
                chunk = os.read(read_fd, 16)
                if not chunk:
                    break
                number += chunk
    finally:
        os.close(read_fd)
    if not number.strip().isdigit():
        proc.kill()
        proc.wait()
        no_gl("Xvfb did not start: the viewer tests need a display")
    display = f":{int(number)}"
    saved = {k: os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY")}
    os.environ["DISPLAY"] = display
    os.environ.pop("WAYLAND_DISPLAY", None)
    try:
        yield display
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def make_viewer(xvfb_display, gl_available):
    from renderer.viewer import Viewer

    made = []

    def make(scene, width=160, height=120, **kwargs):
        from renderer.errors import GLUnavailableError

        kwargs.setdefault("vsync", False)
        for attempt in range(4):
            try:
                v = Viewer(scene, width, height, **kwargs)
                break
            except GLUnavailableError as exc:
                # Now and then (about one run in ten here) Xvfb, alive and listening, refuses
                # one connection ("X11: Failed to open display"): the next one is accepted.
                if "Failed to open display" not in str(exc) or attempt == 3:
                    raise
                time.sleep(0.2)
        made.append(v)
        _note_window_implementation(v)
        return v

    yield make
    for v in made:
        v.close()


def callback(viewer, kind):
    """The function GLFW calls for ``kind`` events on the viewer's window."""
    import glfw

    setter = getattr(glfw, f"set_{kind}_callback")
    fn = setter(viewer.window.handle, None)
    setter(viewer.window.handle, fn)
    assert fn is not None, f"no {kind} callback installed"
    return fn


def emissive(rgb):
    return Material(ambient=(0, 0, 0), emission=rgb)


def marker_scene() -> Scene:
    """Three small self-lit spheres (red at +x, blue at -x, green at the origin),
    symmetric about the origin, no camera: the viewer orbits the origin."""
    scene = Scene(background=(0, 0, 0), name="markers")
    scene.add(shapes.sphere(0.12), matrix=transforms.translate(1, 0, 0), material=emissive((1, 0, 0)))
    scene.add(shapes.sphere(0.12), matrix=transforms.translate(-1, 0, 0), material=emissive((0, 0, 1)))
    scene.add(shapes.sphere(0.12), material=emissive((0, 1, 0)))
    return scene


def centroid(image, channel):
    """Centre of the pixels where ``channel`` dominates, in window coordinates
    (x right, y up, pixel centres at +0.5), as transforms.project gives them."""
    img = image[..., :3].astype(int)
    others = [c for c in range(3) if c != channel]
    mask = (img[..., channel] > 100) & (img[..., others[0]] < 60) & (img[..., others[1]] < 60)
    assert mask.any(), "marker not visible"
    rows, cols = np.nonzero(mask)
    h = image.shape[0]
    return np.array([cols.mean() + 0.5, h - (rows.mean() + 0.5)])


def predicted(camera, point, size):
    w, h = size
    proj = camera.projection_matrix(w / h, 0.5, 50.0)
    return transforms.project(point, np.eye(4), camera.view, proj, (0, 0, w, h)).window[:2]


# The window's GL implementation (GL_RENDERER) and the headless backend drawn by the
# same one, found once per session: Xvfb's GLX is Mesa's software rasterizer, and so is
# EGL on a machine without a GPU; on one with a GPU, EGL may be the GPU's driver while
# OSMesa stays Mesa's. Images are compared within 1 level where one implementation
# draws both, and within rounding but for silhouettes where none matches.
_IMPLEMENTATION = {}


def _note_window_implementation(viewer):
    if "window" in _IMPLEMENTATION:
        return
    from renderer.errors import GLUnavailableError
    from renderer.render.offscreen import OffscreenRenderer

    with viewer.window.ctx:
        _IMPLEMENTATION["window"] = viewer.window.ctx.info["GL_RENDERER"]
    _IMPLEMENTATION["backend"] = None
    for backend in ("egl", "osmesa"):
        try:
            with OffscreenRenderer(4, 4, samples=1, backend=backend) as r:
                with r.ctx:
                    same = r.ctx.info["GL_RENDERER"] == _IMPLEMENTATION["window"]
        except GLUnavailableError:
            continue
        if same:
            _IMPLEMENTATION["backend"] = backend
            break


def offscreen(scene, camera, size, object_transform=None, **kwargs):
    from renderer.render.offscreen import OffscreenRenderer

    with OffscreenRenderer(size[0], size[1], samples=1, backend=_IMPLEMENTATION.get("backend")) as r:
        return r.render(scene, camera, object_transform, **kwargs)


def assert_same_image(a, b, tol=1):
    assert a.shape[:2] == b.shape[:2]
    diff = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int))
    if _IMPLEMENTATION and _IMPLEMENTATION.get("backend") is None:  # two implementations
        worst = diff.max(axis=2)
        assert (worst <= max(tol, 2)).mean() >= 0.98 and np.median(worst) <= tol, \
            f"{(worst > 2).mean():.2%} of pixels differ by more than 2 ({_IMPLEMENTATION['window']} window)"
        return
    assert diff.max() <= tol, f"max difference {diff.max()} at {np.argwhere(diff > tol)[:3].tolist()}"


# --------------------------------------------------------------------------------------
def test_window_frame_equals_offscreen_render(make_viewer):
    import glfw

    scene = marker_scene()
    v = make_viewer(scene)
    assert v.window.framebuffer_size() == (160, 120)
    assert v.render_frame() == (0, 0, 160, 120)
    shown = v.read_back_buffer()
    assert shown.shape == (120, 160, 4)
    assert_same_image(shown, offscreen(scene, v.camera(), (160, 120)))
    # the bounding sphere fills the height: the markers are where the orbit camera puts them
    for channel, point in ((0, (1, 0, 0)), (2, (-1, 0, 0)), (1, (0, 0, 0))):
        np.testing.assert_allclose(centroid(shown, channel), predicted(v.camera(), point, (160, 120)), atol=0.75)
    # the raw read used for a quad-buffered window's right buffer reads the same pixels
    from renderer.gl.window import GL_BACK_LEFT, read_pixels

    with v.window.ctx:
        raw = np.frombuffer(read_pixels(160, 120, GL_BACK_LEFT), np.uint8).reshape(120, 160, 4)[::-1]
    np.testing.assert_array_equal(raw, shown)
    np.testing.assert_array_equal(v.read_back_buffer(), shown)
    v.present()
    assert glfw.get_window_attrib(v.window.handle, glfw.DOUBLEBUFFER)


def test_an_offscreen_renderer_after_a_window_frame_draws_in_its_own_context(make_viewer):
    """A window's context stays current after a frame; a headless context entered
    then must really become current (libglvnd refuses eglMakeCurrent while a GLX
    context is current, and says nothing: the offscreen renderer drew in the
    window's context, with its pooled context's programs, which are not there)."""
    import ctypes

    from renderer.loaders.scene_file import load_scene
    from renderer.render.offscreen import OffscreenRenderer

    markers = marker_scene()
    v = make_viewer(load_scene(SPHERES))
    cam = v.camera()
    expected = offscreen(markers, cam, (160, 120))  # compiles its programs in a context, pooled after
    v.render_frame()
    shown = v.read_back_buffer()
    np.testing.assert_array_equal(offscreen(markers, cam, (160, 120)), expected)  # that context, after the frame
    v.render_frame()  # and the window draws as before
    np.testing.assert_array_equal(v.read_back_buffer(), shown)
    if _IMPLEMENTATION.get("backend") in (None, "egl"):
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetCurrentContext.restype = ctypes.c_void_p
        v.render_frame()
        with OffscreenRenderer(8, 8, backend="egl") as r, r.ctx:
            assert egl.eglGetCurrentContext(), "the headless context is not current inside `with ctx:`"


def test_drag_orbits_by_the_trackball_angle(make_viewer):
    import glfw

    scene = marker_scene()
    v = make_viewer(scene)
    v.render_frame()
    before = centroid(v.read_back_buffer(), 0)
    d0, pivot = v.orbit.distance, v.orbit.pivot.copy()
    move, button = callback(v, "cursor_pos"), callback(v, "mouse_button")
    ww, wh = v.window.window_size()
    r = min(ww, wh) / 2
    # From the centre to half the trackball radius right: the sphere point (0, 0, 1)
    # goes to (sin 30, 0, cos 30): 30 degrees about the eye's y axis.
    move(v.window.handle, ww / 2, wh / 2)
    button(v.window.handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    move(v.window.handle, ww / 2 + 0.5 * r, wh / 2)
    button(v.window.handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    move(v.window.handle, ww / 2 + 0.9 * r, wh / 2)  # released: no effect
    expected_view = transforms.translate(0, 0, -d0) @ transforms.rotate((0, 1, 0), 30) @ transforms.translate(*-pivot)
    np.testing.assert_allclose(v.camera().view, expected_view, atol=1e-9)

    v.render_frame()
    shown = v.read_back_buffer()
    # red marker at (1, 0, 0) turns to eye-space (cos 30, 0, -sin 30) about the pivot
    cam = v.camera()
    eye_point = cam.view @ np.array([1.0, 0, 0, 1])
    np.testing.assert_allclose(eye_point[:3], [math.cos(math.radians(30)), 0, -d0 - 0.5], atol=1e-9)
    after = centroid(shown, 0)
    np.testing.assert_allclose(after, predicted(cam, (1, 0, 0), (160, 120)), atol=0.75)
    assert after[0] < before[0] - 5  # it moved left, towards the centre
    assert_same_image(shown, offscreen(scene, cam, (160, 120)))


def test_scroll_zooms_and_pan_follows_the_cursor(make_viewer):
    import glfw

    scene = marker_scene()
    v = make_viewer(scene)
    d0 = v.orbit.distance
    callback(v, "scroll")(v.window.handle, 0.0, 2.0)
    assert v.orbit.distance == pytest.approx(d0 * 0.81)
    v.render_frame()
    shown = v.read_back_buffer()
    red = centroid(shown, 0)
    np.testing.assert_allclose(red, predicted(v.camera(), (1, 0, 0), (160, 120)), atol=0.75)
    assert red[0] - 80 > (predicted(v.orbit.__class__.from_scene(scene).camera(), (1, 0, 0), (160, 120))[0] - 80) * 1.15

    # pan: the pivot's plane follows the cursor, so the green marker (at the pivot)
    # moves by exactly the drag
    green = centroid(shown, 1)
    move, button = callback(v, "cursor_pos"), callback(v, "mouse_button")
    move(v.window.handle, 50, 50)
    button(v.window.handle, glfw.MOUSE_BUTTON_RIGHT, glfw.PRESS, 0)
    move(v.window.handle, 70, 40)
    button(v.window.handle, glfw.MOUSE_BUTTON_RIGHT, glfw.RELEASE, 0)
    v.render_frame()
    moved = centroid(v.read_back_buffer(), 1)
    np.testing.assert_allclose(moved - green, [20, 10], atol=0.75)  # window y is up, the cursor's down


def test_keys_change_shading_wireframe_and_lights(make_viewer):
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(SPHERES)
    v = make_viewer(scene)
    char, key = callback(v, "char"), callback(v, "key")
    cam = v.camera()
    v.render_frame()
    lit = v.read_back_buffer()
    assert_same_image(lit, offscreen(scene, cam, (160, 120)))

    char(v.window.handle, ord("1"))
    assert v.state.shading == "flat"
    v.render_frame()
    assert_same_image(v.read_back_buffer(), offscreen(scene, cam, (160, 120), shading="flat"))
    char(v.window.handle, ord("0"))
    assert v.state.shading is None

    char(v.window.handle, ord("i"))
    assert v.state.illumination == "phong"
    v.render_frame()
    assert_same_image(v.read_back_buffer(), offscreen(scene, cam, (160, 120), illumination="phong"))
    for expected in ("blinn-phong", "torrance-sparrow", None):
        char(v.window.handle, ord("i"))
        assert v.state.illumination == expected

    char(v.window.handle, ord("l"))  # all lights off: as the scene without its lights
    v.render_frame()
    dark = Scene([n for n in scene.nodes if n.light is None], background=scene.background, camera=scene.camera,
                 shadows=scene.shadows)
    unlit = v.read_back_buffer()
    assert_same_image(unlit, offscreen(dark, cam, (160, 120)))
    assert unlit[..., :3].astype(int).sum() < lit[..., :3].astype(int).sum() * 0.7
    char(v.window.handle, ord("l"))
    import glfw

    key(v.window.handle, glfw.KEY_F1, 0, glfw.PRESS, 0)  # the first light off
    assert v.state.lights_off == {0}
    v.render_frame()
    assert not np.array_equal(v.read_back_buffer(), lit)
    first = next(n for n in scene.nodes if n.light is not None)  # the file's first light: the directional one
    without_first = Scene([n for n in scene.nodes if n is not first], background=scene.background, camera=scene.camera,
                          shadows=scene.shadows)  # an HW3 file: the viewer starts with shadow maps on
    assert_same_image(v.read_back_buffer(), offscreen(without_first, cam, (160, 120)))
    key(v.window.handle, glfw.KEY_F1, 0, glfw.PRESS, 0)
    v.render_frame()
    assert_same_image(v.read_back_buffer(), lit, tol=0)

    char(v.window.handle, ord("w"))
    assert v.state.wireframe
    v.render_frame()
    wire = v.read_back_buffer()
    background = np.all(wire[..., :3] == 0, axis=-1).mean()
    assert background > np.all(lit[..., :3] == 0, axis=-1).mean() + 0.2  # mostly empty between the lines
    char(v.window.handle, ord("w"))


def test_function_keys_switch_exactly_their_light(make_viewer):
    """Three directional lights, red, green and blue, straight onto a white diffuse
    plane that fills the view: each pixel is the sum of the lights that are on, so
    the colour says which are. Rules out F1 switching off another light, or all of
    them, and 'l' leaving some on."""
    import glfw

    scene = Scene(background=(0, 0, 0), name="three lights",
                  camera=Camera.perspective(40).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0)))
    scene.add(shapes.plane(20, 20), material=Material(ambient=(0, 0, 0), diffuse=(1, 1, 1)))
    for colour in ((0.8, 0, 0), (0, 0.6, 0), (0, 0, 0.4)):  # light 1, 2, 3: F1, F2, F3
        scene.add(DirectionalLight((0, 0, 1), colour))
    v = make_viewer(scene)
    key, char = callback(v, "key"), callback(v, "char")

    def shown():
        v.render_frame()
        image = v.read_back_buffer()[..., :3]
        assert (image == image[60, 80]).all()  # N.L = 1 everywhere: one colour
        return tuple(int(c) for c in image[60, 80])

    full = (204, 153, 102)  # round(255 * (0.8, 0.6, 0.4))
    assert shown() == full
    key(v.window.handle, glfw.KEY_F1, 0, glfw.PRESS, 0)
    assert shown() == (0, 153, 102)
    key(v.window.handle, glfw.KEY_F3, 0, glfw.PRESS, 0)
    assert shown() == (0, 153, 0)
    key(v.window.handle, glfw.KEY_F1, 0, glfw.PRESS, 0)
    assert shown() == (204, 153, 0)
    key(v.window.handle, glfw.KEY_F3, 0, glfw.PRESS, 0)
    key(v.window.handle, glfw.KEY_F2, 0, glfw.PRESS, 0)
    assert shown() == (204, 0, 102)
    char(v.window.handle, ord("l"))
    assert shown() == (0, 0, 0)
    char(v.window.handle, ord("l"))  # back as they were: light 2 still off
    assert shown() == (204, 0, 102)
    key(v.window.handle, glfw.KEY_F2, 0, glfw.PRESS, 0)
    assert shown() == full


def test_o_toggles_the_shadow_maps(make_viewer):
    """An HW3 file starts with shadow maps (as `renderer render --method raster`
    draws it); `o` turns them off and on, each frame the offscreen render's."""
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(SPHERES)
    v = make_viewer(scene)
    cam = v.camera()
    assert v.state.shadows
    v.render_frame()
    shadowed = v.read_back_buffer()
    assert_same_image(shadowed, offscreen(scene, cam, (160, 120), shadows=True))
    assert v.press("o") and not v.state.shadows
    v.render_frame()
    plain = v.read_back_buffer()
    assert_same_image(plain, offscreen(scene, cam, (160, 120), shadows=False))
    assert (np.abs(plain.astype(int) - shadowed.astype(int)).max(axis=2) > 20).sum() > 100
    v.press("o")
    v.render_frame()
    assert_same_image(v.read_back_buffer(), shadowed)


def test_arrows_reset_and_quit(make_viewer):
    import glfw

    v = make_viewer(marker_scene())
    key, char = callback(v, "key"), callback(v, "char")
    home = v.camera().view
    key(v.window.handle, glfw.KEY_LEFT, 0, glfw.PRESS, 0)
    key(v.window.handle, glfw.KEY_LEFT, 0, glfw.REPEAT, 0)
    expected = transforms.translate(0, 0, -v.orbit.distance) @ transforms.rotate((0, 1, 0), -10) @ \
        transforms.translate(*-v.orbit.pivot)
    np.testing.assert_allclose(v.camera().view, expected, atol=1e-9)
    char(v.window.handle, ord("r"))
    np.testing.assert_allclose(v.camera().view, home, atol=1e-12)

    assert not glfw.window_should_close(v.window.handle)
    char(v.window.handle, ord("q"))
    assert glfw.window_should_close(v.window.handle)
    assert not v.step()  # the loop ends

    w = make_viewer(marker_scene())
    callback(w, "key")(w.window.handle, glfw.KEY_ESCAPE, 0, glfw.PRESS, 0)
    assert glfw.window_should_close(w.window.handle)


def test_screenshot_is_the_offscreen_render_of_the_view(make_viewer, tmp_path):
    import glfw
    from PIL import Image

    scene = marker_scene()
    v = make_viewer(scene, screenshot_dir=tmp_path)
    move, button = callback(v, "cursor_pos"), callback(v, "mouse_button")
    move(v.window.handle, 60, 70)
    button(v.window.handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    move(v.window.handle, 95, 40)
    button(v.window.handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    v.render_frame()
    v.present()
    callback(v, "char")(v.window.handle, ord("p"))
    path = v.last_screenshot
    assert path is not None and path.parent == tmp_path and path.name == "markers-001.png"
    saved = np.asarray(Image.open(path).convert("RGB"))
    assert saved.shape == (120, 160, 3)
    assert_same_image(saved, offscreen(scene, v.camera(), (160, 120)))
    assert v.screenshot().name == "markers-002.png"  # never overwrites


def test_resize_uses_the_framebuffer_size(make_viewer):
    import glfw

    scene = marker_scene()
    v = make_viewer(scene)
    v.render_frame()
    v.present()
    sizes = []
    fb_callback = callback(v, "framebuffer_size")

    def spy(window, w, h):
        sizes.append((w, h))
        fb_callback(window, w, h)

    glfw.set_framebuffer_size_callback(v.window.handle, spy)
    glfw.set_window_size(v.window.handle, 240, 100)
    deadline = time.monotonic() + 3.0
    while v.window.framebuffer_size() != (240, 100) and time.monotonic() < deadline:
        glfw.wait_events_timeout(0.05)
    glfw.poll_events()
    assert v.window.framebuffer_size() == (240, 100)
    assert sizes and sizes[-1] == (240, 100)
    assert v.step()  # the resize asked for a redraw
    assert v.viewport == (0, 0, 240, 100)
    v.render_frame()
    assert v.window.ctx.viewport == (0, 0, 240, 100)
    shown = v.read_back_buffer()
    assert shown.shape == (100, 240, 4)
    assert_same_image(shown, offscreen(scene, v.camera(), (240, 100)))


HW2_SCENE = """\
size 160 120
camera 0 -4 3 0 0 0 0 1 1 40
light 1 -1 3 1 1 1 1 1
ambient 0.1 0.1 0.1 1
diffuse 0.7 0.4 0.2 1
specular 0.3 0.3 0.3 1
shininess 30
cube 1.2
pushTransform
translate 0 0 1
sphere 0.4
popTransform
"""


def test_course_controls(make_viewer, tmp_path):
    import glfw

    course_controls = pytest.importorskip("renderer.controls.course")
    from renderer.loaders.scene_file import load_scene

    path = tmp_path / "hw2.txt"
    path.write_text(HW2_SCENE)
    scene = load_scene(path)
    v = make_viewer(scene, controls="course")
    ref = course_controls.CourseControls.from_scene(scene)
    key, char = callback(v, "key"), callback(v, "char")

    def same():
        np.testing.assert_allclose(v.camera().view, ref.camera().view, atol=1e-12)
        np.testing.assert_allclose(v.object_transform(), ref.object_transform(), atol=1e-12)
        v.render_frame()
        assert_same_image(v.read_back_buffer(), offscreen(scene, ref.camera(), (160, 120), ref.object_transform()))

    same()
    key(v.window.handle, glfw.KEY_LEFT, 0, glfw.PRESS, 0)
    ref.press("left")
    char(v.window.handle, ord("+"))
    ref.press("+")
    assert v.course.amount == 6
    key(v.window.handle, glfw.KEY_UP, 0, glfw.PRESS, 0)
    ref.press("up")
    same()
    for c in "t":
        char(v.window.handle, ord(c))
        ref.press(c)
    key(v.window.handle, glfw.KEY_RIGHT, 0, glfw.PRESS, 0)
    ref.press("right")
    char(v.window.handle, ord("s"))
    ref.press("s")
    key(v.window.handle, glfw.KEY_DOWN, 0, glfw.PRESS, 0)
    ref.press("down")
    assert v.course.mode == "scale" and v.course.tx == pytest.approx(0.06)
    same()
    assert "scale" in v.title()
    # the mouse does nothing in the course's viewer
    view = v.camera().view
    callback(v, "scroll")(v.window.handle, 0, 3)
    np.testing.assert_allclose(v.camera().view, view)
    char(v.window.handle, ord("r"))
    ref.press("r")
    same()


def gl_stereo(viewer) -> bool:
    """GL_STEREO of the viewer's window, asked of GL itself (glGetBooleanv): whether
    its framebuffer has left and right back buffers."""
    import ctypes

    import glfw

    GL_STEREO = 0x0C33
    with viewer.window.ctx:
        get = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.POINTER(ctypes.c_ubyte))(glfw.get_proc_address("glGetBooleanv"))
        value = ctypes.c_ubyte(2)
        get(GL_STEREO, ctypes.byref(value))
    assert value.value in (0, 1)
    return bool(value.value)


@pytest.mark.parametrize("mode", ["side-by-side", "anaglyph"])
def test_stereo_window_shows_what_render_stereo_writes(make_viewer, mode):
    from renderer.render.offscreen import OffscreenRenderer
    from renderer.render.stereo import render_stereo

    scene = marker_scene()
    scene.add(PointLight(position=(0, 2, 3)))
    v = make_viewer(scene, 120, 90, stereo=mode, interocular=0.25, convergence=2.5)
    # Whether the driver gave a quad-buffered window is its capability (Mesa's
    # llvmpipe offers none; some GPUs' drivers do): ask GL, then expect accordingly.
    assert v.quad_buffered == gl_stereo(v)
    with OffscreenRenderer(120, 90, samples=1) as r:
        expected = render_stereo(r, scene, v.camera(), mode, interocular=0.25, convergence=2.5)
        eyes = render_stereo(r, scene, v.camera(), "side-by-side", interocular=0.25, convergence=2.5)
    if v.quad_buffered:  # each eye in its own back buffer, at the image's size
        assert v.window.framebuffer_size() == (120, 90)
        v.render_frame()
        assert_same_image(v.read_back_buffer("left"), eyes[:, :120])
        assert_same_image(v.read_back_buffer("right"), eyes[:, 120:])
        assert_same_image(v.shown_image(), expected)
    else:  # the fallback window: both eyes composed in one back buffer
        w = 240 if mode == "side-by-side" else 120
        assert v.window.framebuffer_size() == (w, 90)
        v.render_frame()
        assert_same_image(v.read_back_buffer(), expected)


def test_multi_view_key_shows_each_camera_in_its_cell_as_render_grid(make_viewer):
    from renderer.render.offscreen import OffscreenRenderer

    scene = marker_scene()
    v = make_viewer(scene, 160, 120)
    callback(v, "char")(v.window.handle, ord("m"))
    assert v.grid and "multi-view" in v.title()
    v.render_frame()
    shown = v.read_back_buffer()
    cameras = v.cameras()
    assert len(cameras) == 4
    with OffscreenRenderer(80, 60, samples=1, backend=_IMPLEMENTATION.get("backend")) as r:
        expected = r.render_grid(scene, cameras)  # the same cells, each 80x60
    assert_same_image(shown, expected)
    # the front view (top right) shows the markers where its orthographic camera puts them
    front = shown[:60, 80:]
    np.testing.assert_allclose(centroid(front, 0), predicted(cameras[1], (1, 0, 0), (80, 60)), atol=0.75)
    callback(v, "char")(v.window.handle, ord("m"))
    assert not v.grid


# --------------------------------------------------------------------------------------
def test_view_without_a_display_says_so_in_one_line():
    proc = run_cli("view", SPHERES, env={"DISPLAY": None, "WAYLAND_DISPLAY": None}, cwd=REPO, limit=60)
    assert proc.returncode != 0
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "no display" in lines[0] and "renderer render" in lines[0]


def test_window_without_a_display_raises_gl_unavailable(monkeypatch):
    from renderer.errors import GLUnavailableError
    from renderer.gl import window

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(window, "_users", 0)
    with pytest.raises(GLUnavailableError) as info:
        window.Window(64, 64)
    assert str(info.value) == window.NO_DISPLAY


def test_view_help_lists_the_keys(capsys):
    from renderer.cli import main

    with pytest.raises(SystemExit) as info:
        main(["view", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for text in ("--controls", "--stereo", "trackball", "scroll", "wireframe", "screenshot", "Escape, q",
                 "amount", "v / t / s"):
        assert text in out


def test_trackball_math():
    from renderer.viewer import OrbitCamera, trackball_point, trackball_rotation

    np.testing.assert_allclose(trackball_point(50, 50, 100, 100), [0, 0, 1])
    np.testing.assert_allclose(trackball_point(75, 50, 100, 100), [0.5, 0, math.sqrt(0.75)])
    np.testing.assert_allclose(trackball_rotation(50, 50, 75, 50, 100, 100), transforms.rotate((0, 1, 0), 30)[:3, :3],
                               atol=1e-12)
    # up the screen turns about -x ... the front point goes up
    r = trackball_rotation(50, 50, 50, 25, 100, 100)
    assert (r @ [0, 0, 1])[1] > 0.4
    # a scene camera is kept exactly, pivoting at the depth of the scene's centre
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(SPHERES)
    orbit = OrbitCamera.from_scene(scene)
    np.testing.assert_allclose(orbit.camera().view, scene.camera.view, atol=1e-12)
    orbit.drag(50, 50, 80, 30, 100, 100)
    orbit.reset()
    np.testing.assert_allclose(orbit.camera().view, scene.camera.view, atol=1e-12)


def test_renderer_view_command_runs_the_loop_until_q(xvfb_display, gl_available, monkeypatch, capsys):
    from renderer import viewer
    from renderer.cli import main

    ran = {}
    run = viewer.Viewer.run

    def run_then_quit(self, max_frames=None):
        run(self, max_frames=2)  # draws and shows two frames
        ran["title"] = self.title()
        ran["size"] = self.window.framebuffer_size()
        callback(self, "char")(self.window.handle, ord("q"))
        run(self)  # returns at once: q closed the window

    monkeypatch.setattr(viewer.Viewer, "run", run_then_quit)
    assert main(["view", str(SPHERES), "--size", "100x80", "--stereo", "side-by-side"]) == 0
    assert ran["size"] == (200, 80)
    assert "ms/frame" in ran["title"] and "side-by-side" in ran["title"]
    assert "press h" in capsys.readouterr().out


def test_keys_draw_edges_and_normals_as_offscreen_does(make_viewer):
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(SPHERES)
    v = make_viewer(scene)
    char = callback(v, "char")
    cam = v.camera()
    char(v.window.handle, ord("e"))
    assert v.state.edges
    v.render_frame()
    assert_same_image(v.read_back_buffer(), offscreen(scene, cam, (160, 120), edges=True))
    char(v.window.handle, ord("e"))
    for expected in ("vertex", "face", None):
        char(v.window.handle, ord("n"))
        assert v.state.normal_lines == expected
    char(v.window.handle, ord("n"))
    v.render_frame()
    assert_same_image(v.read_back_buffer(), offscreen(scene, cam, (160, 120), normal_lines="vertex"))


def test_the_viewer_draws_render_textures_as_offscreen_does(make_viewer):
    from renderer import Camera, RenderTexture

    content = Scene(background=(0.2, 0.1, 0.0))
    content.add(shapes.sphere(0.8), material=emissive((0.1, 0.8, 0.3)))
    second = Camera.perspective(40).look_at((0, 0, 4), (0, 0, 0), (0, 1, 0))
    room = Scene(background=(0, 0, 0.3))
    room.add(shapes.plane(2.0, 1.5), material=Material(ambient=(0, 0, 0), emission=(1, 1, 1),
                                                       texture=RenderTexture(second, 64, 48, scene=content)))
    room.camera = Camera.perspective(45).look_at((0.5, 0.3, 3), (0, 0, 0), (0, 1, 0))
    v = make_viewer(room)
    cam = v.camera()
    v.render_frame()
    shown = v.read_back_buffer()
    assert_same_image(shown, offscreen(room, cam, (160, 120)))
    assert (np.abs(shown[..., :3].astype(int) - (26, 204, 77)) <= 3).all(axis=2).sum() > 100  # the sphere, shown
