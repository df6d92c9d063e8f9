"""`renderer serve` over the loopback, measured in a real browser: input-to-new-frame
latency and frames per second at 640x480, for W1 (one sphere of ~80k triangles)
and scenes/teapot_room.txt.

    python benchmarks/web.py                    # both, about a minute; writes benchmarks/WEB.md
    python benchmarks/web.py --presses 20 --drag-seconds 2 --out /tmp/web.md

Each workload's server is its own process (`renderer serve`, or this file with
--serve W1 for the workload built in Python), on 127.0.0.1 at a free port; the page
runs in Debian's headless Chromium, driven by selenium. The page measures, with
its own clock (performance.now), from the moment it sends an event to the moment
the first frame that includes it is drawn on its canvas (decoded, drawn, after
the server rendered, encoded and sent it):

- *key*: one arrow key at a time (the orbit turns 5 degrees), each after the view
  is still again: the latency of one change, the JPEG frame;
- *drag*: pointer moves every 8 ms (a 125 Hz mouse) along a circle for a few
  seconds: the latency of each move under load (coalesced: a move waits for the
  frame in progress, then is in the next) and the frames drawn per second.

Synthetic DOM events (dispatched by the page's script) stand in for a person's
hand, so WebDriver's own round trips are not in the numbers.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

DRAG_SCRIPT = """
const [seconds, done] = [arguments[0], arguments[arguments.length - 1]];
const canvas = document.getElementById("view"), view = window.rendererView;
const box = canvas.getBoundingClientRect(), cx = box.left + box.width / 2, cy = box.top + box.height / 2;
const fire = (type, x, y, buttons) => canvas.dispatchEvent(new PointerEvent(type, {
  clientX: x, clientY: y, buttons, button: 0, pointerId: 1, bubbles: true}));
view.latencies = [];
const frames0 = view.frames, start = performance.now();
fire("pointerdown", cx + 100, cy, 1);
let k = 0;
const timer = setInterval(() => {
  k += 1;
  const a = k * 0.05;
  fire("pointermove", cx + 100 * Math.cos(a), cy + 100 * Math.sin(a), 1);
  if (performance.now() - start > seconds * 1000) {
    clearInterval(timer);
    const frames = view.frames - frames0, elapsed = (performance.now() - start) / 1000;
    fire("pointerup", cx + 100 * Math.cos(a), cy + 100 * Math.sin(a), 0);
    setTimeout(() => done({frames, elapsed, moves: k, latencies: view.latencies.slice()}), 300);
  }
}, 8);
"""


def serve_w1(port: int) -> None:
    """The child: W1's scene (its camera as the scene's) behind a ViewServer."""
    from workloads import build, to_renderer_scene

    from renderer.web.server import ViewServer

    scene, camera = to_renderer_scene(build("W1"))
    scene.camera = camera
    server = ViewServer(scene, (640, 480), port=port, name="W1")
    server.check()
    server.run(on_start=lambda url: print(f"serving W1 at {url}", flush=True))


def start(workload: str):
    if workload == "W1":
        command = [sys.executable, __file__, "--serve", "W1"]
    else:
        command = [sys.executable, "-m", "renderer", "serve", str(ROOT / "scenes" / "teapot_room.txt"), "--size",
                   "640x480", "--port", "0", "--quiet"]
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    match = re.search(r"http://127\.0\.0\.1:\d+/\?token=\S+", line)
    if match is None:
        proc.kill()
        raise SystemExit(f"the server did not start: {line!r} {proc.communicate()[1]!r}")
    return proc, match.group(0)


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or shutil.which("chromium-browser")
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     "--force-device-scale-factor=1", "--window-size=760,800"):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
                              options=options)
    driver.set_script_timeout(120)
    return driver


def wait_still(driver, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = driver.execute_script("return window.rendererView")
        header = state and state["header"]
        if header and header["still"] and header["seq"] >= state["seq"]:
            return state
        time.sleep(0.01)
    raise SystemExit("no still frame in time")


def stats(values) -> tuple[float, float]:
    a = np.asarray(values, float)
    return float(np.median(a)), float(np.percentile(a, 95))


def measure(workload: str, presses: int, drag_seconds: float) -> dict:
    proc, url = start(workload)
    driver = browser()
    try:
        driver.get(url)
        wait_still(driver)
        keys, renders = [], []
        for i in range(presses + 2):
            driver.execute_script("window.rendererView.latencies = [];"
                                  "document.getElementById('view').dispatchEvent(new KeyboardEvent('keydown', "
                                  "{key: 'ArrowLeft', bubbles: true}))")
            state = wait_still(driver)
            if i >= 2:  # the first presses compile and warm up
                keys.append(state["latencies"][0])
                renders.append(state["header"]["render_ms"])
        drag = driver.execute_async_script(DRAG_SCRIPT, drag_seconds)
        wait_still(driver)
    finally:
        driver.quit()
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
    key_median, key_p95 = stats(keys)
    drag_median, drag_p95 = stats(drag["latencies"])
    return {"workload": workload, "key_median": key_median, "key_p95": key_p95, "drag_median": drag_median,
            "drag_p95": drag_p95, "fps": drag["frames"] / drag["elapsed"], "moves": drag["moves"],
            "frames": drag["frames"], "render_ms": float(np.median(renders)), "presses": len(keys)}


READING = """\
Reading it: one key press costs the server's render, a JPEG encode (under 1 ms at
640x480), the loopback and the page's decode and draw; W1's 80k triangles take
llvmpipe about 18 ms, the teapot room 7. During a drag the moves (125 a second)
outnumber the frames two to one: they coalesce, so a move waits at most for the
frame in progress and is in the next one, and the latency stays within two
frames instead of growing. Both scenes then show about 60 frames a second, the
teapot room no more than W1 although it renders in less than half the time, so
there the limit is not the renderer but the round trip of the page (at most two
frames in flight, each acknowledged once drawn) and headless Chromium's pacing."""


def report(rows, seconds: float, args) -> str:
    from machine import cpu_model

    from renderer.gl.context import create_context, gl_info

    gl = create_context()
    try:
        with gl.ctx:
            info = gl_info(gl.ctx)
    finally:
        gl.release()
    chromium = subprocess.run([shutil.which("chromium") or "chromium", "--version"], capture_output=True,
                              text=True).stdout.strip()
    lines = [
        "# `renderer serve` latency and frame rate",
        "",
        f"Measured {datetime.datetime.now():%Y-%m-%d %H:%M} with `python benchmarks/web.py --presses {args.presses} "
        f"--drag-seconds {args.drag_seconds:g}` in {seconds / 60:.1f} min.",
        "",
        f"- CPU: {cpu_model()}, {os.cpu_count()} cores; GL: {info['renderer']}; {info['version']}",
        f"- {chromium}, headless, on the same machine; Python {platform.python_version()}; "
        f"load average (1 min) before and after: {args.load_before:.1f}, {os.getloadavg()[0]:.1f}",
        "- 640x480, samples 1 (`renderer serve`'s default), JPEG quality 80 while moving, over the loopback "
        "(127.0.0.1). Latency: from the page sending an event to the first frame including it drawn on the "
        "page's canvas, by the page's clock. *key*: one arrow key at a time (a 5-degree turn), each once the "
        "view is still again; *drag*: a move every 8 ms (a 125 Hz mouse) for the whole drag, each move's "
        "latency; *fps*: frames drawn per second during the drag; *render*: the server's render time of a "
        "frame (median, from the frames' headers).",
        "",
        "| workload | key latency median (ms) | key p95 (ms) | drag latency median (ms) | drag p95 (ms) | "
        "drag fps | render (ms) | moves / frames |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    names = {"W1": "W1 (one sphere, 79,600 triangles)", "teapot_room": "teapot_room (`scenes/teapot_room.txt`)"}
    for r in rows:
        lines.append(f"| {names[r['workload']]} | {r['key_median']:.1f} | {r['key_p95']:.1f} | "
                     f"{r['drag_median']:.1f} | {r['drag_p95']:.1f} | {r['fps']:.1f} | {r['render_ms']:.1f} | "
                     f"{r['moves']} / {r['frames']} |")
    lines += ["", READING, "", "Raw numbers:", "", "```json", json.dumps(rows, indent=1), "```", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workloads", default="W1,teapot_room")
    parser.add_argument("--presses", type=int, default=40)
    parser.add_argument("--drag-seconds", type=float, default=4.0)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "WEB.md"))
    parser.add_argument("--serve", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve_w1(0)
        return
    args.load_before = os.getloadavg()[0]
    started = time.monotonic()
    rows = []
    for workload in args.workloads.split(","):
        row = measure(workload, args.presses, args.drag_seconds)
        print(json.dumps(row), flush=True)
        rows.append(row)
    text = report(rows, time.monotonic() - started, args)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
