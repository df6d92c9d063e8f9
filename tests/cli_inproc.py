"""Run the command line in this process, through :func:`renderer.cli.main`, for the
tests that check what a command does, not what its process does (a fresh Python and a
fresh GL context for each command made them the slowest part of the suite).

Tests of the process itself (signals, memory, fork, the exit of the real process, the
``renderer`` console script, ``python -m renderer``) keep their subprocesses.

:func:`run_cli` gives what ``subprocess.run(..., capture_output=True, text=True)``
gives (``returncode``, ``stdout``, ``stderr``), and leaves the process as it found
it: the working directory, the environment, the signal handlers, the interval timer,
``sys.argv``, ``sys.path`` (and the factory modules imported from what the command
added to it), the warning filters. Warnings are written to the captured stderr, with
Python's default filters, as a fresh interpreter would write them (so a test that
wants one line of error still sees a stray warning)."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import warnings

_SIGNALS = [s for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGALRM, signal.SIGINT) if s is not None]


def _default_warning_filters():
    warnings.resetwarnings()
    warnings.simplefilter("default")
    for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
        warnings.filterwarnings("ignore", category=category)
    warnings.filterwarnings("default", category=DeprecationWarning, module="__main__")


class RanTooLong(BaseException):
    """The command ran past ``run_cli``'s ``limit`` (what a subprocess's timeout was)."""


def run_cli(*args, cwd=None, env=None, stdin: str | None = None, limit: float | None = None
            ) -> subprocess.CompletedProcess:
    """``renderer ARGS...`` in process: ``cwd`` is the working directory for the
    command, ``env`` variables are set (a value of None removes one) for it only.
    ``limit`` seconds in (where no other timer runs), :class:`RanTooLong` is raised: for
    a command that would block for good if the bug came back (a server that starts)."""
    from renderer.cli import main

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    old_cwd = os.getcwd()
    old_env = dict(os.environ)
    old_handlers = {s: signal.getsignal(s) for s in _SIGNALS}
    old_argv = sys.argv[:]
    old_stdin = sys.stdin
    old_path = sys.path[:]
    old_modules = set(sys.modules)
    timer_was_idle = signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)

    def showwarning(message, category, filename, lineno, file=None, line=None):
        err.write(warnings.formatwarning(message, category, filename, lineno, line))

    try:
        if cwd is not None:
            os.chdir(cwd)
        for k, v in (env or {}).items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = str(v)
        sys.argv = ["renderer", *argv]
        if stdin is not None:
            sys.stdin = io.StringIO(stdin)
        if limit is not None and timer_was_idle:
            def too_long(signum, frame):
                raise RanTooLong(f"renderer {' '.join(argv)}: still running after {limit:g} s")
            signal.signal(signal.SIGALRM, too_long)
            signal.setitimer(signal.ITIMER_REAL, limit)
        with warnings.catch_warnings():
            _default_warning_filters()
            warnings.showwarning = showwarning
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(argv)
                except SystemExit as exc:  # argparse's errors and --help
                    code = exc.code
                    if code is None:
                        code = 0
                    elif not isinstance(code, int):
                        print(code, file=sys.stderr)
                        code = 1
    finally:
        if timer_was_idle:
            signal.setitimer(signal.ITIMER_REAL, 0)
        for s, h in old_handlers.items():
            if h is not None:
                signal.signal(s, h)
        sys.argv = old_argv
        sys.stdin = old_stdin
        os.environ.clear()
        os.environ.update(old_env)
        os.chdir(old_cwd)
        # scene factories imported from the folders the command put on sys.path are
        # forgotten with them (the next test's module of the same name is its own);
        # never a module of a package imported before (renderer's own, imported lazily)
        added = [os.path.abspath(p) for p in sys.path if p not in old_path]
        for name in set(sys.modules) - old_modules:
            if name.partition(".")[0] in old_modules:
                continue
            file = getattr(sys.modules[name], "__file__", None) or ""
            if any(os.path.abspath(file).startswith(folder + os.sep) for folder in added):
                del sys.modules[name]
        sys.path[:] = old_path
    return subprocess.CompletedProcess(["renderer", *argv], code if code is not None else 0, out.getvalue(),
                                       err.getvalue())
