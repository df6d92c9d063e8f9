"""Progress of many frames: a tqdm bar (frames, frames/s, time left) on a terminal,
plain log lines every few seconds when the output is a file or a pipe (a CI log, a
cluster job's output), or nothing."""

from __future__ import annotations

import sys
import time

from ..errors import ArgumentError

MODES = ("auto", "bar", "log", "quiet")
LOG_INTERVAL = 10.0  # seconds between two log lines


class NoProgress:
    """Says nothing; :meth:`write` still prints (errors must be seen)."""

    def __init__(self, stream=None):
        self.stream = stream

    def update(self, n: int = 1) -> None:
        pass

    def write(self, text: str) -> None:
        print(text, file=self.stream or sys.stderr, flush=True)

    def close(self) -> None:
        pass


class LogProgress:
    """One line every ``interval`` seconds (and none for a batch that ends sooner):
    ``renderer: 40/100 frames (40 %), 3.1 frames/s, about 19 s left``. Frames
    counted in ``initial`` (already there) do not count towards the rate."""

    def __init__(self, total: int, initial: int = 0, stream=None, interval: float = LOG_INTERVAL,
                 prefix: str = "renderer"):
        self.total, self.n, self.initial = total, initial, initial
        self.stream = stream or sys.stderr
        self.interval = interval
        self.prefix = prefix
        self.start = self.last = time.monotonic()

    def line(self) -> str:
        elapsed = time.monotonic() - self.start
        rendered = self.n - self.initial
        rate = rendered / elapsed if elapsed > 0 else 0.0
        pct = 100.0 * self.n / self.total if self.total else 100.0
        text = f"{self.prefix}: {self.n}/{self.total} frames ({pct:.0f} %), {rate:.2f} frames/s"
        if rate > 0 and self.n < self.total:
            text += f", about {_duration((self.total - self.n) / rate)} left"
        return text

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.monotonic()
        if now - self.last >= self.interval and self.n < self.total:
            self.last = now
            print(self.line(), file=self.stream, flush=True)

    def write(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        pass


class BarProgress:
    """A tqdm bar on ``stream``; :meth:`write` prints above it."""

    def __init__(self, total: int, initial: int = 0, stream=None, desc: str | None = None):
        from tqdm import tqdm

        self._tqdm = tqdm
        self.stream = stream or sys.stderr
        self.bar = tqdm(total=total, initial=initial, unit="frame", desc=desc, file=self.stream,
                        dynamic_ncols=True, smoothing=0.1)

    def update(self, n: int = 1) -> None:
        self.bar.update(n)

    def write(self, text: str) -> None:
        self._tqdm.write(text, file=self.stream)

    def close(self) -> None:
        self.bar.close()


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def make_progress(progress, total: int, initial: int = 0, stream=None, desc: str | None = None):
    """A progress object from ``progress``: ``None``/``False``/``"quiet"`` (none),
    ``True``/``"auto"`` (a bar if ``stream``, default stderr, is a terminal and tqdm is
    installed, else log lines), ``"bar"``, ``"log"``, an object with ``update``,
    ``write`` and ``close`` (returned as it is), or a function of ``(total, initial)``
    that makes one."""
    if progress is None or progress is False or progress == "quiet":
        return NoProgress(stream)
    if progress is True:
        progress = "auto"
    if not isinstance(progress, str):
        if all(hasattr(progress, a) for a in ("update", "write", "close")):
            return progress
        if callable(progress):
            return progress(total, initial)
        raise ArgumentError(f"progress must be one of {', '.join(MODES)}, True/False, or a progress object, "
                            f"got {progress!r}")
    if progress not in MODES:
        raise ArgumentError(f"progress must be one of {', '.join(MODES)}, got {progress!r}")
    stream = stream or sys.stderr
    if progress == "auto":
        isatty = getattr(stream, "isatty", None)
        progress = "bar" if isatty is not None and isatty() else "log"
    if progress == "bar":
        try:
            return BarProgress(total, initial, stream, desc)
        except ImportError:
            pass
    return LogProgress(total, initial, stream)
