"""The viewer in a browser, without a browser: the remote view's events-in,
frames-out contract (renderer/web/view.py), the server's HTTP and WebSocket side
through aiohttp's client (renderer/web/server.py), the notebook widget through the
messages jupyter_rfb hands it and in a notebook run by nbclient (renderer/web/widget.py),
and `renderer serve` as a process (signals, refusals). tests/test_web_browser.py
drives the page in a real Chromium.

References: frames are compared with `OffscreenRenderer.render` of the camera the
controls predict, that camera checked against the trackball's angle worked out by
hand (a drag from the centre by half the trackball's radius turns the view by
30 degrees about the eye's y axis) or against CourseControls pressed directly; the
light keys against three lights whose colours sum on a white plane.
"""

from __future__ import annotations

import asyncio
import copy
import io
import json
import logging
import math
import os
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from renderer import Camera, DirectionalLight, Material, Scene, shapes, transforms
from renderer.errors import ArgumentError, EventError

from cli_inproc import run_cli
from conftest import REPO, course_file

aiohttp = pytest.importorskip("aiohttp", reason="aiohttp is not installed: pip install -e '.[test]'")

SPHERES = REPO / "scenes" / "spheres.txt"
TEAPOT_ROOM = REPO / "scenes" / "teapot_room.txt"


def emissive(rgb):
    return Material(ambient=(0, 0, 0), emission=rgb)


def marker_scene(camera: bool = False) -> Scene:
    """Self-lit spheres: red at +x, blue at -x, green at the origin (the pivot)."""
    cam = Camera.perspective(40).look_at((0, 0.5, 5), (0, 0, 0), (0, 1, 0)) if camera else None
    scene = Scene(background=(0, 0, 0), name="markers", camera=cam)
    scene.add(shapes.sphere(0.15), matrix=transforms.translate(1, 0, 0), material=emissive((1, 0, 0)))
    scene.add(shapes.sphere(0.15), matrix=transforms.translate(-1, 0, 0), material=emissive((0, 0, 1)))
    scene.add(shapes.sphere(0.15), material=emissive((0, 1, 0)))
    return scene


def offscreen(scene, camera, size, object_transform=None, **kwargs):
    from renderer.render.offscreen import OffscreenRenderer

    with OffscreenRenderer(size[0], size[1], samples=1) as r:
        return r.render(scene, camera, object_transform, channels=3, **kwargs)


def pointer(kind, x, y, button=1, **extra):
    return {"type": f"pointer_{kind}", "x": x, "y": y, "button": button, "modifiers": [], **extra}


def half_radius_drag(width, height):
    """Events of a left drag from the centre, half the trackball's radius right."""
    r = min(width, height) / 2
    cx, cy = width / 2, height / 2
    return [pointer("down", cx, cy), pointer("move", cx + r / 2, cy), pointer("up", cx + r / 2, cy)]


def turned_view(orbit, degrees):
    """The orbit camera's view turned about the eye's y axis: what a horizontal drag
    through the centre gives (the trackball point (0, 0, 1) going to (sin a, 0, cos a))."""
    rotation = np.eye(4)
    rotation[:3, :3] = orbit.rotation
    return (transforms.translate(0, 0, -orbit.distance) @ transforms.rotate((0, 1, 0), degrees) @ rotation
            @ transforms.translate(*-orbit.pivot))


# ------------------------------------------------------------------------------------
# events


@pytest.mark.parametrize("event,message", [
    ([1, 2], "must be an object"),
    ({"type": "explode"}, "unknown event type"),
    ({"x": 1}, "unknown event type"),
    ({"type": "pointer_move", "x": "3", "y": 1}, "x must be a finite number"),
    ({"type": "pointer_move", "x": float("nan"), "y": 1}, "x must be a finite number"),
    ({"type": "pointer_move", "x": 1e300, "y": 1}, "x must be a finite number"),
    ({"type": "pointer_down", "x": 1, "y": 1, "button": True}, "button must be 0 to 5"),
    ({"type": "pointer_down", "x": 1, "y": 1, "button": 9}, "button must be 0 to 5"),
    ({"type": "wheel", "dy": None}, "dy must be a finite number"),
    ({"type": "key_down", "key": ""}, "key must be a name"),
    ({"type": "key_down", "key": "x" * 33}, "key must be a name"),
    ({"type": "key_down", "key": "a", "seq": -1}, "seq must be a whole number"),
    ({"type": "key_down", "key": "a", "seq": 1.5}, "seq must be a whole number"),
    ({"type": "key_down", "key": "a", "modifiers": "Shift"}, "modifiers must be a list"),
    ({"type": "ack", "frame": "one"}, "frame must be a finite number"),
])
def test_malformed_events_are_refused_by_name(event, message):
    from renderer.web.view import check_event

    with pytest.raises(EventError, match=message):
        check_event(event)


def test_events_keep_only_what_a_view_uses():
    from renderer.web.view import check_event

    rfb = {"type": "pointer_down", "event_type": "pointer_down", "x": 3, "y": 4.5, "button": 2, "buttons": [2],
           "modifiers": ["Shift"], "timestamp": 1.0, "ntouches": 0, "touches": {}}
    assert check_event(rfb) == {"type": "pointer_down", "x": 3.0, "y": 4.5, "button": 2, "modifiers": ("Shift",)}
    assert check_event({"event_type": "key_down", "key": "ArrowLeft", "seq": 7}) == {
        "type": "key_down", "key": "ArrowLeft", "seq": 7, "modifiers": ()}
    assert check_event({"type": "key_up", "key": "q"}) == {"type": "key_up"}  # changes nothing


def test_browser_key_names():
    from renderer.viewer.keys import action_for, key_name

    assert [key_name(k) for k in ("ArrowLeft", "ArrowUp", "Escape", "Home", "F1", "F12", "+", "t", "Shift", "Tab")] \
        == ["left", "up", "escape", "home", "f1", "f12", "+", "t", None, None]
    assert action_for(key_name("F3"), "orbit").argument == 2  # the third light


def test_method_choice():
    from renderer.web.view import check_method

    methods = ("raster", "raytrace", "auto", "pathtrace")  # the path tracer (issue 23) draws a still view too
    assert [check_method(m) for m in methods] == list(methods)
    with pytest.raises(ArgumentError, match="method must be one of"):
        check_method("magic")


# ------------------------------------------------------------------------------------
# the remote view: events in, frames out


@pytest.fixture
def make_view(gl_available):
    from renderer.web.view import RemoteView

    made = []

    def make(scene, width=160, height=120, **kwargs):
        view = RemoteView(scene, width, height, **kwargs)
        made.append(view)
        return view

    yield make
    for view in made:
        view.close()


def test_the_first_frame_is_the_scene_cameras(make_view):
    scene = marker_scene(camera=True)
    view = make_view(scene)
    drawn = view.draw(view.request())
    assert drawn.image.shape == (120, 160, 3) and drawn.method == "raster"
    np.testing.assert_array_equal(drawn.image, offscreen(scene, scene.camera, (160, 120)))


def test_a_drag_turns_the_view_by_the_trackball_angle(make_view):
    scene = marker_scene()
    view = make_view(scene)
    start = copy.deepcopy(view.session.orbit)
    home = turned_view(start, 0)
    for event in half_radius_drag(160, 120):
        view.handle(event)
    np.testing.assert_allclose(view.session.camera().view, turned_view(start, 30), atol=1e-9)
    assert not np.allclose(home, view.session.camera().view)
    image = view.draw(view.request()).image
    np.testing.assert_array_equal(image, offscreen(scene, view.session.camera(), (160, 120)))
    # the same drag where the page is shown twice as large (a notebook's element): the same turn
    other = make_view(scene)
    for event in half_radius_drag(320, 240):
        other.handle(event, 320, 240)
    np.testing.assert_allclose(other.session.camera().view, turned_view(start, 30), atol=1e-9)


def test_wheel_zooms_and_right_or_shift_drag_pans(make_view):
    scene = marker_scene()
    view = make_view(scene)
    d0, pivot = view.session.orbit.distance, view.session.orbit.pivot.copy()
    assert view.handle({"type": "wheel", "dy": -200.0, "modifiers": []})  # two notches towards the scene
    assert view.session.orbit.distance == pytest.approx(d0 * 0.81)
    assert not view.handle({"type": "wheel", "dy": 0.0, "modifiers": []})
    # right drag: the pivot's plane follows the cursor, so the green marker (at the pivot) moves by the drag
    before = view.draw(view.request()).image

    def green(image):
        rows, cols = np.nonzero((image[..., 1] > 100) & (image[..., 0] < 60) & (image[..., 2] < 60))
        return np.array([cols.mean(), rows.mean()])

    for event in (pointer("down", 50, 50, button=2), pointer("move", 70, 40), pointer("up", 70, 40, button=2)):
        view.handle(event)
    np.testing.assert_allclose(green(view.draw(view.request()).image) - green(before), [20, -10], atol=0.75)
    moved = view.session.orbit.pivot.copy()
    assert not np.allclose(moved, pivot)
    shift = {**pointer("down", 50, 50), "modifiers": ["Shift"]}
    for event in (shift, pointer("move", 40, 50), pointer("up", 40, 50)):
        view.handle(event)
    assert not np.allclose(view.session.orbit.pivot, moved)  # shift + left pans too
    np.testing.assert_allclose(view.session.orbit.distance, d0 * 0.81)  # and turned nothing


def test_course_keys_mean_what_they_mean_in_the_viewer(make_view):
    """Browser key names through the view move the camera exactly as CourseControls
    pressed with the viewer's names does; the mouse does nothing there."""
    from renderer.controls.course import CourseControls
    from renderer.loaders.scene_file import parse_scene

    scene = parse_scene("size 160 120\ncamera 0 -4 3 0 0 0 0 1 1 40\nlight 1 -1 3 1 1 1 1 1\n"
                        "diffuse 0.7 0.4 0.2 1\nteapot 1\n")
    view = make_view(scene, controls="course")
    reference = CourseControls.from_scene(scene)
    keys = [("ArrowLeft", "left"), ("+", "+"), ("ArrowUp", "up"), ("t", "t"), ("ArrowRight", "right"),
            ("s", "s"), ("ArrowDown", "down"), ("g", "g")]
    for dom, name in keys:
        view.handle({"type": "key_down", "key": dom, "modifiers": []})
        reference.press(name)
    np.testing.assert_allclose(view.session.camera().view, reference.camera().view, atol=1e-12)
    np.testing.assert_allclose(view.session.object_transform(), reference.object_transform(), atol=1e-12)
    assert reference.mode == "scale" and reference.tx == pytest.approx(0.06)
    image = view.draw(view.request()).image
    np.testing.assert_array_equal(image, offscreen(scene, reference.camera(), (160, 120), reference.object_transform()))
    camera = view.session.camera().view
    for event in half_radius_drag(160, 120) + [{"type": "wheel", "dy": -300, "modifiers": []}]:
        assert not view.handle(event)
    np.testing.assert_array_equal(view.session.camera().view, camera)
    # a browser shortcut (Ctrl + key) is the browser's, not the view's
    assert not view.handle({"type": "key_down", "key": "r", "modifiers": ["Control"]})
    assert view.handle({"type": "key_down", "key": "r", "modifiers": []})  # reset
    reference.press("r")
    np.testing.assert_allclose(view.session.camera().view, reference.camera().view, atol=1e-12)


def test_light_keys_switch_exactly_their_light(make_view):
    """Three directional lights, red, green and blue, straight onto a white diffuse
    plane filling the view: each pixel is the sum of the lights that are on."""
    scene = Scene(background=(0, 0, 0), camera=Camera.perspective(40).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0)))
    scene.add(shapes.plane(20, 20), material=Material(ambient=(0, 0, 0), diffuse=(1, 1, 1)))
    for colour in ((0.8, 0, 0), (0, 0.6, 0), (0, 0, 0.4)):
        scene.add(DirectionalLight((0, 0, 1), colour))
    view = make_view(scene, 32, 24)

    def shown(*keys):
        for key in keys:
            view.handle({"type": "key_down", "key": key, "modifiers": []})
        image = view.draw(view.request()).image
        assert (image == image[12, 16]).all()
        return tuple(int(c) for c in image[12, 16])

    assert shown() == (204, 153, 102)  # round(255 * (0.8, 0.6, 0.4))
    assert shown("F1") == (0, 153, 102)
    assert shown("F3") == (0, 153, 0)
    assert shown("l") == (0, 0, 0)
    assert shown("l", "F1") == (204, 153, 0)
    assert shown("F3") == (204, 153, 102)


def test_front_end_keys_are_handed_back(make_view):
    view = make_view(marker_scene())
    changes = view.changes
    for key in ("h", "p", "q", "Escape"):
        assert not view.handle({"type": "key_down", "key": key, "modifiers": []})
    assert view.requests == ["help", "screenshot", "quit", "quit"] and view.changes == changes


def test_the_multi_view_key_lays_out_the_windows_cells(make_view):
    from renderer.render.grid import axis_cameras

    scene = marker_scene(camera=True)
    view = make_view(scene, 160, 120)
    view.handle({"type": "key_down", "key": "m", "modifiers": []})
    image = view.draw(view.request()).image
    assert image.shape == (120, 160, 3)
    np.testing.assert_array_equal(image[:60, :80], offscreen(scene, scene.camera, (80, 60)))  # the view, top left
    front = axis_cameras(scene, 80 / 60)[0]
    np.testing.assert_array_equal(image[:60, 80:], offscreen(scene, front, (80, 60)))


def test_a_still_view_is_ray_traced_where_the_ray_tracer_can(make_view):
    from renderer.loaders.scene_file import load_scene
    from renderer.render.offscreen import OffscreenRenderer

    scene = load_scene(SPHERES)
    view = make_view(scene, 96, 72, method="raytrace")
    moving, still = view.draw(view.request()), view.draw(view.request(), still=True)
    with OffscreenRenderer(96, 72, samples=1) as r:
        raster = r.render(scene, method="raster", channels=3)
        traced = r.render(scene, method="raytrace", channels=3)
    assert (moving.method, still.method) == ("raster", "raytrace")
    np.testing.assert_array_equal(moving.image, raster)
    np.testing.assert_array_equal(still.image, traced)
    assert not np.array_equal(raster, traced)
    view.handle({"type": "key_down", "key": "w", "modifiers": []})  # wireframe is the rasterizer's
    assert view.draw(view.request(), still=True).method == "raster"


def test_a_closed_view_releases_its_renderer(make_view):
    view = make_view(marker_scene())
    view.handle({"type": "key_down", "key": "m", "modifiers": []})
    view.draw(view.request())
    renderers = [view.renderer, *view._cells.values()]
    view.close()
    assert all(r._gl is None for r in renderers)
    view.close()  # twice is fine


# ------------------------------------------------------------------------------------
# the server, through aiohttp's client


class Client:
    """One tab, as the page is: sends events with a seq, acknowledges each frame."""

    def __init__(self, ws):
        self.ws = ws
        self.seq = 0
        self.frames = []  # headers

    async def send(self, event):
        self.seq += 1
        await self.ws.send_str(json.dumps({**event, "seq": self.seq}))
        return self.seq

    async def frame(self, timeout=30.0):
        while True:
            message = await asyncio.wait_for(self.ws.receive(), timeout)
            if message.type == aiohttp.WSMsgType.BINARY:
                break
            if message.type != aiohttp.WSMsgType.TEXT:
                raise ConnectionError(f"the connection closed: {message}")
        data = message.data
        length = struct.unpack(">I", data[:4])[0]
        header = json.loads(data[4:4 + length])
        await self.ws.send_str(json.dumps({"type": "ack", "frame": header["frame"]}))
        image = np.asarray(Image.open(io.BytesIO(data[4 + length:])).convert("RGB"))
        assert Image.open(io.BytesIO(data[4 + length:])).format == header["format"].upper()
        self.frames.append(header)
        return header, image

    async def still(self, seq=None, timeout=30.0):
        """The first still frame that includes event ``seq`` (default: the last sent)."""
        seq = self.seq if seq is None else seq
        while True:
            header, image = await self.frame(timeout)
            if header["still"] and header["seq"] >= seq:
                return header, image


def serve(scene, scenario, **kwargs):
    """Run ``scenario(server, http, url)`` against a ViewServer on 127.0.0.1 (a free port)."""
    from renderer.web.server import ViewServer

    async def main():
        server = ViewServer(scene, host="127.0.0.1", port=0, **kwargs)
        url = await server.start()
        try:
            async with aiohttp.ClientSession() as http:
                return await scenario(server, http, url)
        finally:
            await server.stop()

    return asyncio.run(main())


def ws_url(url):
    return url.replace("http://", "ws://").replace("/?token=", "/ws?token=")


def test_every_request_needs_the_token(gl_available):
    scene = marker_scene(camera=True)

    async def scenario(server, http, url):
        base = url.split("?")[0]
        assert server.host == "127.0.0.1" and re.fullmatch(r"http://127\.0\.0\.1:\d+/\?token=[\w-]{32}", url)
        statuses = {}
        for path in ("", "viewer.js", "ws", "nothing"):
            for query in ("", "?token=", "?token=wrong", f"?token={server.token}x"):
                async with http.get(base + path + query) as response:
                    statuses[path + query] = response.status
        assert set(statuses.values()) == {403}, statuses
        with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
            await http.ws_connect(ws_url(url).replace(server.token, "wrong"))
        assert refused.value.status == 403
        async with http.get(url) as response:
            page = await response.text()
            assert response.status == 200 and response.headers["Cache-Control"] == "no-store"
            assert "script-src 'self'" in response.headers["Content-Security-Policy"]
        assert f'width="160" height="120"' in page and f"viewer.js?token={server.token}" in page
        async with http.get(base + "viewer.js?token=" + server.token) as response:
            assert response.status == 200 and "WebSocket" in await response.text()
        async with http.get(base + "nothing?token=" + server.token) as response:
            assert response.status == 404  # nothing else is served, with or without the token
        return True

    assert serve(scene, scenario, size=(160, 120))
    from renderer.web.server import ViewServer

    assert ViewServer(scene).token != ViewServer(scene).token  # a random one each time


def test_frames_png_when_still_jpeg_while_moving(gl_available):
    scene = marker_scene(camera=True)

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        header, image = await tab.frame()
        assert (header["format"], header["still"], header["seq"], header["method"]) == ("png", True, 0, "raster")
        np.testing.assert_array_equal(image, offscreen(scene, scene.camera, (160, 120)))  # exact: PNG
        start = copy.deepcopy(server.tabs[1].view.session.orbit)
        for event in half_radius_drag(160, 120):
            await tab.send(event)
        header, moving = await tab.frame()
        assert header["format"] == "jpeg" and not header["still"]
        header, image = await tab.still()
        camera = server.tabs[1].view.session.camera()
        np.testing.assert_allclose(camera.view, turned_view(start, 30), atol=1e-9)
        np.testing.assert_array_equal(image, offscreen(scene, camera, (160, 120)))
        assert np.abs(moving.astype(int) - image).mean() < 3  # the JPEG of a frame of the drag
        # still: nothing more is sent
        with pytest.raises(asyncio.TimeoutError):
            await tab.frame(timeout=0.8)
        # an event that changes nothing is answered by the same picture, not drawn again
        drawn = header["drawn"]
        seq = await tab.send({"type": "key_down", "key": "x", "modifiers": []})
        header, same = await tab.still(seq)
        np.testing.assert_array_equal(same, image)
        assert header["drawn"] == drawn
        return True

    assert serve(scene, scenario, size=(160, 120))


def test_input_faster_than_frames_coalesces(gl_available, monkeypatch):
    """A renderer that takes 0.2 s a frame, and 60 drag events in 0.6 s: a handful of
    frames, each of the view as it was when the previous one was done, and the last
    still frame the view after every event, soon after the last one."""
    from renderer.web.view import RemoteView

    draws = []
    real_draw = RemoteView.draw

    def slow_draw(self, request, still=False):
        time.sleep(0.2)
        draws.append(request.seq)
        return real_draw(self, request, still)

    monkeypatch.setattr(RemoteView, "draw", slow_draw)
    scene = marker_scene()

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        await tab.frame()
        await tab.send(pointer("down", 80, 60))
        for i in range(60):
            await tab.send(pointer("move", 80 + i, 60 + i / 3))
            await asyncio.sleep(0.01)
        last = await tab.send(pointer("up", 139, 80))
        sent = time.monotonic()
        header, image = await tab.still(last)
        waited = time.monotonic() - sent
        return header, image, waited, server.tabs[1].view.session.camera()

    header, image, waited, camera = serve(scene, scenario, size=(160, 120))
    assert len(draws) <= 8, draws  # 1 + about 0.6 / 0.2, against 62 events
    assert draws == sorted(draws) and draws[-1] >= 60
    assert waited < 1.5  # the frame in hand, one more, the still delay (0.65 s); a queue would be 12 s
    np.testing.assert_array_equal(image, offscreen(scene, camera, (160, 120)))
    # the events' sum, by an orbit camera of our own
    from renderer.controls.orbit import OrbitCamera

    orbit, previous = OrbitCamera.from_scene(scene), (80, 60)
    for i in range(60):
        orbit.drag(*previous, 80 + i, 60 + i / 3, 160, 120)
        previous = (80 + i, 60 + i / 3)
    orbit.drag(*previous, 139, 80, 160, 120)
    np.testing.assert_allclose(camera.view, orbit.camera().view, atol=1e-9)


def test_tabs_have_their_own_views_and_free_them(gl_available):
    scene = marker_scene(camera=True)

    async def scenario(server, http, url):
        first, second = Client(await http.ws_connect(ws_url(url))), Client(await http.ws_connect(ws_url(url)))
        _, image1 = await first.frame()
        _, image2 = await second.frame()
        np.testing.assert_array_equal(image1, image2)
        assert sorted(server.tabs) == [1, 2]
        for event in half_radius_drag(160, 120):
            await first.send(event)
        _, turned = await first.still()
        assert not np.array_equal(turned, image1)
        with pytest.raises(asyncio.TimeoutError):
            await second.frame(timeout=0.6)  # the other tab's view did not move
        np.testing.assert_allclose(server.tabs[2].view.session.camera().view, scene.camera.view, atol=1e-12)
        renderer = server.tabs[1].view.renderer
        await first.ws.close()
        for _ in range(100):
            if 1 not in server.tabs:
                break
            await asyncio.sleep(0.05)
        assert sorted(server.tabs) == [2] and renderer._gl is None  # its GL context is released
        third = Client(await http.ws_connect(ws_url(url)))  # a new view
        await third.frame()
        assert sorted(server.tabs) == [2, 3]
        return True

    assert serve(scene, scenario, size=(160, 120), max_views=2)


def test_a_third_tab_over_max_views_gets_503(gl_available):
    async def scenario(server, http, url):
        tabs = [Client(await http.ws_connect(ws_url(url))) for _ in range(2)]
        for tab in tabs:
            await tab.frame()
        with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
            await http.ws_connect(ws_url(url))
        return refused.value.status

    assert serve(marker_scene(), scenario, size=(32, 24), max_views=2) == 503


def test_malformed_and_oversized_messages_are_dropped_with_a_log_line(gl_available, caplog):
    scene = marker_scene(camera=True)

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        await tab.frame()
        for text in ("garbage", "[1, 2]", '{"type": "pointer_move", "x": "1", "y": 2}', '{"type": "nope"}',
                     '{"type": "key_down", "key": "' + "a" * 5000 + '"}', "[" * 2000 + "]" * 2000,
                     json.dumps({"type": "wheel", "dy": "inf"})):
            await tab.ws.send_str(text)
        await tab.ws.send_bytes(b"\x00" * 100)
        seq = await tab.send({"type": "key_down", "key": "w", "modifiers": []})  # still served: wireframe on
        header, image = await tab.still(seq)
        np.testing.assert_array_equal(image, offscreen(scene, scene.camera, (160, 120), wireframe=True))
        # over MAX_MESSAGE_BYTES: that tab's connection is closed; the server serves on
        await tab.ws.send_str("x" * ((1 << 20) + 1))
        message = await tab.ws.receive(timeout=10)
        assert message.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED)
        other = Client(await http.ws_connect(ws_url(url)))
        await other.frame()
        return True

    with caplog.at_level(logging.INFO, logger="renderer.web"):
        assert serve(scene, scenario, size=(160, 120))
    dropped = [r.getMessage() for r in caplog.records if "dropped" in r.getMessage()]
    assert len(dropped) == 8, dropped
    assert sum("malformed" in m for m in dropped) == 6 and any("binary" in m for m in dropped)
    assert any("characters (at most 4096)" in m for m in dropped)
    assert any("view 1: connection closed" in r.getMessage() or "view 1 closed" in r.getMessage()
               for r in caplog.records)


def test_help_and_screenshot_keys(gl_available):
    scene = marker_scene(camera=True)

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        await tab.frame()
        await tab.send({"type": "key_down", "key": "h", "modifiers": []})
        message = await tab.ws.receive(timeout=10)
        assert "orbit (trackball)" in json.loads(message.data)["help"]
        await tab.send({"type": "key_down", "key": "p", "modifiers": []})
        header, image = await tab.frame()
        assert header["save"] == "markers-001.png" and header["format"] == "png"
        np.testing.assert_array_equal(image, offscreen(scene, scene.camera, (160, 120)))
        return True

    assert serve(scene, scenario, size=(160, 120))


# the path tracer: rasterized while the view moves, refined in passes once it is still

def lit_markers() -> Scene:
    """The markers over a lit grey floor: path tracing gives noise to converge."""
    scene = marker_scene(camera=True)
    scene.add(shapes.cube(1.0), matrix=transforms.translate(0, -0.6, 0) @ transforms.scale(3, 0.2, 3),
              material=Material(diffuse=(0.8, 0.8, 0.8)))
    scene.lights.append(DirectionalLight((0.3, 1, 0.5), (1, 1, 1)))
    return scene


def test_a_still_view_is_path_traced_in_passes_of_growing_spp(gl_available):
    """The first frame rasterized, then passes of 1, 4, 16 spp, each adding to the
    last's samples: the last (PNG) has the bytes of render(method="pathtrace",
    spp=16, seed=7) of the same camera, each earlier one about render(spp=n)'s."""
    scene = lit_markers()
    size = (40, 30)

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        frames = []
        while True:
            header, image = await tab.frame()
            frames.append((header, image))
            if header["still"]:
                break
        # and after a drag, the same again from the new camera
        for event in half_radius_drag(*size):
            await tab.send(event)
        again = []
        while True:
            header, image = await tab.frame()
            if header["seq"] >= tab.seq:
                again.append((header, image))
                if header["still"]:
                    break
        return frames, again, server.tabs[1].view.session.camera(), server.tabs[1].cancelled

    frames, again, camera, cancelled = serve(lit_markers(), scenario, size=size, method="pathtrace", spp=16,
                                             seed=7, max_bounces=3)
    for run, cam in ((frames, scene.camera), (again, camera)):
        kinds = [(h["method"], h.get("spp"), h["format"], h["still"]) for h, _ in run]
        assert kinds == [("raster", None, "jpeg", False), ("pathtrace", 1, "jpeg", False),
                         ("pathtrace", 4, "jpeg", False), ("pathtrace", 16, "png", True)], kinds
        np.testing.assert_array_equal(run[-1][1], offscreen(scene, cam, size, method="pathtrace", spp=16, seed=7,
                                                            max_bounces=3))
        for (header, image) in run[1:3]:  # JPEGs of render(spp=n)
            exact = offscreen(scene, cam, size, method="pathtrace", spp=header["spp"], seed=7, max_bounces=3)
            assert np.abs(image.astype(int) - exact).mean() < 6
    assert not np.array_equal(frames[-1][1], again[-1][1])
    assert cancelled == 0


def test_input_during_path_tracing_stops_it_and_the_next_frame_is_rasterized(gl_available):
    scene = lit_markers()
    size = (40, 30)

    async def scenario(server, http, url):
        tab = Client(await http.ws_connect(ws_url(url)))
        while True:
            header, _ = await tab.frame()
            if header["method"] == "pathtrace" and header["spp"] >= 256:
                break
        assert header["spp"] == 256
        view = server.tabs[1].view
        seq = await tab.send({"type": "wheel", "dy": 100, "modifiers": []})
        stopped = time.monotonic()
        while True:
            header, image = await tab.frame()
            if header["seq"] >= seq:
                break
        waited = time.monotonic() - stopped
        first = header
        assert server.tabs[1].cancelled == 1
        assert 256 <= server.tabs[1].stopped_at < 512  # at once: not on to the next pass (1024)
        while True:  # refined again from one sample, of the new view
            header, image = await tab.frame()
            if header["method"] == "pathtrace":
                break
        return first, header, waited, view.session.camera()

    first, refined, waited, camera = serve(scene, scenario, size=size, method="pathtrace", spp=100000)
    assert (first["method"], first["format"], first["still"], first.get("spp")) == ("raster", "jpeg", False, None)
    assert waited < 2.0  # not the 100000 samples (minutes): stopped within one
    assert refined["spp"] == 1 and refined["seq"] == first["seq"]


def test_path_traced_passes_keep_to_the_frames_in_flight(gl_available):
    """A page that acknowledges nothing gets MAX_IN_FLIGHT frames (the rasterized
    one and the first pass), not one per pass; once it acknowledges, the last pass."""
    from renderer.web.server import MAX_IN_FLIGHT

    scene = lit_markers()

    async def raw(ws, timeout):
        message = await asyncio.wait_for(ws.receive(), timeout)
        assert message.type == aiohttp.WSMsgType.BINARY
        length = struct.unpack(">I", message.data[:4])[0]
        return json.loads(message.data[4:4 + length])

    async def scenario(server, http, url):
        ws = await http.ws_connect(ws_url(url))
        headers = [await raw(ws, 30.0)]
        with pytest.raises(asyncio.TimeoutError):
            while True:
                headers.append(await raw(ws, 1.5))
        tab = server.tabs[1]
        assert not tab.refining or tab.frames - tab.acked >= MAX_IN_FLIGHT
        unacked = list(headers)
        await ws.send_str(json.dumps({"type": "ack", "frame": headers[-1]["frame"]}))
        headers.append(await raw(ws, 30.0))
        return unacked, headers[-1], tab.skipped

    unacked, last, skipped = serve(scene, scenario, size=(40, 30), method="pathtrace", spp=64)
    assert len(unacked) == MAX_IN_FLIGHT
    assert [(h["method"], h.get("spp")) for h in unacked] == [("raster", None), ("pathtrace", 1)]
    assert (last["method"], last["spp"], last["still"], last["format"]) == ("pathtrace", 64, True, "png")
    assert skipped == 2  # the passes of 4 and 16 spp: traced, not sent


# ------------------------------------------------------------------------------------
# `renderer serve`, the process


def start_serve(*args, env=None):
    """`python -m renderer serve ...` on 127.0.0.1 (a free port); returns the
    process and the URL it printed."""
    proc = subprocess.Popen([sys.executable, "-m", "renderer", "serve", *args, "--port", "0"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, preexec_fn=_default_signals)
    line = proc.stdout.readline()
    match = re.search(r"http://\S+", line)
    if match is None:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"no URL printed: {line!r} {out!r} {err!r}")
    return proc, match.group(0)


def _default_signals():
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C's default action, whatever pytest inherited
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signals_stop_the_server_cleanly(gl_available, sig):
    import urllib.request

    proc, url = start_serve(str(SPHERES), "--size", "64x48")
    try:
        assert url.startswith("http://127.0.0.1:")

        async def connect():
            async with aiohttp.ClientSession() as http:
                tab = Client(await http.ws_connect(ws_url(url)))
                await tab.frame()
                proc.send_signal(sig)
                message = await tab.ws.receive(timeout=20)  # the server closes the tab: 1001, going away
                return message

        message = asyncio.run(connect())
        assert message.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert f"stopped ({signal.Signals(sig).name})" in err and "view 1 closed, 0 open" in err
    assert "Traceback" not in err
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)  # nothing listens any more


# these two fail before the server listens: they run in process (tests/cli_inproc.py)
def test_serve_refuses_a_foreign_host(gl_available):
    # not loopback: a warning, then (TEST-NET-1 is no address of this machine) no socket at all
    res = run_cli("serve", SPHERES, "--host", "192.0.2.1", "--size", "32x24", "--port", "0", cwd=REPO, limit=120)
    assert "warning: listening on 192.0.2.1, not only this machine" in res.stderr
    assert res.returncode == 2 and "cannot listen on 192.0.2.1" in res.stderr


def test_a_missing_extra_is_named():
    code = ("import sys; sys.modules['aiohttp'] = None; from renderer.cli import main; "
            f"sys.exit(main(['serve', {str(SPHERES)!r}]))")
    res = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    assert res.stderr.strip() == ("renderer: error: renderer serve needs aiohttp, which is not installed: "
                                  "pip install 'cse167-renderer[web]'")
    code = ("import sys; sys.modules['jupyter_rfb'] = None; import renderer\n"
            "try:\n    renderer.Widget\nexcept ImportError as exc:\n    print(type(exc).__name__, exc)")
    res = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert res.stdout.strip() == ("MissingExtraError renderer.Widget needs jupyter_rfb, which is not installed: "
                                  "pip install 'cse167-renderer[notebook]'")


def test_serve_applies_the_sandbox_and_budgets(tmp_path):
    outside = tmp_path / "outside.obj"
    outside.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    folder = tmp_path / "scene"
    folder.mkdir()
    (folder / "s.txt").write_text(f"size 32 24\ncamera 0 0 5 0 0 0 0 1 0 45\nmesh {outside}\n")
    res = run_cli("serve", folder / "s.txt", "--sandbox", "--port", "0", cwd=REPO, limit=60)
    assert res.returncode == 2 and "s.txt:3:" in res.stderr and "sandbox" in res.stderr.lower(), res.stderr
    res = run_cli("serve", SPHERES, "--size", "4000x4000", "--max-pixel-samples", "1M", "--port", "0", cwd=REPO,
                  limit=60)
    assert res.returncode == 2 and "max-pixel-samples" in res.stderr, res.stderr


# ------------------------------------------------------------------------------------
# the notebook widget


@pytest.fixture
def widget_class(gl_available):
    pytest.importorskip("jupyter_rfb", reason="jupyter_rfb is not installed: pip install -e '.[test]'")
    from renderer.web.widget import Widget

    made = []

    def make(*args, **kwargs):
        w = Widget(*args, **kwargs)
        made.append(w)
        return w

    yield make
    for w in made:
        w.close()


def rfb_message(widget, event):
    """Hand ``event`` to the widget as a notebook's message reaches it (jupyter_rfb's
    _rfb_handle_msg turns it into the event handle_event gets)."""
    widget._rfb_handle_msg(widget, {"timestamp": 0.0, "modifiers": [], "buttons": [], **event}, [])


def test_widget_events_in_frames_out(widget_class):
    import renderer

    scene = marker_scene(camera=True)
    widget = widget_class(scene, size=(160, 120))
    assert isinstance(widget, renderer.Widget)
    assert (widget.css_width, widget.css_height, widget.resizable) == ("160px", "120px", False)
    first = widget.snapshot()
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    np.testing.assert_array_equal(first, offscreen(scene, scene.camera, (160, 120)))
    np.testing.assert_array_equal(widget.get_frame(), first)
    start = copy.deepcopy(widget.view.session.orbit)
    # shown twice as large in the notebook: the resize event says so, and the drag is in its pixels
    rfb_message(widget, {"type": "resize", "width": 320, "height": 240, "ratio": 1})
    for event in half_radius_drag(320, 240):
        rfb_message(widget, event)
    camera = widget.view.session.camera()
    np.testing.assert_allclose(camera.view, turned_view(start, 30), atol=1e-9)
    np.testing.assert_array_equal(widget.snapshot(), offscreen(scene, camera, (160, 120)))
    rfb_message(widget, {"type": "key_down", "key": "F1"})  # nothing to switch: the markers are self-lit
    rfb_message(widget, {"type": "wheel", "dx": 0, "dy": -100, "x": 1, "y": 1})
    assert widget.view.session.orbit.distance == pytest.approx(start.distance * 0.9)
    widget.handle_event({"type": "pointer_move", "x": "left"})  # dropped, logged
    snap = widget.snapshot()
    snap[:] = 0  # a copy: the widget's frame is its own
    assert widget.snapshot().any()
    widget.close()
    assert widget.view.renderer._gl is None


def test_widget_starts_from_the_camera_given(widget_class):
    scene = marker_scene()
    camera = Camera.perspective(30).look_at((2, 1, 4), (0, 0, 0), (0, 1, 0))
    widget = widget_class(scene, camera, (80, 60))
    np.testing.assert_array_equal(widget.snapshot(), offscreen(scene, camera, (80, 60)))


NOTEBOOK = [
    "import sys; sys.path.insert(0, {repo!r})",
    "import numpy as np, renderer\n"
    "from renderer import Camera, Material, Scene, shapes, transforms\n"
    "scene = Scene(background=(0, 0, 0), camera=Camera.perspective(40).look_at((0, 0.5, 5), (0, 0, 0), (0, 1, 0)))\n"
    "for x, rgb in ((1, (1, 0, 0)), (-1, (0, 0, 1)), (0, (0, 1, 0))):\n"
    "    scene.add(shapes.sphere(0.15), matrix=transforms.translate(x, 0, 0), "
    "material=Material(ambient=(0, 0, 0), emission=rgb))\n"
    "widget = renderer.Widget(scene, size=(160, 120))\n"
    "widget",
    "for event in ({{'type': 'pointer_down', 'x': 80, 'y': 60, 'button': 1, 'modifiers': []}},\n"
    "              {{'type': 'pointer_move', 'x': 110, 'y': 60, 'modifiers': []}},\n"
    "              {{'type': 'pointer_up', 'x': 110, 'y': 60, 'button': 1, 'modifiers': []}}):\n"
    "    widget.handle_event(event)\n"
    "frame = widget.snapshot()\n"
    "np.save({out!r}, frame)\n"
    "np.save({view!r}, widget.view.session.camera().view)\n"
    "print(frame.shape, frame.dtype)",
]


def test_a_notebook_makes_a_widget_sends_events_and_takes_a_snapshot(gl_available, tmp_path):
    nbformat = pytest.importorskip("nbformat", reason="nbformat is not installed: pip install -e '.[test]'")
    nbclient = pytest.importorskip("nbclient", reason="nbclient is not installed: pip install -e '.[test]'")
    pytest.importorskip("ipykernel", reason="ipykernel is not installed: pip install -e '.[test]'")
    pytest.importorskip("jupyter_rfb", reason="jupyter_rfb is not installed: pip install -e '.[test]'")
    out, view = tmp_path / "frame.npy", tmp_path / "view.npy"
    cells = [c.format(repo=str(REPO), out=str(out), view=str(view)) for c in NOTEBOOK]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = nb.cells[2].outputs
    widget_output = [o for o in nb.cells[1].outputs if o.get("output_type") == "execute_result"]
    assert widget_output and "application/vnd.jupyter.widget-view+json" in widget_output[0]["data"]
    assert outputs[0]["text"].strip() == "(120, 160, 3) uint8"
    scene = marker_scene(camera=True)
    from renderer.controls.orbit import OrbitCamera

    start = OrbitCamera.from_scene(scene)
    np.testing.assert_allclose(np.load(view), turned_view(start, 30), atol=1e-9)  # 30 px of a 60 px radius
    camera = Camera.perspective(40).set_view(np.load(view))
    np.testing.assert_array_equal(np.load(out), offscreen(scene, camera, (160, 120)))
