"""PngWriter: PNG files written on worker threads, byte for byte as save_png writes them."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from renderer.errors import RendererError
from renderer.io.images import save_png
from renderer.io.png_writer import PngWriter


def _images(n, h=24, w=32):
    rng = np.random.default_rng(167)
    return [rng.integers(0, 256, (h, w, 4), dtype=np.uint8) for _ in range(n)]


def test_writes_the_same_bytes_as_save_png(tmp_path):
    images = _images(20)
    with PngWriter(max_workers=2, compress_level=6) as writer:
        for i, image in enumerate(images):
            writer.write(tmp_path / f"frame{i:02d}.png", image)
    assert writer.written == 20
    for i, image in enumerate(images):
        expected = save_png(tmp_path / f"ref{i:02d}.png", image, compress_level=6).read_bytes()
        assert (tmp_path / f"frame{i:02d}.png").read_bytes() == expected
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


@pytest.mark.parametrize("level", [0, 9])
def test_compress_level_is_used(tmp_path, level):
    (image,) = _images(1)
    with PngWriter(compress_level=level) as writer:
        writer.write(tmp_path / "a.png", image)
    assert (tmp_path / "a.png").read_bytes() == save_png(tmp_path / "b.png", image, compress_level=level).read_bytes()


def test_close_reraises_the_first_error_and_writes_the_rest(tmp_path):
    images = _images(4)
    writer = PngWriter(max_workers=1)
    writer.write(tmp_path / "ok0.png", images[0])
    writer.write(tmp_path / "missing" / "bad.png", images[1])  # folder does not exist
    writer.write(tmp_path / "missing2" / "bad.png", images[2])
    with pytest.raises(RendererError, match="does not exist") as caught:
        writer.close()
    assert "missing" in str(caught.value) and "missing2" not in str(caught.value)
    assert (tmp_path / "ok0.png").exists()
    writer.close()  # the error is reported once
    with pytest.raises(RendererError, match="closed"):
        writer.write(tmp_path / "late.png", images[3])


def test_write_reports_an_earlier_failure(tmp_path):
    (image,) = _images(1)
    writer = PngWriter(max_workers=1)
    writer.write(tmp_path / "nope" / "x.png", image).exception()  # wait for it to fail
    with pytest.raises(RendererError, match="does not exist"):
        writer.write(tmp_path / "y.png", image)
    writer.close()


def test_context_manager_reraises(tmp_path):
    (image,) = _images(1)
    with pytest.raises(RendererError):
        with PngWriter() as writer:
            writer.write(tmp_path / "nope" / "x.png", image)


def test_bad_images_fail_at_write(tmp_path):
    with PngWriter() as writer:
        with pytest.raises(RendererError, match="shape"):
            writer.write(tmp_path / "x.png", np.zeros((4, 4, 2), np.uint8))


def test_queue_is_bounded(tmp_path, monkeypatch):
    """With every worker stuck, write() blocks once max_pending images are queued."""
    import renderer.io.png_writer as module

    gate = threading.Event()
    in_flight, peak = [0], [0]
    lock = threading.Lock()

    def slow_save(path, image, compress_level=6):
        with lock:
            in_flight[0] += 1
            peak[0] = max(peak[0], in_flight[0])
        gate.wait(5)
        with lock:
            in_flight[0] -= 1
        return save_png(path, image, compress_level)

    monkeypatch.setattr(module, "save_png", slow_save)
    images = _images(6)
    writer = PngWriter(max_workers=1, max_pending=3)
    for i in range(3):
        writer.write(tmp_path / f"{i}.png", images[i])
    assert writer.pending == 3
    blocked = threading.Event()
    finished = threading.Event()

    def producer():
        blocked.set()
        writer.write(tmp_path / "3.png", images[3])
        finished.set()

    t = threading.Thread(target=producer)
    t.start()
    blocked.wait(5)
    time.sleep(0.2)
    assert not finished.is_set(), "write() should block while max_pending images are in flight"
    gate.set()
    t.join(5)
    assert finished.is_set()
    writer.close()
    assert writer.written == 4 and peak[0] == 1
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["0.png", "1.png", "2.png", "3.png"]


def test_arguments_are_checked():
    for kwargs in ({"max_workers": 0}, {"compress_level": 10}, {"compress_level": -1}, {"max_pending": 0}):
        with pytest.raises(ValueError):
            PngWriter(**kwargs)
