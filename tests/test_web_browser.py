"""`renderer serve` in a real browser: Debian's headless Chromium driven through
chromedriver by selenium (both paths given, so nothing is downloaded), against the
server as a process on 127.0.0.1.

What is checked, each against a reference worked out without the page: the first
frame (read back from the page's canvas) equals an offscreen render of the scene's
camera; a drag of a known number of pixels, sent as real pointer input, gives the
offscreen render of the camera the orbit control predicts for it (a horizontal drag
from the centre by half the trackball's radius: 30 degrees about the eye's y axis);
the keys of the HW2 grader's key script, pressed in the page, give at each save the
image `renderer replay` writes (tests/test_replay.py compares those with the
grader's); a request without the token gets 403. Without Chromium, chromedriver or
selenium the tests skip (fail with RENDERER_REQUIRE_GL=1, as CI runs them).

With RENDERER_SCREENSHOTS=DIR the drag test also saves the browser's screenshot of
the page as DIR/serve.png (the README's picture).
"""

from __future__ import annotations

import base64
import io
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import REPO, course_file, no_gl

TEAPOT_ROOM = REPO / "scenes" / "teapot_room.txt"


def _chromium() -> tuple[str, str]:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver") or next(
        (p for p in ("/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver") if os.path.exists(p)), None)
    if browser is None or driver is None:
        no_gl("Chromium or chromedriver is not installed (apt-get install chromium chromium-driver): "
              "the browser tests need them")
    return browser, driver


@pytest.fixture(scope="module")
def browser(gl_available):
    """One headless Chromium for the module, its window the page's size."""
    binary, driver_path = _chromium()
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        no_gl("selenium is not installed (pip install -e '.[test]'): the browser tests drive Chromium with it")
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     "--force-device-scale-factor=1", "--window-size=760,800", "--no-first-run",
                     "--disable-extensions", "--disable-background-networking"):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    driver.set_script_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


def _default_signals():
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class Served:
    """`python -m renderer serve ARGS` on 127.0.0.1 at a free port."""

    def __init__(self, *args):
        self.proc = subprocess.Popen([sys.executable, "-m", "renderer", "serve", *map(str, args), "--port", "0",
                                      "--host", "127.0.0.1"], cwd=REPO, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals)
        line = self.proc.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:\d+/\?token=\S+", line)
        if match is None:
            self.stop()
            raise AssertionError(f"renderer serve printed no URL: {line!r} {self.stderr!r}")
        self.url = match.group(0)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            _, self.stderr = self.proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, self.stderr = self.proc.communicate()

    def __enter__(self) -> "Served":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
        assert self.proc.returncode == 0, self.stderr


def page_state(driver) -> dict:
    return driver.execute_script("return window.rendererView || null")


def wait_still(driver, timeout: float = 60.0) -> dict:
    """Wait for a still (PNG) frame that includes every event the page has sent."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = page_state(driver)
        header = state and state["header"]
        if state and state.get("error"):
            raise AssertionError(f"the page says: {state['error']}")
        if header and header["still"] and header["seq"] >= state["seq"]:
            return header
        time.sleep(0.02)
    raise AssertionError(f"no still frame within {timeout} s: {page_state(driver)}")


def shown(driver) -> np.ndarray:
    """The page's canvas, as (H, W, 3) uint8."""
    data = driver.execute_script("return document.getElementById('view').toDataURL('image/png')")
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(data.split(",", 1)[1]))).convert("RGB"))


def offscreen(scene, camera, size, object_transform=None):
    from renderer.render.offscreen import OffscreenRenderer

    with OffscreenRenderer(size[0], size[1], samples=1) as r:
        return r.render(scene, camera, object_transform, channels=3)


def assert_same(a, b):
    assert a.shape == b.shape
    diff = np.abs(a.astype(int) - b.astype(int))
    assert diff.max() == 0, f"{(diff > 0).mean():.2%} of the pixels differ, by up to {diff.max()}"


def test_first_frame_and_a_drag_are_offscreen_renders(browser, tmp_path):
    from selenium.webdriver.common.actions.action_builder import ActionBuilder

    from renderer import transforms
    from renderer.controls.orbit import OrbitCamera
    from renderer.loaders.scene_file import load_scene

    scene = load_scene(TEAPOT_ROOM)
    width, height = 640, 480
    with Served(TEAPOT_ROOM, "--size", f"{width}x{height}") as server:
        browser.get(server.url)
        header = wait_still(browser)
        assert (header["format"], header["width"], header["height"]) == ("png", width, height)
        assert_same(shown(browser), offscreen(scene, scene.camera, (width, height)))

        # a real drag: from the centre, half the trackball's radius (240 px) to the right
        cx, cy, dx = width // 2, height // 2, min(width, height) // 4
        actions = ActionBuilder(browser)
        actions.pointer_action.move_to_location(cx, cy).pointer_down().move_to_location(cx + dx, cy).pointer_up()
        actions.perform()
        header = wait_still(browser)
        formats = browser.execute_script("return window.rendererView.frames")
        assert formats >= 2 and header["seq"] >= 3  # down, moves, up
        predicted = OrbitCamera.from_scene(scene)
        rotation = np.eye(4)
        rotation[:3, :3] = predicted.rotation
        turned = (transforms.translate(0, 0, -predicted.distance) @ transforms.rotate((0, 1, 0), 30) @ rotation
                  @ transforms.translate(*-predicted.pivot))
        predicted.drag(cx, cy, cx + dx, cy, width, height)
        np.testing.assert_allclose(predicted.view_matrix(), turned, atol=1e-9)  # the trackball's 30 degrees
        image = shown(browser)
        assert_same(image, offscreen(scene, predicted.camera(), (width, height)))
        assert not np.array_equal(image, offscreen(scene, scene.camera, (width, height)))
        screenshot = tmp_path / "serve.png"
        browser.find_element("tag name", "body").screenshot(str(screenshot))  # the canvas and its status line
        assert Image.open(screenshot).size[0] >= width
        if os.environ.get("RENDERER_SCREENSHOTS"):
            folder = Path(os.environ["RENDERER_SCREENSHOTS"])
            folder.mkdir(parents=True, exist_ok=True)
            shutil.copy(screenshot, folder / "serve.png")


SPECIAL = {"left": "ARROW_LEFT", "right": "ARROW_RIGHT", "up": "ARROW_UP", "down": "ARROW_DOWN"}


def test_the_graders_key_script_in_the_page_gives_the_replayed_images(browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    from renderer.loaders.keyscript import ESC, load_keyscript
    from renderer.render.replay import replay

    demo, keys = course_file("hw2/demo.txt"), course_file("hw2/input.txt")
    replayed = replay(demo, keys, tmp_path)  # as tests/test_replay.py checks it against the grader's images
    assert len(replayed) == 13
    with Served(demo, "--controls", "course") as server:
        browser.get(server.url)
        wait_still(browser)
        browser.execute_script("document.getElementById('view').focus()")
        saves = 0
        pressed = []  # the keys since the last save, pressed in the page in order by one action chain

        def press():
            if pressed:
                ActionChains(browser).send_keys(*pressed).perform()
                pressed.clear()

        for action in load_keyscript(keys):
            if action.kind == "save":
                press()
                header = wait_still(browser)
                assert header["method"] == "raster" and (header["width"], header["height"]) == (500, 500)
                expected = np.asarray(Image.open(replayed[saves]).convert("RGB"))
                assert_same(shown(browser), expected)
                saves += 1
            else:
                assert action.key != ESC
                pressed.append(getattr(Keys, SPECIAL[action.key]) if action.key in SPECIAL else action.key)
        press()
        assert saves == 13
        assert header["status"].startswith("scale | amount 65 |")  # the course controls' state, as the window title shows it


def test_a_request_without_the_token_is_refused(browser):
    with Served(TEAPOT_ROOM, "--size", "64x48") as server:
        base, token = server.url.split("?token=")
        for url in (base, base + "?token=" + token[:-1], base + "viewer.js", base + "ws?token=nope"):
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(url, timeout=10)
            assert refused.value.code == 403
        with urllib.request.urlopen(server.url, timeout=10) as response:
            assert response.status == 200
        browser.get(base)
        assert "403: Forbidden" in browser.find_element("tag name", "body").text
        assert not browser.find_elements("id", "view")
