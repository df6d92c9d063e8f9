from __future__ import annotations

import os
import stat

import numpy as np
import pytest
from PIL import Image

from renderer.errors import RendererError
from renderer.io.images import depth_to_uint16, save_depth_png, save_png


def test_save_png_round_trips_and_leaves_no_temporary_file(tmp_path):
    img = np.random.default_rng(1).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    path = save_png(tmp_path / "a.png", img)
    assert np.array_equal(np.asarray(Image.open(path)), img)
    assert os.listdir(tmp_path) == ["a.png"]
    assert stat.S_IMODE(os.stat(path).st_mode) & 0o044  # readable by others, as a normal file


def test_float_images_are_clamped_and_rounded(tmp_path):
    path = save_png(tmp_path / "f.png", np.array([[[-1.0, 0.5, 2.0]]]))
    assert tuple(np.asarray(Image.open(path))[0, 0]) == (0, 128, 255)


def test_a_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.png"
    save_png(path, np.zeros((2, 2, 3), np.uint8))
    before = path.read_bytes()

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(Image.Image, "save", boom)
    with pytest.raises(KeyboardInterrupt):
        save_png(path, np.ones((2, 2, 3), np.uint8))
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["keep.png"]


def test_bad_images_are_refused(tmp_path):
    with pytest.raises(RendererError):
        save_png(tmp_path / "x.png", np.zeros((0, 4, 3), np.uint8))
    with pytest.raises(RendererError):
        save_png(tmp_path / "x.png", np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(RendererError, match="does not exist"):
        save_png(tmp_path / "nope" / "x.png", np.zeros((4, 4, 3), np.uint8))
    assert not (tmp_path / "x.png").exists()


def test_depth_png_is_16_bit_millimetres_with_0_for_background(tmp_path):
    depth = np.array([[1.0, np.inf], [2.5, 0.0004]], np.float32)
    q = depth_to_uint16(depth)
    assert q.tolist() == [[1000, 0], [2500, 1]]  # a drawn pixel never reads as "no data"
    path = save_depth_png(tmp_path / "d.png", depth)
    assert np.array_equal(np.asarray(Image.open(path)), q)
    with pytest.raises(RendererError, match="16 bits"):
        depth_to_uint16(np.array([[70.0]]))
