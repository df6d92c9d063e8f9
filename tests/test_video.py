"""Videos: MP4 through imageio-ffmpeg and GIF through Pillow, streamed frame by
frame, written atomically; and ``renderer turntable --video``."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image, ImageSequence

from renderer import ArgumentError
from renderer.io.video import VideoError, VideoWriter
from test_batch import SCENES, run


def ramp(n, w, h):
    for i in range(n):
        frame = np.zeros((h, w, 3), np.uint8)
        frame[:, :, 0] = 14 * i
        frame[:, : w // 2, 1] = 200
        yield frame


def read_mp4(path):
    imageio = pytest.importorskip("imageio.v2")
    reader = imageio.get_reader(str(path), format="FFMPEG")
    try:
        return [np.asarray(f) for f in reader], reader.get_meta_data()
    finally:
        reader.close()


def test_mp4_has_the_frames_and_size_asked_for(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    path = tmp_path / "v.mp4"
    with VideoWriter(path, fps=12) as video:
        for frame in ramp(17, 98, 62):  # not multiples of 16: no resizing to macroblocks
            video.write(frame)
    frames, meta = read_mp4(path)
    assert len(frames) == 17 and frames[0].shape == (62, 98, 3)
    assert meta["fps"] == pytest.approx(12)
    for i, f in enumerate(frames):  # H.264 is lossy; the content is still there
        assert abs(float(f[:, :, 0].mean()) - 14 * i) < 4
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


def test_gif_has_the_frames_size_and_timing(tmp_path):
    path = tmp_path / "v.gif"
    with VideoWriter(path, fps=20) as video:
        for frame in ramp(9, 50, 30):
            video.write(frame)
    with Image.open(path) as im:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
        assert im.info["loop"] == 0 and im.info["duration"] == 50
    assert len(frames) == 9 and frames[0].shape == (30, 50, 3)
    for f, want in zip(frames, ramp(9, 50, 30)):
        assert np.abs(f.astype(int) - want).max() <= 2  # a few colours: exact up to the palette


def test_an_error_part_way_leaves_no_video(tmp_path):
    path = tmp_path / "v.gif"
    with pytest.raises(ArgumentError, match="every frame must be 50x30"):
        with VideoWriter(path) as video:
            video.write(np.zeros((30, 50, 3), np.uint8))
            video.write(np.zeros((31, 50, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []
    pytest.importorskip("imageio_ffmpeg")
    with pytest.raises(VideoError, match="even width and height"):
        with VideoWriter(tmp_path / "odd.mp4") as video:
            video.write(np.zeros((31, 50, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ArgumentError, match=".mp4 or .gif"):
        VideoWriter(tmp_path / "v.avi")


def test_turntable_writes_numbered_frames_and_an_mp4(gl_available, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    res = run("turntable", SCENES / "teapot_room.txt", "--frames", "10", "--size", "96x64", "--samples", "1",
              "--video", tmp_path / "tt.mp4", "--fps", "10", "--out-dir", tmp_path / "frames", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert "renderer turntable: 10 done" in res.stdout and "wrote" in res.stdout
    names = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert names == [f"frame_{i:04d}.png" for i in range(10)]
    frames, meta = read_mp4(tmp_path / "tt.mp4")
    assert len(frames) == 10 and frames[0].shape == (64, 96, 3)
    first = np.asarray(Image.open(tmp_path / "frames" / "frame_0000.png")).astype(float)
    assert np.abs(frames[0].astype(float) - first).mean() < 6  # the video shows the frames, in order
    assert np.abs(frames[5].astype(float) - first).mean() > np.abs(frames[0].astype(float) - first).mean()
    res = run("turntable", SCENES / "teapot_room.txt", "--frames", "4", "--size", "95x64", "--video",
              tmp_path / "odd.mp4", "--out-dir", tmp_path / "odd")
    assert res.returncode == 2 and "even width and height" in res.stderr
    assert not (tmp_path / "odd.mp4").exists()
    res = run("turntable", SCENES / "teapot_room.txt", "--frames", "4", "--size", "48x32", "--video",
              tmp_path / "tt.gif", "--out-dir", tmp_path / "g", "--quiet")
    assert res.returncode == 0, res.stderr
    with Image.open(tmp_path / "tt.gif") as im:
        assert im.n_frames == 4 and im.size == (48, 32)
