"""Writing many PNG files while rendering goes on: :class:`PngWriter`.

PNG encoding (zlib) releases the GIL, so frames can be compressed and written on
worker threads while the next frame renders::

    with OffscreenRenderer(640, 480) as r, PngWriter(compress_level=6) as writer:
        for i, camera in enumerate(cameras):
            writer.write(f"frames/{i:04d}.png", r.render(scene, camera))
    # leaving the block waits for every file and re-raises the first error

Each file is written atomically by :func:`renderer.image_io.save_png`. The image is
not copied: do not modify an array after handing it to :meth:`PngWriter.write`
(:meth:`OffscreenRenderer.render` returns a fresh array every frame, so its results
can be passed as they are). At most ``max_pending`` images are queued or being
written at once; :meth:`write` blocks until one finishes when that many are, so
memory stays bounded however fast frames come.
"""

from __future__ import annotations

import threading
from concurrent.futures import Future, ThreadPoolExecutor

from ..errors import ArgumentError, RendererError
from .images import save_png, to_uint8

__all__ = ["PngWriter"]


class PngWriter:
    """Writes PNG files on ``max_workers`` threads (a context manager).

    ``compress_level`` is zlib's level, 0 (none, fastest) to 9 (smallest).
    ``max_pending`` bounds the images queued or in progress (default twice
    ``max_workers``). The first error a write raised is re-raised by the next
    :meth:`write` and by :meth:`close`; the files queued after it are still
    attempted, and no later call reports any other error.
    """

    def __init__(self, max_workers: int = 2, compress_level: int = 6, max_pending: int | None = None):
        if isinstance(max_workers, bool) or not isinstance(max_workers, int) or max_workers < 1:
            raise ArgumentError(f"max_workers must be an integer >= 1, got {max_workers!r}")
        if isinstance(compress_level, bool) or not isinstance(compress_level, int) or not 0 <= compress_level <= 9:
            raise ArgumentError(f"compress_level must be an integer from 0 to 9, got {compress_level!r}")
        if max_pending is None:
            max_pending = 2 * max_workers
        if isinstance(max_pending, bool) or not isinstance(max_pending, int) or max_pending < 1:
            raise ArgumentError(f"max_pending must be an integer >= 1, got {max_pending!r}")
        self.max_workers = max_workers
        self.compress_level = compress_level
        self.max_pending = max_pending
        self._slots = threading.BoundedSemaphore(max_pending)
        self._lock = threading.Lock()
        self._pending: set[Future] = set()
        self._error: BaseException | None = None
        self._error_reported = False
        self._closed = False
        self.written = 0
        self._executor = ThreadPoolExecutor(max_workers=max_workers, thread_name_prefix="png-writer")

    # --------------------------------------------------------------------------------
    @property
    def pending(self) -> int:
        """How many images are queued or being written now."""
        with self._lock:
            return len(self._pending)

    def write(self, path, image) -> Future:
        """Queue ``image`` (as :func:`~renderer.image_io.save_png` takes it) to be
        written to ``path``; blocks while ``max_pending`` images are in flight.
        Returns the write's future (its result is the path written)."""
        if self._closed:
            raise RendererError("this PngWriter is closed")
        self._raise_first_error()
        image = to_uint8(image)  # checks the shape now; a uint8 array is passed on as it is
        self._slots.acquire()
        try:
            future = self._executor.submit(save_png, path, image, self.compress_level)
        except BaseException:
            self._slots.release()
            raise
        with self._lock:
            self._pending.add(future)
        future.add_done_callback(self._done)
        return future

    def _done(self, future: Future) -> None:
        with self._lock:
            self._pending.discard(future)
            if future.cancelled():
                pass
            elif future.exception() is not None:
                if self._error is None:
                    self._error = future.exception()
            else:
                self.written += 1
        self._slots.release()

    def _raise_first_error(self) -> None:
        with self._lock:
            error = self._error if not self._error_reported else None
            if error is not None:
                self._error_reported = True
        if error is not None:
            raise error

    def wait(self) -> None:
        """Wait for every queued image; re-raise the first error not yet reported."""
        with self._lock:
            pending = list(self._pending)
        for future in pending:
            try:
                future.result()
            except BaseException:
                pass  # recorded by _done; raised below, first one first
        self._raise_first_error()

    def close(self) -> None:
        """Wait for every queued image, stop the threads, and re-raise the first
        error (if :meth:`write` has not already raised it). Safe to call twice."""
        if not self._closed:
            self._closed = True
            self._executor.shutdown(wait=True)
        self._raise_first_error()

    def __enter__(self) -> "PngWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            # An error in the with-block wins; still finish the files already queued.
            try:
                self.close()
            except BaseException:
                pass

    def __repr__(self) -> str:
        state = "closed" if self._closed else f"pending={self.pending}"
        return f"<PngWriter workers={self.max_workers} level={self.compress_level} {state}>"
