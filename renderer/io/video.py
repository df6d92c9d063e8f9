"""Writing frames to a video, one frame at a time (nothing but the frame in hand is
held in memory): MP4 (H.264) through the ffmpeg that imageio-ffmpeg ships, GIF
through Pillow. Written to a temporary file beside the target and renamed when the
last frame is in, so an error or an interrupt never leaves a truncated video::

    with VideoWriter("turntable.mp4", fps=30) as video:
        for frame in frames:       # (H, W, 3|4) uint8, top row first
            video.write(frame)
"""

from __future__ import annotations

import io
import os
import struct
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, RendererError
from .images import to_uint8

FORMATS = (".mp4", ".gif")


class VideoError(RendererError):
    """A video that cannot be written (a missing encoder, an impossible size)."""


MIN_FPS = 100.0 / 65535  # a GIF's longest frame time: 655.35 s
MAX_FPS = 1000.0


def check_video(path, fps) -> tuple[Path, float]:
    """Check, before any frame is rendered, that a video can be written at ``path``
    at ``fps``: an ``.mp4`` or ``.gif`` name, a frame rate from :data:`MIN_FPS` to
    :data:`MAX_FPS` (a GIF counts frame times in hundredths of a second, in 16
    bits), and a target that is a regular file or absent in an existing, writable
    folder (:func:`renderer.io.files.check_target`). Returns the path and the rate."""
    from .files import check_target

    path = Path(os.fsdecode(os.fspath(path)))
    if path.suffix.lower() not in FORMATS:
        raise ArgumentError(f"a video must be .mp4 or .gif, got {path.name!r}")
    try:
        rate = float(fps)
    except (TypeError, ValueError):
        raise ArgumentError(f"fps must be a positive number, got {fps!r}") from None
    if not (MIN_FPS <= rate <= MAX_FPS):
        raise ArgumentError(f"fps must be from {MIN_FPS:.4g} to {MAX_FPS:g} frames per second, got {fps!r}")
    check_target(path, "video")
    return path, rate


class VideoWriter:
    """Streams frames into ``path`` (``.mp4`` or ``.gif``, by its extension) at
    ``fps`` frames per second. Every frame must have the size of the first.

    MP4: H.264 in yuv420p (what every player reads), ``quality`` 1-10 (imageio-ffmpeg's
    scale, default 8), exactly the frames' size (which must be even: 4:2:0 chroma
    halves it). Needs ``pip install 'cse167-renderer[video]'`` (imageio-ffmpeg).
    GIF: each frame's own 256-colour palette (Pillow's median cut), looping forever
    (``loop=0``); the frame time is rounded to GIF's hundredths of a second.
    """

    def __init__(self, path, fps: float = 30.0, quality: float = 8.0, loop: int = 0):
        self.path, self.fps = check_video(path, fps)
        self.format = self.path.suffix.lower()
        if not 1 <= float(quality) <= 10:
            raise ArgumentError(f"quality must be from 1 to 10, got {quality!r}")
        self.quality = float(quality)
        self.loop = int(loop)
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if self.format == ".mp4":
            _imageio_ffmpeg()  # fail before any frame is rendered
        # a name that the next write to this folder removes if this process is killed
        from .files import temporary_name

        tmp = temporary_name(folder)
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o600))
        self._tmp = Path(tmp)
        self._size: tuple[int, int] | None = None
        self._encoder = None
        self.frames = 0
        self._closed = False

    # ---------------------------------------------------------------------------------
    def write(self, frame) -> None:
        """Append one frame: (H, W), (H, W, 3|4) uint8 or float in [0, 1], top row first
        (alpha is dropped)."""
        if self._closed:
            raise RendererError("this VideoWriter is closed")
        a = to_uint8(frame)
        if a.ndim == 2:
            a = np.repeat(a[:, :, None], 3, axis=2)
        a = np.ascontiguousarray(a[:, :, :3])
        size = (a.shape[1], a.shape[0])
        if self._size is None:
            self._start(size)
        elif size != self._size:
            raise ArgumentError(f"every frame must be {self._size[0]}x{self._size[1]}, got {size[0]}x{size[1]}")
        try:
            self._encoder.write(a)
        except (OSError, RuntimeError, ValueError) as exc:  # the encoder (ffmpeg) failed
            raise VideoError(f"cannot write {self.path}: the encoder failed ({exc})") from None
        self.frames += 1

    def _start(self, size) -> None:
        self._size = size
        if self.format == ".mp4":
            if size[0] % 2 or size[1] % 2:
                raise VideoError(f"an MP4 (H.264, yuv420p) needs an even width and height, got {size[0]}x{size[1]}; "
                                 "render at an even size, or write a GIF")
            self._encoder = _Mp4Encoder(self._tmp, size, self.fps, self.quality)
        else:
            self._encoder = _GifEncoder(self._tmp, size, self.fps, self.loop)

    def close(self) -> Path:
        """Finish the file and move it into place; returns its path."""
        if self._closed:
            return self.path
        self._closed = True
        try:
            if self._encoder is None:
                raise RendererError(f"no frames were written to {self.path}")
            try:
                self._encoder.close()
            except (OSError, RuntimeError, ValueError) as exc:
                raise VideoError(f"cannot write {self.path}: the encoder failed ({exc})") from None
            written = self._tmp.stat().st_size
            if written == 0:
                raise VideoError(f"the encoder wrote nothing to {self.path} (at {self.fps:g} fps)")
            os.chmod(self._tmp, 0o666 & ~_umask())
            os.replace(self._tmp, self.path)
        except BaseException:
            self.abort()
            raise
        return self.path

    def abort(self) -> None:
        """Stop and remove the partial file (the target is left as it was)."""
        self._closed = True
        if self._encoder is not None:
            try:
                self._encoder.abort()
            except Exception:
                pass
        try:
            self._tmp.unlink()
        except FileNotFoundError:
            pass

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _imageio_ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoError("writing MP4 needs imageio-ffmpeg: pip install 'cse167-renderer[video]' "
                         "(or write a .gif, which needs only Pillow)") from None
    return imageio_ffmpeg


class _Mp4Encoder:
    def __init__(self, path: Path, size, fps: float, quality: float):
        from fractions import Fraction

        iff = _imageio_ffmpeg()
        self._gen = iff.write_frames(str(path), size, pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
                                     fps=Fraction(fps).limit_denominator(1001), quality=quality,
                                     codec="libx264", macro_block_size=1, ffmpeg_log_level="error",
                                     output_params=["-f", "mp4"])
        self._gen.send(None)

    def write(self, rgb: np.ndarray) -> None:
        self._gen.send(rgb)

    def close(self) -> None:
        self._gen.close()

    def abort(self) -> None:
        self._gen.close()


class _GifEncoder:
    """A GIF89a written frame by frame: Pillow quantizes and LZW-encodes each frame
    (as a one-frame GIF); its colour table becomes the frame's local table here."""

    def __init__(self, path: Path, size, fps: float, loop: int):
        self._f = open(path, "wb")
        self._delay = max(1, round(100.0 / fps))  # hundredths of a second
        w, h = size
        self._f.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0, 0, 0))  # no global colour table
        self._f.write(b"\x21\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", loop) + b"\x00")

    def write(self, rgb: np.ndarray) -> None:
        from PIL import Image

        img = Image.fromarray(rgb, "RGB").quantize(256)
        buf = io.BytesIO()
        img.save(buf, format="GIF")
        table, descriptor, data = _split_gif(buf.getvalue())
        gce = b"\x21\xf9\x04" + struct.pack("<BHB", 1 << 2, self._delay, 0) + b"\x00"  # dispose: keep
        left, top, w, h, _ = struct.unpack("<HHHHB", descriptor)
        bits = max(1, (len(table) // 3).bit_length() - 1)  # the table holds 2**bits colours
        flags = 0x80 | (bits - 1)
        self._f.write(gce + b"\x2c" + struct.pack("<HHHHB", left, top, w, h, flags) + table + data)

    def close(self) -> None:
        self._f.write(b"\x3b")
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()

    def abort(self) -> None:
        self._f.close()


def _split_gif(gif: bytes) -> tuple[bytes, bytes, bytes]:
    """A one-frame GIF's colour table, image descriptor (9 bytes) and image data (the
    LZW code size and the data sub-blocks, with their terminator)."""
    flags = gif[10]
    pos = 13
    table = b""
    if flags & 0x80:
        n = 3 * (2 ** ((flags & 7) + 1))
        table = gif[pos:pos + n]
        pos += n
    while pos < len(gif):
        tag = gif[pos]
        if tag == 0x21:  # an extension: skip its sub-blocks
            pos += 2
            while gif[pos]:
                pos += gif[pos] + 1
            pos += 1
        elif tag == 0x2C:
            descriptor = gif[pos + 1:pos + 10]
            pos += 10
            if descriptor[8] & 0x80:  # a local table of its own
                n = 3 * (2 ** ((descriptor[8] & 7) + 1))
                table = gif[pos:pos + n]
                pos += n
            start = pos
            pos += 1  # LZW minimum code size
            while gif[pos]:
                pos += gif[pos] + 1
            pos += 1
            if not table:
                raise VideoError("Pillow wrote a GIF frame without a colour table")
            return table, descriptor, gif[start:pos]
        else:
            break
    raise VideoError("Pillow wrote a GIF without an image")
