"""What makes the command line safe to run on scenes it did not write: the flags of
the read sandbox, the resource budgets and the time limit; what SIGTERM, SIGHUP and a
``--timeout`` do (see :func:`guarded` and :func:`terminations_raise`); and the output
folder of a scene's ``output`` line."""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import sys
import threading
from dataclasses import fields
from pathlib import Path

from ..errors import OutputError, SceneError
from ..io.files import check_relative_name
from ..scene.budgets import DEFAULT_BUDGETS, FLAGS, Budgets
from .arguments import positive_float

_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
_QUANTITY = re.compile(r"([0-9]+)([kKmMgGtT]?)(?:i?[bB])?")


class Expired(BaseException):
    """``--timeout`` ran out (a BaseException, like KeyboardInterrupt, so that no
    reader's ``except Exception`` or ``except OSError`` on the way, while a model
    loads, turns it into an error about a file); the command line reports it as a
    :class:`~renderer.errors.RenderTimeout`, with exit status 124."""


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived (a BaseException, like KeyboardInterrupt, so that
    nothing but the command line's last handler catches it)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def quantity(text: str) -> int:
    """A whole number, optionally with a K, M, G or T suffix (powers of 1024)."""
    m = _QUANTITY.fullmatch(text.strip(" \t"))
    if not m or int(m.group(1)) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1 (e.g. 500000 or 64M), got {text!r}")
    return int(m.group(1)) * _UNITS[m.group(2).lower()]


def add_untrusted_arguments(p: argparse.ArgumentParser, timeout: bool = True) -> None:
    """--sandbox, --asset-root, --timeout (unless ``timeout=False``: a server has no
    end to time) and the budget flags."""
    g = p.add_argument_group("untrusted input (see the README's \"Running on untrusted input\")")
    g.add_argument("--sandbox", action="store_true", default=None,
                   help="read only files inside the scene file's folder tree and the --asset-root folders; "
                        "batch, turntable, dataset: scene files only, no module:function factories (a jobs file's "
                        "scene files and outputs inside its folder) (also RENDERER_SANDBOX=1)")
    g.add_argument("--asset-root", action="append", default=[], metavar="DIR",
                   help="with --sandbox, another folder whose files the scene may read (repeatable)")
    if timeout:
        g.add_argument("--timeout", type=positive_float, metavar="SECONDS",
                       help="stop with an error after this many seconds (exit status 124)")
    for f in fields(Budgets):
        g.add_argument(FLAGS[f.name], type=quantity, default=None, metavar="N",
                       help=f"budget: {f.name.replace('_', ' ')[4:]} (default {getattr(DEFAULT_BUDGETS, f.name)}; "
                            "K, M, G suffixes allowed)")


def budgets_from(args) -> Budgets:
    chosen = {f.name: getattr(args, f.name) for f in fields(Budgets) if getattr(args, f.name, None) is not None}
    return Budgets(**chosen)


GRACE = 1.0  # seconds a time limit waits for Python to get control back before ending the process
REPEAT = 0.05  # seconds between the time limit's raises, until one ends the block


@contextlib.contextmanager
def guarded(timeout: float | None = None):
    """For the whole command: SIGTERM and SIGHUP end the process at once (their
    default action, unless they are ignored, as ``nohup`` ignores SIGHUP): nothing has
    a name on disk while a command reads and renders, and Python could not run a
    handler inside a long draw call anyway. ``timeout`` seconds in, SIGALRM raises
    :class:`Expired` (between draw calls; reported as :class:`RenderTimeout`); if a single call holds on for
    :data:`GRACE` seconds more, faulthandler's watchdog thread ends the process
    (status 1). The previous handlers come back after the block."""
    import faulthandler

    if threading.current_thread() is not threading.main_thread():  # signals are the main thread's
        yield
        return

    def expire(signum, frame):
        if isinstance(sys.exc_info()[1], Expired):  # one is on its way out (cleaning up): let it go
            return
        raise Expired(f"stopped after --timeout {timeout:g} seconds")

    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, signal.SIG_DFL)
    devnull = None
    if timeout is not None:
        previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, expire)
        # and again every REPEAT seconds until the block is left: an Expired raised inside
        # a finalizer or a callback is swallowed ("Exception ignored"), so it is raised
        # again; one that leaves the block disarms the timer (the finally below)
        signal.setitimer(signal.ITIMER_REAL, timeout, REPEAT)
        devnull = open(os.devnull, "w")
        faulthandler.dump_traceback_later(timeout + GRACE, exit=True, file=devnull)
    try:
        yield
    finally:
        if timeout is not None:
            signal.setitimer(signal.ITIMER_REAL, 0)
            faulthandler.cancel_dump_traceback_later()
            devnull.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def terminations_raise():
    """For a block that has temporary files on disk (writing the outputs): SIGTERM
    and SIGHUP raise :class:`Terminated`, so they are removed before the process ends."""

    def terminate(signum, frame):
        raise Terminated(signum)

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, terminate)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def scene_output(scene, out_dir) -> Path | None:
    """The scene's ``output`` name inside ``out_dir`` (a scene built in Python is
    held to the rule its file would be: relative, no ``..``)."""
    name = getattr(scene, "output", None)
    if not name:
        return None
    problem = check_relative_name(name)
    if problem is not None:
        origin = getattr(scene, "origins", {}).get("output")
        if origin is not None:
            raise SceneError(f"output: {problem}", *origin)
        raise OutputError(problem)
    return Path(out_dir) / name


@contextlib.contextmanager
def located(scene, key: str, applies: bool = True):
    """Errors raised in the block about what the scene's ``key`` line said (the
    image size: errors marked ``about_size``) are reported at that line."""
    try:
        yield
    except SceneError:
        raise
    except Exception as exc:
        origin = getattr(scene, "origins", {}).get(key)
        if not applies or origin is None or not getattr(exc, "about_size", False):
            raise
        raise SceneError(f"{key}: {exc}", *origin) from None
