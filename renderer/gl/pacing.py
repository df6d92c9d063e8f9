"""Keeping the GPU close behind the draw calls, so that a render can be interrupted.

Python runs signal handlers (Ctrl-C, SIGTERM, a ``--timeout``'s alarm) only between
bytecodes. A driver queues draw calls and does their work later, all in one call
that Python cannot interrupt (at readback, on llvmpipe), so a frame of heavy draw
calls would ignore a signal until it is finished. :class:`DrawPacer` waits for the
GPU (``glFinish``) after every few draw calls, choosing how many so that each wait
covers about :data:`INTERVAL` seconds of work: a frame of many light draw calls
waits rarely (a few times a frame), a frame of heavy ones after each of them, and a
signal is handled within about one interval, or one draw call when a single call
takes longer.
"""

from __future__ import annotations

import time

INTERVAL = 0.2  # seconds of GPU work between waits
MAX_EVERY = 1 << 16  # draw calls between waits, at most: light frames need not wait at all


class DrawPacer:
    def __init__(self, ctx, interval: float = INTERVAL):
        self.ctx = ctx
        self.interval = interval
        self.every = 1  # draw calls between waits (adapted as frames are drawn)
        self._count = 0
        self._last = time.perf_counter()

    def start(self) -> None:
        """A frame begins (the GPU has nothing of ours queued that matters)."""
        self._count = 0
        self._last = time.perf_counter()

    def tick(self) -> None:
        """One draw call was issued."""
        self._count += 1
        if self._count < self.every:
            return
        self._count = 0
        self.ctx.finish()
        now = time.perf_counter()
        took, self._last = now - self._last, now
        # as many draw calls as took about one interval: a frame of light draws then
        # never waits before its readback (a wait mid-frame stops the CPU feeding the GPU)
        self.every = max(1, min(MAX_EVERY, int(self.every * self.interval / max(took, 1e-6))))
