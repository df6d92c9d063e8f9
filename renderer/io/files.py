"""Reading and writing files safely, for scenes the renderer did not write.

Reads (:func:`read_bytes`, :func:`open_regular`): only regular files, of bounded
size; a FIFO, a device or a directory is refused with its own message before it is
opened. A file is opened once (with ``O_NONBLOCK``, so a file swapped for a FIFO in
between cannot block the process) and the opened file is checked (``fstat``, and its
real path from the descriptor) and read from that descriptor, so nothing swapped in
after a check is read. A :class:`ReadPolicy` with ``roots`` confines reads to those
folder trees: a path outside them (lexically, or once symbolic links are resolved)
is refused with one message that does not say whether the file exists, because the
check happens before the file system is asked anything about it; the opened file's
real path is checked again.

Writes (:func:`check_output`, :func:`write_outputs`): every target is checked before
anything is rendered (a regular file or absent; its folder an existing, writable
folder; its name not too long; its extension an image format Pillow writes, and
able to store the image's mode), then all of them are encoded and synced, and only
then put in place, so either every output is written or none is.

The temporary-file scheme: on Linux each output is written to an unnamed
``O_TMPFILE`` inode in the target's folder, which has no name while it is being
written (SIGKILL, a crash or a full disk leave nothing behind: the kernel frees it).
It is put in place with ``linkat`` (through ``/proc/self/fd``) straight onto the
target's name when the target does not exist, or onto a short temporary name
``.renderer-tmp-PID-XXXXXXXX`` that is renamed over the target at once. Where
``O_TMPFILE`` is missing (another OS, a file system without it) the data goes to
such a named temporary file from the start. Either way, SIGTERM, SIGHUP and Ctrl-C
(turned into exceptions by the command line while it writes) remove the temporary
name, and every
write first deletes the temporary names in the target's folder that belong to
processes no longer running, so after a SIGKILL none survives the next write.
"""

from __future__ import annotations

import errno
import io
import os
import re
import secrets
import stat
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from ..errors import FileAccessError, OutputError

TEMP_PREFIX = ".renderer-tmp-"
_TEMP_NAME = re.compile(r"\.renderer-tmp-(\d+)-[0-9a-f]{8}")
_CHUNK = 1 << 20


# ------------------------------------------------------------------------------------
# reads


def kind_of(mode: int) -> str:
    """What a file of this ``st_mode`` is, in words (for messages)."""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


@dataclass(frozen=True)
class ReadPolicy:
    """Where files may be read from: ``roots`` (folders; their whole trees), or
    anywhere when ``roots`` is None."""

    roots: tuple[str, ...] | None = None

    @classmethod
    def confined(cls, folders: Iterable) -> "ReadPolicy":
        """A policy that allows only the trees of ``folders`` (each kept both as
        given, made absolute, and with its symbolic links resolved)."""
        roots = []
        for folder in folders:
            name = os.fsdecode(os.fspath(folder))
            roots += [os.path.normpath(os.path.abspath(name)), os.path.realpath(name)]
        return cls(tuple(dict.fromkeys(roots)))

    @property
    def sandboxed(self) -> bool:
        return self.roots is not None

    def check(self, path, what: str = "file") -> Path:
        """``path`` made absolute, or :class:`FileAccessError` if it lies outside the
        roots. Decided from the path itself first and from its resolved symbolic links
        second, with the same message, so the answer never tells whether a file
        outside exists."""
        name = os.fsdecode(os.fspath(path))
        lexical = os.path.normpath(os.path.abspath(name))
        if self.roots is None:
            return Path(lexical)
        if _inside(lexical, self.roots) and _inside(os.path.realpath(lexical), self.roots):
            return Path(lexical)
        raise _refusal(what, name, OUTSIDE)


def _inside(path: str, roots) -> bool:
    for root in roots:
        if path == root or path.startswith(root.rstrip(os.sep) + os.sep):
            return True
    return False


def _refusal(what: str, name: str, problem: str) -> FileAccessError:
    """``"<what> <name> <problem>"`` (``"<what> not found: <name>"``), with
    ``problem`` (the message without the file) kept as the error's ``problem``."""
    exc = FileAccessError(f"{what} not found: {name}" if problem == "not found" else f"{what} {name} {problem}")
    exc.problem = problem
    return exc


def open_regular(path, what: str = "file", max_bytes: int | None = None, policy: ReadPolicy | None = None,
                 hint: str = "") -> int:
    """A read-only descriptor of the regular file at ``path`` (the caller closes it),
    after every check :func:`read_bytes` makes. The file is opened once and the
    opened file is what is checked: it is opened with ``O_NONBLOCK`` (a FIFO swapped
    in cannot block), ``fstat`` says it is a regular file of at most ``max_bytes``,
    and under a sandboxed ``policy`` its real path (where the descriptor points, not
    the name it was opened by) must lie inside the roots, so a symbolic link flipped
    between the check and the open reads nothing outside. Before it is opened the
    name is checked against the roots (lexically and with its links resolved), so
    the refusal of a file outside never says whether it exists, and ``stat`` refuses
    a FIFO, device or directory without opening it."""
    name = os.fsdecode(os.fspath(path))
    confined = policy is not None and policy.sandboxed
    if confined:
        try:
            policy.check(name, what)
        except FileAccessError:
            raise _refusal(what, name, OUTSIDE) from None
    try:
        st = os.stat(name)
    except FileNotFoundError:
        raise _refusal(what, name, "not found") from None
    except OSError as exc:
        raise _refusal(what, name, f"cannot be read ({exc.strerror or exc})") from None
    _check_regular(st, what, name, max_bytes, hint)
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise _refusal(what, name, OUTSIDE if confined else "not found") from None
    except OSError as exc:
        raise _refusal(what, name, f"cannot be read ({exc.strerror or exc})") from None
    try:
        _check_regular(os.fstat(fd), what, name, max_bytes, hint)  # the file opened is the one checked
        if confined and not _inside(opened_path(fd, name), policy.roots):
            raise _refusal(what, name, OUTSIDE)
    except BaseException:
        os.close(fd)
        raise
    return fd


def opened_path(fd: int, name: str) -> str:
    """The real path of the file open on ``fd``: where ``/proc/self/fd`` says it
    points, else (no ``/proc``) ``name`` with its links resolved, if that is the same
    file (device and inode) as the descriptor's, else an empty string (inside no
    folder)."""
    try:
        target = os.readlink(f"/proc/self/fd/{fd}")
        if target.startswith(os.sep):
            return target
    except OSError:
        pass
    real = os.path.realpath(name)
    try:
        a, b = os.fstat(fd), os.stat(real)
    except OSError:
        return ""
    return real if (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino) else ""


def read_fd(fd: int, what: str, name: str, max_bytes: int | None = None, hint: str = "") -> bytes:
    """The rest of the content of descriptor ``fd`` (opened by :func:`open_regular`),
    refused if it grows over ``max_bytes`` while it is read."""
    chunks, total = [], 0
    try:
        while True:
            chunk = os.read(fd, _CHUNK)
            if not chunk:
                break
            total += len(chunk)
            if max_bytes is not None and total > max_bytes:  # it grew after the check
                raise _refusal(what, name, _too_large(total, max_bytes, hint))
            chunks.append(chunk)
    except OSError as exc:
        if isinstance(exc, FileAccessError):
            raise
        raise _refusal(what, name, f"cannot be read ({exc.strerror or exc})") from None
    return b"".join(chunks)


def read_bytes(path, what: str = "file", max_bytes: int | None = None, policy: ReadPolicy | None = None,
               hint: str = "") -> bytes:
    """The whole content of a regular file of at most ``max_bytes`` bytes, opened
    once and read from that descriptor (:func:`open_regular`).

    Raises :class:`FileAccessError` (``"<what> <path> <problem>"``, or ``"<what> not
    found: <path>"``; ``.problem`` is the message without the path) for a path outside ``policy``'s roots, a missing file, a
    directory, FIFO, device or socket, a file over ``max_bytes`` (``hint`` says how
    to raise the limit) and any OS error."""
    name = os.fsdecode(os.fspath(path))
    fd = open_regular(name, what, max_bytes, policy, hint)
    try:
        return read_fd(fd, what, name, max_bytes, hint)
    finally:
        os.close(fd)


def open_file(path, what: str = "file", max_bytes: int | None = None, policy: ReadPolicy | None = None,
              hint: str = ""):
    """:func:`open_regular` as a binary file object (seekable, for readers that only
    want a header)."""
    return os.fdopen(open_regular(path, what, max_bytes, policy, hint), "rb")


OUTSIDE = "is outside the folders this scene may read (the scene's own folder and the --asset-root folders)"


def _check_regular(st: os.stat_result, what: str, name: str, max_bytes: int | None, hint: str) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise _refusal(what, name, f"is {kind_of(st.st_mode)}, not a regular file")
    if max_bytes is not None and st.st_size > max_bytes:
        raise _refusal(what, name, _too_large(st.st_size, max_bytes, hint))


def _too_large(size: int, limit: int, hint: str) -> str:
    return f"is {size} bytes or more, over the limit of {limit} bytes" + (f"; {hint}" if hint else "")


# ------------------------------------------------------------------------------------
# output names from scene files


def check_relative_name(name: str) -> str | None:
    """Why ``name`` (a scene file's ``output``) cannot name a file in the output
    folder, or None if it can: it must be relative, without ``..``, not empty."""
    if not name or name in (".", "./"):
        return "the output name is empty"
    if os.path.isabs(name) or name.startswith("~"):
        return f"the output name {name!r} must be relative to the output folder, not absolute"
    if ".." in Path(name).parts:
        return f"the output name {name!r} must not contain '..' (it names a file in the output folder)"
    if name.endswith(("/", os.sep)):
        return f"the output name {name!r} names a folder, not a file"
    return None


# ------------------------------------------------------------------------------------
# writes


@dataclass(frozen=True)
class OutputTarget:
    """A checked output: where (``path``) and in which Pillow ``format``; ``root``, if
    not None, the folder (its real path) it must be written inside: checked when the
    target is checked, and again on the folder opened to write it."""

    path: Path
    format: str
    what: str = "output"
    root: str | None = None


def image_format(path, what: str = "output", formats: tuple[str, ...] | None = None) -> str:
    """The Pillow format that ``path``'s extension names, if Pillow can write it
    (and it is one of ``formats``, when given); else :class:`OutputError`."""
    from PIL import Image

    ext = Path(path).suffix.lower()
    Image.init()
    fmt = Image.registered_extensions().get(ext)
    if fmt is None or fmt not in Image.SAVE or (formats is not None and fmt not in formats):
        allowed = (", ".join(f.lower() for f in formats) if formats is not None
                   else ".png, .jpg, .tif, .bmp, .webp or another format Pillow writes")
        shown = f"extension {ext!r} is not an image format this can write" if ext else \
            "it has no extension to tell the image format"
        if fmt is not None and fmt in Image.SAVE:
            shown = f"the {fmt} format of {ext!r} cannot hold it"
        if ext == ".exr" and fmt is None:
            shown += " (no EXR encoder here: float outputs such as depth go to .npy, exactly)"
        raise OutputError(f"cannot write {what} {path}: {shown} (use {allowed})")
    return fmt


def check_output(path, what: str = "output", mode: str = "RGB", formats: tuple[str, ...] | None = None,
                 root=None) -> OutputTarget:
    """Check that ``path`` can receive an image of Pillow ``mode``, before anything
    is rendered: the format its extension names can store ``mode``, and
    :func:`check_target` (inside ``root``, when given)."""
    from PIL import Image

    path = Path(os.fsdecode(os.fspath(path)))
    if not path.name or str(path).endswith(os.sep):
        raise OutputError(f"cannot write {what} {path}: it names a folder, not a file")
    fmt = image_format(path, what, formats)
    try:
        Image.new(mode, (1, 1)).save(io.BytesIO(), format=fmt)
    except (OSError, ValueError, KeyError) as exc:
        raise OutputError(f"cannot write {what} {path}: the {fmt} format cannot store this image ({exc})") from None
    check_target(path, what, root)
    return OutputTarget(path, fmt, what, confined_root(root))


def confined_root(root) -> str | None:
    """The real path of an output ``root`` folder (None stays None)."""
    return None if root is None else os.path.realpath(os.fsdecode(os.fspath(root)))


def outside_root(what: str, path, root: str) -> OutputError:
    return OutputError(f"cannot write {what} {path}: it is outside the output folder {root} (a symbolic link "
                       "leads out of it); name a file inside it")


def check_target(path, what: str = "output", root=None) -> Path:
    """Check that a file can be written at ``path`` (any format): it is a regular
    file (or a symbolic link to one) or absent, never a directory, device, FIFO or
    socket; its folder exists and is writable; its name is not too long. With
    ``root``, its folder, once symbolic links are resolved, must be ``root`` or
    inside it (a name from a scene file names a file in the output folder, and a
    link in that folder does not take it elsewhere)."""
    path = Path(os.fsdecode(os.fspath(path)))
    if not path.name or str(path).endswith(os.sep):
        raise OutputError(f"cannot write {what} {path}: it names a folder, not a file")
    folder = path.parent
    if root is not None and not _inside(os.path.realpath(folder), (confined_root(root),)):
        raise outside_root(what, path, confined_root(root))
    try:
        fst = os.stat(folder)
    except FileNotFoundError:
        raise OutputError(f"cannot write {what} {path}: folder {folder} does not exist") from None
    except OSError as exc:
        raise OutputError(f"cannot write {what} {path}: {exc.strerror or exc}") from None
    if not stat.S_ISDIR(fst.st_mode):
        raise OutputError(f"cannot write {what} {path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {what} {path}: folder {folder} is not writable")
    try:
        name_max = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    if len(os.fsencode(path.name)) > name_max:
        raise OutputError(f"cannot write {what} {path}: the name is longer than this file system allows "
                          f"({name_max} bytes)")
    try:
        st = os.stat(path)  # follows a symbolic link: what it points to is what matters
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {what} {path}: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        link = " (through a symbolic link)" if path.is_symlink() else ""
        raise OutputError(f"cannot write {what} {path}: it is {kind_of(st.st_mode)}{link}, not a regular file")
    return path


def check_distinct(targets: Iterable[OutputTarget]) -> None:
    """Refuse two outputs that name the same file (one would overwrite the other)."""
    seen: dict[str, OutputTarget] = {}
    for t in targets:
        key = os.path.realpath(t.path)
        if key in seen:
            raise OutputError(f"the {t.what} and the {seen[key].what} are the same file ({t.path}); "
                              "give them different names")
        seen[key] = t


class _Staged:
    """An output written and synced but not yet in place. Its folder is opened once
    (and, for a target with a ``root``, the opened folder's real path is checked to
    be inside it); the temporary file, the link and the rename all go through that
    descriptor, so the folder written is the folder checked."""

    def __init__(self, target: OutputTarget):
        self.target = target
        self.folder = str(target.path.parent) or "."
        self.name = target.path.name
        self.fd: int | None = None
        self.dir_fd: int | None = None
        self.temp: str | None = None  # a named temporary file (its name in the folder), when there is one
        self.dir_fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        try:
            self._open(target)
        except BaseException:
            self.discard()
            raise

    def _open(self, target: OutputTarget) -> None:
        if target.root is not None and not _inside(opened_path(self.dir_fd, self.folder), (target.root,)):
            raise outside_root(target.what, target.path, target.root)
        try:
            if not os.path.isdir("/proc/self/fd"):  # linkat needs it to name the file
                raise OSError(errno.EOPNOTSUPP, "no /proc/self/fd")
            self.fd = os.open(".", os.O_TMPFILE | os.O_WRONLY | os.O_CLOEXEC, 0o666, dir_fd=self.dir_fd)
        except (AttributeError, OSError):  # no O_TMPFILE here: a named temporary file
            self.temp = _temp_name("")
            self.fd = os.open(self.temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666,
                              dir_fd=self.dir_fd)

    def write(self, encode: Callable) -> None:
        with os.fdopen(self.fd, "wb", closefd=False) as f:
            encode(f)
            f.flush()
        if _sync_each():
            os.fsync(self.fd)

    def commit(self) -> None:
        if self.temp is None:
            # linkat(AT_SYMLINK_FOLLOW) of the unnamed file; os.link uses linkat (and
            # not link, which would link the /proc symbolic link itself) only when given
            # a folder descriptor.
            source = f"/proc/self/fd/{self.fd}"
            try:
                os.link(source, self.name, dst_dir_fd=self.dir_fd, follow_symlinks=True)
                return  # no file was there: straight onto the name
            except FileExistsError:
                pass
            self.temp = _temp_name("")
            os.link(source, self.temp, dst_dir_fd=self.dir_fd, follow_symlinks=True)
        os.replace(self.temp, self.name, src_dir_fd=self.dir_fd, dst_dir_fd=self.dir_fd)
        self.temp = None

    def discard(self) -> None:
        if self.temp is not None:
            try:
                os.unlink(self.temp, dir_fd=self.dir_fd)
            except OSError:
                pass
            self.temp = None
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        if self.dir_fd is not None:
            os.close(self.dir_fd)
            self.dir_fd = None


_SYNC = threading.local()


def _sync_each() -> bool:
    return getattr(_SYNC, "each", True)


@contextmanager
def deferred_sync():
    """In this block (in this thread), :func:`write_outputs` does not ``fsync`` each
    file before putting it in place; the caller makes the files durable once, with
    :func:`sync_files`, when a batch of them is written (one ``fsync`` a file and one
    a folder, instead of a journal commit a file). A crash before then can leave a
    file that was put in place without its data (empty or truncated, on some file
    systems): callers check what they resume from (a batch's frames are read whole
    before they are skipped)."""
    before = _sync_each()
    _SYNC.each = False
    try:
        yield
    finally:
        _SYNC.each = before


#: From this many files on, :func:`sync_files` makes them durable with one sync(2) of
#: every file system (Linux waits for it to finish) instead of an fsync a file and a
#: folder: 200 PNGs took 0.5-0.67 s of fsyncs here, one sync 6-22 ms.
SYNC_ALL_FILES = 16


def sync_files(paths: Iterable) -> int:
    """Make the files of ``paths`` durable, and the renames that put them in place:
    ``fsync`` each file once, then each of their folders once; or, for
    :data:`SYNC_ALL_FILES` files or more, one ``os.sync()`` (which flushes other
    processes' writes too, so its cost is theirs as well). Files gone since are
    skipped. Returns how many files there were."""
    paths = list(dict.fromkeys(os.fsdecode(os.fspath(p)) for p in paths))
    if len(paths) >= SYNC_ALL_FILES:
        existing = sum(os.path.isfile(p) for p in paths)
        os.sync()
        return existing
    synced, folders = 0, {}
    for path in paths:
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            if stat.S_ISREG(os.fstat(fd).st_mode):
                os.fsync(fd)
                synced += 1
        except OSError:
            pass
        finally:
            os.close(fd)
        folders[os.path.dirname(os.path.abspath(path))] = None
    for folder in folders:
        try:
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)
    return synced


def _temp_name(folder: str) -> str:
    return os.path.join(folder, f"{TEMP_PREFIX}{os.getpid()}-{secrets.token_hex(4)}")


def temporary_name(folder) -> str:
    """A new name for a temporary file in ``folder`` that this process writes by
    name (for writers that need one: a video encoder), of the form that
    :func:`clean_stale_temporaries` removes once the process is gone; the stale
    ones of ``folder`` are removed first."""
    folder = os.fsdecode(os.fspath(folder))
    clean_stale_temporaries(folder)
    return _temp_name(folder)


def clean_stale_temporaries(folder) -> int:
    """Delete the temporary files of earlier runs in ``folder`` whose process is no
    longer running (left by a SIGKILL); returns how many."""
    removed = 0
    try:
        names = os.listdir(folder)
    except OSError:
        return 0
    for name in names:
        m = _TEMP_NAME.fullmatch(name)
        if m is None or int(m.group(1)) == os.getpid() or _running(int(m.group(1))):
            continue
        try:
            os.unlink(os.path.join(folder, name))
            removed += 1
        except OSError:
            pass
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # someone else's process
        return True
    return True


def write_outputs(items: Iterable[tuple[OutputTarget, Callable]]) -> list[Path]:
    """Write every ``(target, encode)`` (``encode(file)`` writes the bytes), all or
    none: each is encoded and synced (unless in a :func:`deferred_sync` block) into a
    temporary file first, and only when all
    of them are does any replace its target. Errors (a full disk, a folder made
    read-only since the check) are :class:`OutputError` s naming the file."""
    items = list(items)
    staged: list[_Staged] = []
    try:
        for folder in {str(t.path.parent) or "." for t, _ in items}:
            clean_stale_temporaries(folder)
        for target, encode in items:
            try:
                s = _Staged(target)
                staged.append(s)
                s.write(encode)
            except OSError as exc:
                raise _write_error(target, exc) from None
        for s in staged:
            try:
                s.commit()
            except OSError as exc:
                raise _write_error(s.target, exc) from None
    finally:
        for s in staged:
            s.discard()
    return [t.path for t, _ in items]


def _write_error(target: OutputTarget, exc: OSError) -> OutputError:
    if isinstance(exc, OutputError):
        return exc
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return OutputError(f"cannot write {target.what} {target.path}: {reason}")


def atomic_write(path, write: Callable, what: str = "output", root=None) -> Path:
    """Write one file atomically with ``write(file)`` (any format; the target is
    checked with :func:`check_target` first, inside ``root`` when given)."""
    path = check_target(path, what, root)
    return write_outputs([(OutputTarget(path, "", what, confined_root(root)), write)])[0]
