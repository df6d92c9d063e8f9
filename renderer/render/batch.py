"""Many renders: jobs, the workers that render them, and :func:`render_many`.

A **job** is plain data (one line of a JSON Lines file, or a dict)::

    {"scene": "scenes/spheres.txt", "size": [320, 240], "samples": 4,
     "path": {"kind": "orbit", "frames": 36},
     "outputs": ["color", "depth"], "output": "out/spheres_{frame:04d}.png"}

- ``scene``: a scene file, or a Python scene factory ``"module:function"`` (called
  with ``scene_args``, a dict, and returning a :class:`~renderer.scene.graph.Scene`).
- ``camera`` (one frame; see :func:`~renderer.scene.camera_paths.camera_from_dict`)
  or ``path`` (a camera path, one frame per camera; see
  :func:`~renderer.scene.camera_paths.path_from_dict`), with ``frames`` an optional
  list of the path's frames to render; neither: the scene's own camera.
- ``size`` (``[w, h]`` or ``"WxH"``; default the scene's, else 640x480),
  ``samples`` (default 4), ``shading``, ``illumination``, ``srgb``, ``lenient``,
  ``backend``, ``method`` (default ``"auto"``: HW3 files ray-traced), ``shadows``:
  as ``renderer render``'s options; ``depth_scale`` (default 1000). With
  ``"method": "pathtrace"``: ``spp``, ``seed``, ``max_bounces``, ``time_limit``
  and ``denoise``, as :meth:`OffscreenRenderer.render` has them (every frame of a
  path with the same seed), and the outputs ``"radiance"`` and ``"albedo"``
  (float32 ``.npy``).
- ``outputs``: the per-pixel outputs to write, a list of names from
  :data:`OUTPUTS` (default ``["color"]``): ``"color"`` (PNG), ``"depth"`` (16-bit
  PNG, as ``renderer render --depth``), and the geometry outputs ``"distance"``,
  ``"normals"`` (in ``normal_space``: camera, world or opencv) and ``"instance"``
  as ``.npy`` (as ``renderer render --outputs``).
- ``output``: the file name pattern, with ``{frame}`` (the path's frame number),
  ``{job}`` (the job's index), ``{name}`` (the scene's name) and ``{output}`` (the
  output's name) in :meth:`str.format` syntax, ending in ``.png``; without
  ``{output}``, outputs other than colour get ``.NAME`` before the extension
  (``0001.png``, ``0001.depth.png``, ``0001.normals.npy``).
  Or a dict, one pattern per output. Without ``output`` (Python only) the images
  come back in the results instead.

The unit of work is one frame of one job (a *task*). Each worker keeps its
renderers (one OpenGL context per image size and sample count, made once) and its
last scenes between tasks, so the meshes of a scene are uploaded once per worker.
A frame whose output files all exist complete (a PNG that decodes to its end, of
the job's size where the job gives one) is skipped, so running a batch again
resumes it; files are written atomically, so an interrupted batch leaves whole
files or none. A failing job is reported, with its error, in its results; it
never stops the others.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import json
import math
import os
import re
import signal
import threading
import time
import weakref
from collections import OrderedDict, deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import ArgumentError, FileAccessError, RendererError
from ..scene.budgets import Budgets
from ..scene.camera_paths import camera_from_dict, path_from_dict
from ..scene.material import ILLUMINATIONS, SHADINGS
from .methods import METHODS
from .options import DEFAULT_SIZE

#: The path tracer's job fields (render()'s keywords of the same names).
PATH_FIELDS = ("spp", "seed", "max_bounces", "time_limit", "denoise")

JOB_FIELDS = ("scene", "scene_args", "camera", "path", "frames", "size", "samples", "outputs", "output",
              "depth_scale", "normal_space", "shading", "illumination", "srgb", "lenient", "backend", "method", "shadows",
              "name", *PATH_FIELDS)
_FACTORY = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


class JobError(ArgumentError):
    """A job that cannot be run as written (the message names the job and field)."""


# -------------------------------------------------------------------------------------
# per-pixel outputs


@dataclass(frozen=True)
class OutputKind:
    """One per-pixel output a job can ask for.

    ``render(renderer, scene, camera, task)`` draws it (an array);
    ``encode(array, task)`` turns it into what is written, and may raise (every
    output of a frame is encoded before any is written, so an error leaves no file);
    ``write(path, encoded)`` writes it atomically; ``complete(path, size)`` says
    whether a file already there is whole (and of ``size``, where not ``None``).
    ``scan(path, size)``, where given, says both whether it is complete and the
    frame key written in it (None: none), so that a file another job's frame wrote
    (another seed, another number of frames) is not taken for this frame's."""

    name: str
    render: Callable
    encode: Callable
    write: Callable
    complete: Callable
    suffix: str = ".png"  # the file name's ending
    result: str | None = None  # the RenderResult output it is, drawn with the task's others in one render
    scan: Callable | None = None


#: The PNG text chunk that holds the key of the frame a PNG shows (:func:`frame_key`).
KEY_CHUNK = "renderer:frame"
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}
MAX_RESUME_BYTES = 1 << 30  # a PNG bigger than this (at the resume check) is not one of ours


def png_scan(path, size=None) -> tuple[bool, str | None]:
    """Whether ``path`` is a whole PNG of ``size`` (w, h) where ``size`` is given,
    and the frame key it holds (:data:`KEY_CHUNK`; None without one). Whole: every
    chunk is there with its checksum, IHDR first and IEND last, and the image data
    inflates to its end and to exactly the bytes its header declares (one output
    piece at a time, never held). The file is opened once as a regular file, never
    a FIFO or a device (which is not complete)."""
    import zlib

    from ..io.files import open_file

    key = None
    try:
        with open_file(path, "output", MAX_RESUME_BYTES) as f:
            if f.read(8) != _PNG_SIGNATURE:
                return False, None
            expected = inflater = None
            total = 0
            first = True
            while True:
                head = f.read(8)
                if len(head) != 8:
                    return False, key
                length, kind = int.from_bytes(head[:4], "big"), head[4:]
                if length > 1 << 31:
                    return False, key
                data = f.read(length)
                crc = f.read(4)
                if len(data) != length or len(crc) != 4 or zlib.crc32(kind + data) != int.from_bytes(crc, "big"):
                    return False, key
                if first:
                    if kind != b"IHDR" or length != 13:
                        return False, key
                    width, height = int.from_bytes(data[:4], "big"), int.from_bytes(data[4:8], "big")
                    depth, colour, interlace = data[8], data[9], data[12]
                    if colour not in _PNG_CHANNELS or interlace != 0 or width == 0 or height == 0:
                        return False, key
                    if size is not None and (width, height) != tuple(size):
                        return False, key
                    expected = height * (1 + (width * depth * _PNG_CHANNELS[colour] + 7) // 8)
                    inflater = zlib.decompressobj()
                    first = False
                elif kind == b"IDAT":
                    while data:
                        out = inflater.decompress(data, 1 << 20)
                        total += len(out)
                        if total > expected:
                            return False, key
                        data = inflater.unconsumed_tail
                elif kind == b"tEXt":
                    name, _, value = data.partition(b"\0")
                    if name.decode("latin-1") == KEY_CHUNK:
                        key = value.decode("latin-1")
                elif kind == b"IEND":
                    return (inflater.eof and total == expected and not f.read(1)), key
    except Exception:  # unreadable, not a regular file, corrupt: not complete
        return False, key


def png_complete(path, size=None) -> bool:
    """Whether ``path`` is a whole PNG (see :func:`png_scan`), ``size`` (w, h)
    pixels where ``size`` is given."""
    return png_scan(path, size)[0]


@dataclass(frozen=True)
class PngData:
    """An encoded PNG output: its pixels and the key of the frame they show."""

    array: np.ndarray
    key: str | None = None


def write_png(path, data) -> None:
    """Write ``data`` (an array, or :class:`PngData` with its frame key in a
    :data:`KEY_CHUNK` text chunk) as a PNG, atomically."""
    from PIL import Image, PngImagePlugin

    from ..io.files import atomic_write

    array, key = (data.array, data.key) if isinstance(data, PngData) else (data, None)
    img = Image.fromarray(np.ascontiguousarray(array))
    info = PngImagePlugin.PngInfo()
    if key is not None:
        info.add_text(KEY_CHUNK, key)
    atomic_write(path, lambda f: img.save(f, format="PNG", compress_level=6, pnginfo=info))


def path_options(task) -> dict:
    """The path tracer's keywords of a task (none unless it path-traces)."""
    if task.get("method") != "pathtrace":
        return {}
    return {k: task[k] for k in PATH_FIELDS if task.get(k) is not None}


def _render_color(r, scene, camera, task):
    return r.render(scene, camera, shading=task.get("shading"), illumination=task.get("illumination"),
                    method=task.get("method", "auto"), shadows=task.get("shadows"), **path_options(task))


def _encode_color(image, task):
    # RGBA (straight alpha) over a transparent background, else RGB: as `renderer render` writes it
    from ..io.images import to_uint8

    array = np.ascontiguousarray(to_uint8(image if task.get("transparent") else image[:, :, :3]))
    return PngData(array, task.get("key"))


def _render_depth(r, scene, camera, task):
    return r.render_depth(scene, camera)


def _encode_depth(depth, task):
    from ..io.images import depth_to_uint16

    return PngData(depth_to_uint16(depth, task.get("depth_scale", 1000.0)), task.get("key"))


def npy_complete(path, size=None) -> bool:
    """Whether ``path`` is a whole ``.npy`` file (its header reads and the file holds
    all the data it declares), of ``size`` (w, h) where ``size`` is given; opened
    once as a regular file (never a FIFO or a device, which is not complete)."""
    from ..io.files import open_file

    try:
        with open_file(path, "output") as f:
            version = np.lib.format.read_magic(f)
            shape, _, dtype = (np.lib.format.read_array_header_1_0(f) if version == (1, 0)
                               else np.lib.format.read_array_header_2_0(f))
            need = f.tell() + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
            if dtype.hasobject or os.fstat(f.fileno()).st_size < need:
                return False
        return size is None or tuple(shape[:2]) == (size[1], size[0])
    except Exception:  # unreadable, truncated: not complete
        return False


def _geometry(name):
    """An output of the geometry pass (:class:`~renderer.render.outputs.RenderResult`):
    float32 distance and normals, int32 instance ids (-1 = background), as ``.npy``."""

    def render(r, scene, camera, task):
        result = r.render(scene, camera, outputs=[name], normal_space=task.get("normal_space", "camera"),
                          method="raster")
        return result[name]

    def write(path, data):
        from ..io.sidecar import save_npy

        save_npy(path, data)

    return OutputKind(name, render, lambda a, task: a, write, npy_complete, ".npy", result=name)


#: The outputs a job may name in ``outputs``; more kinds plug in with :func:`register_output`.
#: ``depth`` is the 16-bit PNG of ``renderer render --depth`` (depth x ``depth_scale``).
OUTPUTS: dict[str, OutputKind] = {
    "color": OutputKind("color", _render_color, _encode_color, write_png, png_complete, result="color", scan=png_scan),
    "depth": OutputKind("depth", _render_depth, _encode_depth, write_png, png_complete, result="depth", scan=png_scan),
    **{n: _geometry(n) for n in ("distance", "normals", "instance")},
}


def _path_output(name):
    """An output of the path tracer (radiance, albedo): float32 ``.npy``."""

    def render(r, scene, camera, task):
        return r.render(scene, camera, outputs=[name], method="pathtrace", **path_options(task))[name]

    def write(path, data):
        from ..io.sidecar import save_npy

        save_npy(path, data)

    return OutputKind(name, render, lambda a, task: a, write, npy_complete, ".npy", result=name)


OUTPUTS.update({n: _path_output(n) for n in ("radiance", "albedo")})


def render_outputs(r, scene, camera, task, todo) -> dict:
    """Every output of a task that ``todo`` names, drawn once: the outputs that are
    a :class:`RenderResult`'s (colour, depth and the geometry outputs) in one
    ``render(outputs=...)`` (one colour pass and one geometry pass), except a colour
    that the task's method ray-traces, which is rendered by itself; other kinds by
    their own ``render``."""
    from .raytrace.tracer import resolve_method

    together = [o for o in todo if OUTPUTS[o].result is not None]
    arrays = {}
    if task.get("method") == "pathtrace" and together:  # every output of one path-traced frame
        result = r.render(scene, camera, outputs=[OUTPUTS[o].result for o in together],
                          normal_space=task.get("normal_space", "camera"), shading=task.get("shading"),
                          illumination=task.get("illumination"), shadows=task.get("shadows"), method="pathtrace",
                          **path_options(task))
        arrays.update({o: result[OUTPUTS[o].result] for o in together})
        together = []
    if "color" in together:
        options = tuple(name for name, given in (("shading", task.get("shading") is not None),
                                                 ("shadows_off", task.get("shadows") is False)) if given)
        traced = resolve_method(task.get("method", "auto"), scene, r.ctx.version_code, options=options) == "raytrace"
        if traced or len(together) == 1:
            arrays["color"] = _render_color(r, scene, camera, task)
            together.remove("color")
    if together:
        result = r.render(scene, camera, outputs=[OUTPUTS[o].result for o in together],
                          normal_space=task.get("normal_space", "camera"), shading=task.get("shading"),
                          illumination=task.get("illumination"), shadows=task.get("shadows"), method="raster")
        arrays.update({o: result[OUTPUTS[o].result] for o in together})
    for o in todo:
        if o not in arrays:
            arrays[o] = OUTPUTS[o].render(r, scene, camera, task)
    return {o: arrays[o] for o in todo}


def register_output(kind: OutputKind) -> None:
    """Make ``kind.name`` an output jobs can ask for (in every process that imports
    the module that registers it: a worker imports it through ``scene`` factories or
    its own start-up)."""
    OUTPUTS[kind.name] = kind


# -------------------------------------------------------------------------------------
# jobs


def read_jobs(path, max_bytes: int | None = None) -> list[tuple[str, object]]:
    """The jobs of a JSON Lines file, as ``(label, job)``, ``label`` its file and line
    (``jobs.jsonl:3``); ``job`` is the line's dict, or a :class:`JobError` for a line
    that is not a JSON object (nor readable JSON: nested too deeply, a number too
    long). Blank lines and lines starting with ``#`` are skipped. The file must be a
    regular file (a FIFO or a device is refused before it is opened) of at most
    ``max_bytes`` (default: the ``max_scene_bytes`` budget)."""
    from ..io.files import read_bytes
    from ..scene.budgets import DEFAULT_BUDGETS, raise_hint

    path = Path(path)
    limit = DEFAULT_BUDGETS.max_scene_bytes if max_bytes is None else max_bytes
    try:
        text = read_bytes(path, "jobs file", limit, hint=raise_hint("max_scene_bytes")).decode("utf-8")
    except FileAccessError as exc:
        raise RendererError(str(exc)) from None
    except UnicodeDecodeError as exc:
        raise RendererError(f"cannot read jobs file {path}: not UTF-8 text (byte {exc.start})") from None
    jobs = []
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        label = f"{path.name}:{n}"
        try:
            job = json.loads(s)
        except json.JSONDecodeError as exc:
            jobs.append((label, JobError(f"not valid JSON ({exc.msg} at column {exc.colno})")))
            continue
        except RecursionError:
            jobs.append((label, JobError("not readable JSON: it nests too deeply")))
            continue
        except ValueError as exc:  # a number of thousands of digits
            jobs.append((label, JobError(f"not readable JSON ({_short(exc, 200)})")))
            continue
        if not isinstance(job, dict):
            jobs.append((label, JobError(f"a job must be a JSON object, got {type(job).__name__}")))
            continue
        jobs.append((label, job))
    return jobs


def _size(value):
    if value is None:
        return None
    if isinstance(value, str):
        m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", value)
        if not m:
            raise JobError(f"size must be [w, h] or \"WxH\", got {value!r}")
        value = (int(m.group(1)), int(m.group(2)))
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)):
        raise JobError(f"size must be two positive whole numbers [w, h], got {value!r}")
    return (int(value[0]), int(value[1]))


def _scene_source(scene, base: Path | None, sandbox: "Sandbox | None" = None) -> tuple[str, str]:
    """``("file", absolute path)`` or ``("factory", "module:function")``. Under a
    ``sandbox`` a factory (code) is refused, and a scene file must lie inside its
    folders (decided from the name, before the file system is asked anything)."""
    if not isinstance(scene, (str, os.PathLike)) or not str(scene):
        raise JobError(f"scene must be a scene file or \"module:function\", got {scene!r}")
    text = os.fsdecode(os.fspath(scene))
    p = Path(text)
    if not p.is_absolute() and base is not None:
        p = base / p
    if sandbox is not None:
        if sandbox.scenes is not None:
            try:
                sandbox.scenes.check(p, "scene file")
            except FileAccessError as exc:
                raise JobError(str(exc)) from None
        if _FACTORY.match(text) and not p.exists():
            raise JobError(f"scene {text!r} names a Python scene factory, which runs code: under --sandbox only "
                           "scene files are accepted")
        return "file", os.path.abspath(p)
    if _FACTORY.match(text) and not p.exists():
        return "factory", text
    return "file", str(p.absolute())


@dataclass(frozen=True)
class Sandbox:
    """What ``--sandbox`` allows a run: scene files only (no factories), each
    scene's files confined to its own folder and ``asset_roots``; for a jobs file
    (``jobs_folder``), its scene files confined to the jobs file's folder and
    ``asset_roots``, and its outputs to the jobs file's folder."""

    asset_roots: tuple[str, ...] = ()
    jobs_folder: str | None = None

    @property
    def scenes(self):
        """The read policy a jobs file's scene files are held to (None: not a jobs file's)."""
        from ..io.files import ReadPolicy

        if self.jobs_folder is None:
            return None
        return ReadPolicy.confined([self.jobs_folder, *self.asset_roots])

    @property
    def outputs(self) -> str | None:
        """The folder a jobs file's outputs must stay inside (None: anywhere)."""
        return self.jobs_folder


def normalize_job(job: dict, index: int = 0, base_dir=None, label: str | None = None, *,
                  sandbox: Sandbox | None = None, budgets=None) -> dict:
    """A job checked and made explicit (absolute paths, defaults filled in), as the
    tasks carry it. Raises :class:`JobError` naming the field. ``sandbox``: see
    :class:`Sandbox`; ``budgets`` (:class:`~renderer.scene.budgets.Budgets`): what
    its scene and frames may spend (``max_frames`` is checked here)."""
    from ..scene.budgets import DEFAULT_BUDGETS

    budgets = budgets or DEFAULT_BUDGETS
    if not isinstance(job, dict):
        raise JobError(f"a job must be a dict, got {type(job).__name__}")
    unknown = [k for k in job if k not in JOB_FIELDS]
    if unknown:
        raise JobError(f"unknown field {unknown[0]!r} (known: {', '.join(JOB_FIELDS)})")
    if "scene" not in job:
        raise JobError("a job needs a scene (a scene file or \"module:function\")")
    base = Path(base_dir) if base_dir is not None else None
    kind, source = _scene_source(job["scene"], base, sandbox)
    args = job.get("scene_args")
    if args is not None and (kind != "factory" or not isinstance(args, dict)):
        raise JobError("scene_args must be a dict, and only go with a scene factory (\"module:function\")")
    samples = job.get("samples", 4)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise JobError(f"samples must be a whole number >= 1, got {samples!r}")
    outputs = job.get("outputs", ["color"])
    if isinstance(outputs, str):
        outputs = [outputs]
    if not isinstance(outputs, list) or not outputs or not all(isinstance(o, str) for o in outputs):
        raise JobError(f"outputs must be a list of output names, got {outputs!r}")
    for o in outputs:
        if o not in OUTPUTS:
            raise JobError(f"unknown output {o!r}: this renderer writes {', '.join(OUTPUTS)}")
    if len(set(outputs)) != len(outputs):
        raise JobError(f"outputs lists an output twice: {outputs!r}")
    depth_scale = job.get("depth_scale", 1000.0)
    if isinstance(depth_scale, bool) or not isinstance(depth_scale, (int, float)) or not (
            math.isfinite(depth_scale) and depth_scale > 0):
        raise JobError(f"depth_scale must be a positive number, got {depth_scale!r}")
    for name, choices in (("shading", SHADINGS), ("illumination", ILLUMINATIONS), ("backend", ("egl", "osmesa"))):
        v = job.get(name)
        if v is not None and v not in choices:
            raise JobError(f"{name} must be one of {', '.join(choices)}, got {v!r}")
    for name in ("srgb", "lenient"):
        if not isinstance(job.get(name, False), bool):
            raise JobError(f"{name} must be true or false, got {job[name]!r}")
    if job.get("method", "auto") not in METHODS:
        raise JobError(f"method must be one of {', '.join(METHODS)}, got {job['method']!r}")
    given = [k for k in PATH_FIELDS if job.get(k) is not None]
    if given and job.get("method") != "pathtrace":
        raise JobError(f"{given[0]} is the path tracer's: it goes with \"method\": \"pathtrace\"")
    if job.get("method") == "pathtrace":
        from .pathtrace.options import PathOptions

        try:
            PathOptions(**{k: job[k] for k in given})
        except (ArgumentError, TypeError) as exc:
            raise JobError(str(exc)) from None
    for o in outputs:
        if o in ("radiance", "albedo") and job.get("method") != "pathtrace":
            raise JobError(f"the {o} output is the path tracer's: it goes with \"method\": \"pathtrace\"")
    if job.get("normal_space", "camera") not in ("camera", "world", "opencv"):
        raise JobError(f"normal_space must be camera, world or opencv, got {job['normal_space']!r}")
    if job.get("shadows") is not None and not isinstance(job["shadows"], bool):
        raise JobError(f"shadows must be true, false or null, got {job['shadows']!r}")
    size = _size(job.get("size"))
    if "camera" in job and "path" in job:
        raise JobError("give a camera or a path, not both")
    length = 1  # frames of the path
    camera = path = None
    try:
        if job.get("camera") is not None:
            cam = job["camera"]
            camera_from_dict(cam, *(size or DEFAULT_SIZE))  # checked here, made again by the worker
            camera = cam
        if job.get("path") is not None:
            p = path_from_dict(job["path"])
            path = p.to_dict()
            length = len(p)
    except ArgumentError as exc:
        raise JobError(str(exc)) from None
    if job.get("frames") is not None:
        wanted = job["frames"]
        if path is None:
            raise JobError("frames goes with a path")
        if not isinstance(wanted, list) or not all(isinstance(f, int) and not isinstance(f, bool) for f in wanted):
            raise JobError(f"frames must be a list of frame numbers, got {_short(wanted)}")
        bad = [f for f in wanted if not 0 <= f < length]
        if bad:
            raise JobError(f"frames: {_short(bad[0])} is not a frame of this path (0 to {length - 1})")
        frames = list(dict.fromkeys(wanted))
        _check_frames(len(frames), budgets)
    else:
        _check_frames(length, budgets)  # before a list of them is made
        frames = list(range(length))
    name = job.get("name")
    if name is not None and not isinstance(name, str):
        raise JobError(f"name must be a string, got {name!r}")
    scene_name = Path(source).stem if kind == "file" else source.rsplit(":", 1)[1]
    out = {
        "index": index, "label": label or name or f"job {index}", "scene_kind": kind, "scene": source,
        "scene_args": args or {}, "size": size, "samples": samples, "camera": camera, "path": path, "frames": frames,
        "outputs": outputs, "depth_scale": float(depth_scale), "shading": job.get("shading"),
        "illumination": job.get("illumination"), "srgb": job.get("srgb", False), "lenient": job.get("lenient", False),
        "backend": job.get("backend"), "method": job.get("method", "auto"), "shadows": job.get("shadows"),
        "normal_space": job.get("normal_space", "camera"),
        "name": scene_name, **{k: job[k] for k in PATH_FIELDS if job.get(k) is not None},
    }
    if sandbox is not None:
        out.update(sandbox=True, asset_roots=list(sandbox.asset_roots))
    out["budgets"] = dataclasses.asdict(budgets)
    out["output_root"] = sandbox.outputs if sandbox is not None else None
    out["patterns"] = _patterns(job.get("output"), outputs, base, out["output_root"])
    if out["patterns"] is not None:
        for kind_, pattern in out["patterns"].items():
            _check_pattern(pattern)
            if len(frames) > 1 and "{frame" not in pattern:
                raise JobError(f"output {_short(pattern)} must contain {{frame}}: this path has {len(frames)} frames")
            try:
                _format(pattern, index, max(frames), scene_name, kind_)
            except (KeyError, IndexError, ValueError, AttributeError) as exc:
                raise JobError(f"output {_short(pattern)}: cannot fill in {_short(exc)} (use {{frame}}, {{job}}, "
                               "{name}, {output})") from None
    return out


MAX_FIELD_WIDTH = 32  # of a {frame:04d} field in an output pattern
MAX_PATH = 4096  # bytes of an output file's name, with its folders
_FIELDS = ("frame", "job", "name", "output")
_SPEC_WIDTH = re.compile(r"(?:.?[<>=^])?[+\- ]?z?#?0?(\d*)(?:[_,])?(?:\.(\d+))?[a-zA-Z%]?")


def _short(value, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (messages quote what a job says)."""
    text = repr(value) if not isinstance(value, BaseException) else str(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _check_pattern(pattern: str) -> None:
    """An output pattern fills in only {frame}, {job}, {name} and {output}, each at
    most :data:`MAX_FIELD_WIDTH` wide (``{frame:1000000000d}`` would make a name of a
    gigabyte), checked before anything is filled in."""
    import string

    try:
        fields_ = list(string.Formatter().parse(pattern))
    except ValueError as exc:
        raise JobError(f"output {_short(pattern)}: {exc}") from None
    for _, name, spec, conversion in fields_:
        if name is None:
            continue
        if name not in _FIELDS:
            raise JobError(f"output {_short(pattern)}: cannot fill in {{{_short(name, 20)}}} (use {{frame}}, {{job}}, "
                           "{name}, {output})")
        m = _SPEC_WIDTH.fullmatch(spec or "")
        if m is None or conversion not in (None, "s", "r"):
            raise JobError(f"output {_short(pattern)}: {{{name}:{_short(spec, 20)}}} is not a format this fills in "
                           "(e.g. {frame:04d})")
        for width in m.groups():
            if width and int(width) > MAX_FIELD_WIDTH:
                raise JobError(f"output {_short(pattern)}: a field {width} characters wide is too wide (at most "
                               f"{MAX_FIELD_WIDTH})")


def _check_frames(count: int, budgets) -> None:
    from ..scene.budgets import raise_hint

    if count > budgets.max_frames:
        raise JobError(f"the job has {count} frames, over the budget of {budgets.max_frames} frames per job; "
                       + raise_hint("max_frames"))


def _patterns(output, outputs: list[str], base: Path | None, root: str | None = None) -> dict[str, str] | None:
    if output is None:
        return None

    def absolute(p: str) -> str:
        if root is not None:  # a sandboxed jobs file names files in its own folder
            from ..io.files import check_relative_name

            problem = check_relative_name(p)
            if problem is not None:
                raise JobError(problem.replace("the output folder", "the jobs file's folder"))
        q = Path(p)
        if not q.is_absolute() and base is not None:
            q = base / q
        return os.path.normpath(q.absolute())

    if isinstance(output, dict):
        missing = [o for o in outputs if o not in output]
        if missing:
            raise JobError(f"output has no pattern for {missing[0]!r}")
        extra = [o for o in output if o not in outputs]
        if extra:
            raise JobError(f"output names {extra[0]!r}, which is not in outputs")
        patterns = dict(output)
    elif isinstance(output, str):
        if not output.lower().endswith(".png"):
            raise JobError(f"output must be a .png file name pattern, got {_short(output)}")
        stem = output[:-4]
        patterns = {}
        for o in outputs:
            suffix = OUTPUTS[o].suffix
            if "{output" in output:
                patterns[o] = stem + suffix
            else:
                patterns[o] = output if o == "color" else f"{stem}.{o}{suffix}"
    else:
        raise JobError(f"output must be a file name pattern or a dict of them, got {_short(output)}")
    for o, p in patterns.items():
        suffix = OUTPUTS[o].suffix
        if not isinstance(p, str) or not p.lower().endswith(suffix):
            raise JobError(f"output for {_short(o)} must be a {suffix} file name pattern, got {_short(p)}")
    return {o: absolute(p) for o, p in patterns.items()}


def _format(pattern: str, job: int, frame: int, name: str, output: str) -> str:
    return pattern.format(frame=frame, job=job, name=name, output=output)


# -------------------------------------------------------------------------------------
# results


@dataclass
class FrameResult:
    """What became of one frame of one job: ``status`` is ``"done"``, ``"skipped"``
    (its files were already complete) or ``"failed"`` (``error`` says why).
    ``files`` maps output names to the files written (or found); ``images`` maps
    them to arrays when the job had no ``output`` (colour (H, W, 4) uint8, depth
    (H, W) float32)."""

    job: int
    frame: int
    status: str
    label: str = ""
    files: dict = field(default_factory=dict)
    images: dict | None = None
    error: str | None = None
    seconds: float = 0.0
    of: int = 1  # frames in the job

    @property
    def ok(self) -> bool:
        return self.status != "failed"

    def describe(self) -> str:
        where = f"{self.label} frame {self.frame}" if self.of > 1 else self.label
        return f"{where}: {self.error}" if self.error else f"{where}: {self.status}"


class BatchResult(list):
    """The :class:`FrameResult` of every frame, in job order (then frame order),
    with counts, the wall time and :meth:`summary`."""

    def __init__(self, results, elapsed: float, workers: int | str):
        super().__init__(results)
        self.elapsed = elapsed
        self.workers = workers

    def _count(self, status: str) -> int:
        return sum(1 for r in self if r.status == status)

    done = property(lambda self: self._count("done"))
    skipped = property(lambda self: self._count("skipped"))
    failed = property(lambda self: self._count("failed"))

    @property
    def ok(self) -> bool:
        """Whether every frame was rendered or already there."""
        return self.failed == 0

    @property
    def frames_per_second(self) -> float:
        return self.done / self.elapsed if self.elapsed > 0 else 0.0

    def failures(self) -> list[FrameResult]:
        return [r for r in self if r.status == "failed"]

    def job(self, index: int) -> list[FrameResult]:
        """The results of job ``index``'s frames."""
        return [r for r in self if r.job == index]

    def summary(self) -> str:
        who = self.workers if isinstance(self.workers, str) else \
            f"{self.workers} worker{'s' * (self.workers != 1)}"
        return (f"{self.done} done, {self.skipped} skipped, {self.failed} failed in {self.elapsed:.1f} s "
                f"({self.frames_per_second:.2f} frames/s, {who})")


# -------------------------------------------------------------------------------------
# planning: jobs -> tasks


@dataclass
class Plan:
    tasks: list[dict]
    finished: list[FrameResult]  # skipped, and failed before rendering
    order: list[tuple[int, int]]  # every (job, frame), in job order


def job_error(exc: BaseException) -> str:
    """What a job's failure says: a :class:`RendererError`'s message, else the
    error's type and message (cut short: a job's data can be long)."""
    if isinstance(exc, RecursionError):
        return "the job nests too deeply"
    text = str(exc) if isinstance(exc, RendererError) else f"{type(exc).__name__}: {exc}"
    return text if len(text) <= 2000 else text[:2000] + "..."


def plan(jobs, base_dir=None, overwrite: bool = False, *, sandbox: Sandbox | None = None, budgets=None) -> Plan:
    """Check the jobs, expand them into frames, and set aside the frames whose files
    are complete (unless ``overwrite``). ``jobs`` holds dicts, or ``(label, dict)``
    pairs as :func:`read_jobs` gives them (a :class:`JobError` in place of the dict
    is reported as that job's failure). One error contract: whatever is wrong with
    a job (its fields, its camera, its files) fails that job, never the others."""
    tasks, finished, order = [], [], []
    claimed: dict[str, str] = {}
    for index, item in enumerate(jobs):
        label, job = item if isinstance(item, tuple) else (None, item)
        try:
            if isinstance(job, BaseException):
                raise job
            spec = normalize_job(job, index, base_dir, label, sandbox=sandbox, budgets=budgets)
            # Two jobs (or two frames of one) writing one file would race: the later one fails.
            files_of, clash = _claim(spec, index, claimed)
        except Exception as exc:  # noqa: BLE001 - one job's failure, whatever it is
            label = label or f"job {index}"
            finished.append(FrameResult(index, 0, "failed", label, error=job_error(exc)))
            order.append((index, 0))
            continue
        if clash is not None:
            finished.append(FrameResult(index, 0, "failed", spec["label"], error=clash))
            order.append((index, 0))
            continue
        for f in spec["frames"]:
            order.append((index, f))
            files = files_of.get(f)
            todo = list(spec["outputs"])
            key = frame_key(spec, f)
            if files is not None and not overwrite:
                todo = _to_do(spec, files, key)
                if not todo:
                    finished.append(FrameResult(index, f, "skipped", spec["label"], files=files,
                                                of=len(spec["frames"])))
                    continue
            # the key is written into the PNGs of a path's or a camera's frames (a job
            # without either writes the bytes `renderer render` writes)
            written = key if spec["path"] is not None or spec["camera"] is not None else None
            tasks.append({**spec, "frame": f, "files": files, "todo": todo, "of": len(spec["frames"]),
                          "key": written})
    return Plan(tasks, finished, order)


def _to_do(spec: dict, files: dict, key: str) -> list[str]:
    """The outputs of a frame to render: those whose files are not complete; all of
    them if any file holds the key of another frame (its picture is not this
    frame's, nor then are the others')."""
    todo = []
    for o in spec["outputs"]:
        kind = OUTPUTS[o]
        if kind.scan is not None:
            complete, found = kind.scan(files[o], spec["size"])
            if found is not None and found != key:
                return list(spec["outputs"])
        else:
            complete = kind.complete(files[o], spec["size"])
        if not complete:
            todo.append(o)
    return todo


#: The job fields that decide what a frame's files hold (its picture and outputs).
_KEYED = ("scene_kind", "scene", "scene_args", "size", "samples", "camera", "shading", "illumination", "srgb",
          "lenient", "method", "shadows", "depth_scale", "normal_space", *PATH_FIELDS)


def frame_key(spec: dict, frame: int) -> str:
    """What frame ``frame`` of a job shows, as a short hash: the scene, the options
    and the camera. A path's frame is named by what places its camera, so view
    ``i`` of random views is the same whatever their number (a dataset can be
    extended), while an orbit's frame is its fraction of the turns (an orbit of
    more frames has other cameras)."""
    import hashlib

    identity = {k: spec.get(k) for k in _KEYED}
    path = spec.get("path")
    if path is not None:
        path = dict(path)
        if path.get("kind") == "random":
            path.pop("views", None)
            path["view"] = frame
        elif path.get("kind") == "orbit":
            frames, turns = path.pop("frames", 1), path.pop("turns", 1.0)
            path["turn"] = repr(float(turns) * frame / frames)
        else:
            path["frame"] = frame
    identity["path"] = path
    text = json.dumps(identity, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def _claim(spec: dict, index: int, claimed: dict) -> tuple[dict, str | None]:
    """The files of each frame of a job, and the first clash with a file that
    another frame (of it, or of an earlier job in ``claimed``) writes: files are
    compared by their real paths (``sub/../a.png`` is ``a.png``; a link to a folder
    is that folder). Under a sandbox each must lie inside its output folder."""
    files_of: dict[int, dict] = {}
    clash = None
    if spec["patterns"] is None:
        return files_of, clash
    mine: dict[str, str] = {}
    folders: dict[str, str] = {}
    for f in spec["frames"]:
        files = {o: _format(p, index, f, spec["name"], o) for o, p in spec["patterns"].items()}
        for o, path in files.items():
            key = file_key(path, folders)
            _check_inside(path, spec.get("output_root"), folders)
            other = claimed.get(key) or mine.get(key)
            if other is not None and clash is None:
                clash = f"frame {f} writes {path}, which {other} also writes"
            mine.setdefault(key, f"frame {f} of this job")
        files_of[f] = files
    if clash is None:
        for files in files_of.values():
            for path in files.values():
                claimed[file_key(path, folders)] = spec["label"]
    return files_of, clash


def file_key(path: str, folders: dict | None = None) -> str:
    """The file ``path`` names, as a clash check compares it: its folder's real
    path (``folders`` caches them) and its name (a symbolic link there is replaced,
    not written through)."""
    folder, name = os.path.split(path)
    real = folders.get(folder) if folders is not None else None
    if real is None:
        real = os.path.realpath(folder or ".")
        if folders is not None:
            folders[folder] = real
    return os.path.join(real, name)


def _check_inside(path: str, root: str | None, folders: dict | None = None) -> None:
    """Refuse a file whose folder (its symbolic links resolved) is not inside ``root``."""
    if root is None:
        return
    from ..io.files import confined_root, outside_root

    real, folder = confined_root(root), os.path.dirname(file_key(path, folders))
    if folder != real and not folder.startswith(real.rstrip(os.sep) + os.sep):
        raise outside_root("output", path, real)


# -------------------------------------------------------------------------------------
# the worker side: one task


class _WorkerState(threading.local):
    """A thread's renderers (by size, samples, backend, sRGB) and recent scenes."""

    MAX_RENDERERS = 2
    MAX_SCENES = 4

    def __init__(self):
        self.renderers: OrderedDict = OrderedDict()
        self.scenes: OrderedDict = OrderedDict()
        self.paths: OrderedDict = OrderedDict()  # (path, scene, aspect) -> every frame's camera

    def camera(self, path: dict, frame: int, scene, aspect: float):
        """Frame ``frame``'s camera of ``path`` fitted to ``scene``: the path's cameras
        are made together, once for the job's frames (fitting a path to a scene
        traverses the scene, a millisecond or more a frame), while the scene is one
        of the cached ones."""
        key = (json.dumps(path, sort_keys=True, default=repr), id(scene), aspect)
        entry = self.paths.get(key)
        if entry is None or entry[0]() is not scene:
            camera_path = path_from_dict(path)
            if len(camera_path) > 100_000:  # a path too long to keep every camera of: one at a time
                return camera_path.camera(frame, scene, aspect)
            entry = self.paths[key] = (weakref.ref(scene), camera_path.cameras(scene, aspect))
            while len(self.paths) > self.MAX_SCENES:
                self.paths.popitem(last=False)
        return entry[1][frame]

    def renderer(self, width, height, samples, backend, srgb, budgets=None):
        from .offscreen import OffscreenRenderer
        from .sizes import check_size

        if budgets is not None:  # before a cached renderer is found: the budget is this task's
            check_size(width, height, samples, None, budgets.max_pixel_samples)
        key = (width, height, samples, backend, srgb)
        r = self.renderers.pop(key, None)
        if r is None:
            while len(self.renderers) >= self.MAX_RENDERERS:
                _, old = self.renderers.popitem(last=False)
                old.close()
            r = OffscreenRenderer(width, height, samples=samples, backend=backend, srgb=srgb, budgets=budgets)
            global _MADE
            with _MADE_LOCK:
                _MADE += 1
        self.renderers[key] = r
        return r

    def scene(self, task):
        confinement = (bool(task.get("sandbox")), tuple(task.get("asset_roots") or ()),
                       json.dumps(task.get("budgets"), sort_keys=True))
        if task["scene_kind"] == "file":
            path = task["scene"]
            try:
                st = os.stat(path)
                key = ("file", path, task["lenient"], st.st_mtime_ns, st.st_size, confinement)
            except OSError:
                key = None  # let the loader say what is wrong
        else:
            key = ("factory", task["scene"], json.dumps(task["scene_args"], sort_keys=True, default=repr))
        if key is not None and key in self.scenes:
            self.scenes.move_to_end(key)
            return self.scenes[key]
        scene = _load_scene(task)
        if key is not None:
            self.scenes[key] = scene
            while len(self.scenes) > self.MAX_SCENES:
                self.scenes.popitem(last=False)
        return scene

    def close(self):
        while self.renderers:
            self.renderers.popitem()[1].close()
        self.scenes.clear()


_STATE = _WorkerState()
_MADE = 0
_MADE_LOCK = threading.Lock()


def renderers_made() -> int:
    """How many renderers (OpenGL contexts) the tasks run in this process have made."""
    return _MADE


def task_budgets(task):
    """The :class:`~renderer.scene.budgets.Budgets` a task carries (as a dict), or the defaults."""
    from ..scene.budgets import DEFAULT_BUDGETS, Budgets

    given = task.get("budgets")
    return Budgets(**given) if given else DEFAULT_BUDGETS


def _load_scene(task):
    if task["scene_kind"] == "file":
        from ..loaders.scene_file import load_scene

        return load_scene(task["scene"], lenient=task["lenient"], sandbox=bool(task.get("sandbox")),
                          asset_roots=task.get("asset_roots") or (), budgets=task_budgets(task))
    if task.get("sandbox"):
        raise JobError(f"scene {task['scene']!r} names a Python scene factory, which runs code: under --sandbox "
                       "only scene files are accepted")
    import importlib

    from ..scene.graph import Scene

    module_name, func_name = task["scene"].rsplit(":", 1)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise JobError(f"scene factory {task['scene']}: cannot import {module_name} ({exc})") from None
    factory = getattr(module, func_name, None)
    if not callable(factory):
        raise JobError(f"scene factory {task['scene']}: {module_name} has no function {func_name}")
    scene = factory(**task["scene_args"])
    if not isinstance(scene, Scene):
        raise JobError(f"scene factory {task['scene']} returned {type(scene).__name__}, not a Scene")
    return scene


_TERMINATING = False


def run_task(task: dict) -> FrameResult:
    """Render one frame of one job (a task of :func:`plan`) and write its files, in
    this process, with this thread's cached renderer and scene. Errors come back in
    the result; only an interrupt propagates."""
    result, write = render_task(task)
    return result if write is None else write()


def render_task(task: dict) -> tuple[FrameResult, Callable | None]:
    """The first half of :func:`run_task`: render the frame and encode its outputs
    (``OutputKind.encode``, in this thread: an encode error fails the frame before
    any file is written) and return its result with the function that writes its
    files (compressing them: ``OutputKind.write``) and returns the finished result,
    which may run on another thread (None: nothing to write, the result is final)."""
    start = time.perf_counter()
    result = FrameResult(task["index"], task["frame"], "failed", task["label"], of=task.get("of", 1))
    try:
        scene = _STATE.scene(task)
        width, height = task["size"] or getattr(scene, "size", None) or DEFAULT_SIZE
        r = _STATE.renderer(width, height, task["samples"], task["backend"], task["srgb"], task_budgets(task))
        if task["path"] is not None:
            camera = _STATE.camera(task["path"], task["frame"], scene, width / height)
        elif task["camera"] is not None:
            camera = camera_from_dict(task["camera"], width, height)
        else:
            camera = None
        task = {**task, "transparent": getattr(scene, "background_alpha", 1.0) < 1.0}
        arrays = render_outputs(r, scene, camera, task, task["todo"])
        files = task["files"]
        if files is None:
            result.images = arrays
            result.status = "done"
        else:
            encoded = {o: OUTPUTS[o].encode(a, task) for o, a in arrays.items()}
            rendered = time.perf_counter() - start
            return result, lambda: _write_task(task, result, encoded, rendered)
    except SystemExit:
        if _TERMINATING:  # a worker told to stop: the atomic write has cleaned up; go
            os._exit(128 + signal.SIGTERM)
        raise
    except Exception as exc:  # a scene factory's own error, a disk full ...: reported, not fatal
        result.error = job_error(exc)
    result.seconds = time.perf_counter() - start
    return result, None


def _write_task(task: dict, result: FrameResult, encoded: dict, rendered: float) -> FrameResult:
    """The second half of :func:`run_task`: write a rendered frame's files (each
    atomically; ``fsync`` ed each unless the task's ``sync`` is ``"batch"``, when
    :func:`render_many` syncs them all at the end)."""
    from ..io.files import deferred_sync

    start = time.perf_counter()
    files = task["files"]
    try:
        with deferred_sync() if task.get("sync") == "batch" else contextlib.nullcontext():
            for o, data in encoded.items():
                _check_inside(files[o], task.get("output_root"))  # before a folder is made through a link
                Path(files[o]).parent.mkdir(parents=True, exist_ok=True)
                _check_inside(files[o], task.get("output_root"))
                OUTPUTS[o].write(files[o], data)
        result.files = dict(files)
        result.status = "done"
    except SystemExit:
        if _TERMINATING:
            os._exit(128 + signal.SIGTERM)
        raise
    except Exception as exc:
        result.error = job_error(exc)
    result.seconds = rendered + time.perf_counter() - start
    return result


def _worker_init(lp_threads: int | None) -> None:
    """Start-up of a pool worker: Ctrl-C is the parent's to handle (it lets running
    frames finish); SIGTERM stops the worker after removing any partial file."""
    if lp_threads and "LP_NUM_THREADS" not in os.environ:
        os.environ["LP_NUM_THREADS"] = str(lp_threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def terminate(signum, frame):
        global _TERMINATING
        _TERMINATING = True
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, terminate)


# -------------------------------------------------------------------------------------
# running: executors


class InlineExecutor(cf.Executor):
    """Runs each task at once in the calling thread (one worker, no processes)."""

    def submit(self, fn, /, *args, **kwargs):
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:
            f.set_exception(exc)
        return f


class PipelinedExecutor(cf.Executor):
    """Runs :func:`run_task` s with one worker in this process: each frame is rendered
    at once in the calling thread (its OpenGL context is this thread's), and its
    files are compressed and written on a writer thread while the next frame renders.
    The caller bounds how many frames are in flight (:func:`render_many`: at most
    :data:`WRITE_AHEAD` rendered frames wait for their files, so memory stays flat).
    A write error fails that frame, in its result, as in :func:`run_task`."""

    def __init__(self):
        self._writer = cf.ThreadPoolExecutor(1, thread_name_prefix="frame-writer")

    def submit(self, fn, /, *args, **kwargs):
        if fn is not run_task:
            return InlineExecutor().submit(fn, *args, **kwargs)
        f = cf.Future()
        try:
            result, write = render_task(*args, **kwargs)
        except Exception as exc:
            f.set_exception(exc)
            return f
        if write is None:
            f.set_result(result)
            return f
        return self._writer.submit(write)

    def shutdown(self, wait=True, *, cancel_futures=False):
        self._writer.shutdown(wait=wait, cancel_futures=cancel_futures)


#: How many rendered frames may wait for their files to be written with one worker.
WRITE_AHEAD = 2


def cores() -> int:
    """The cores this process may run on (its affinity mask, where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def default_workers(tasks=None) -> int:
    """The worker processes :func:`render_many` starts where ``workers`` is not
    given: one per core, except for a small batch, which one worker renders in this
    process (no process start, no scene load and GL context a worker, which a small
    batch does not pay back: on 2 cores, 2 workers were 1.4-1.9x slower than 1 on a
    36-frame 320x240 turntable). Small: under :data:`SMALL_BATCH_PIXELS` pixels in
    all (frames x width x height, x ``spp`` for a path-traced job), e.g. 100 views at
    640x480 (31 M); 36 frames at 1920x1080 (75 M) get one worker per core."""
    if tasks is not None and batch_pixels(tasks) < SMALL_BATCH_PIXELS:
        return 1
    return cores()


#: The size (pixels rendered, see :func:`default_workers`) under which a batch gets one worker.
SMALL_BATCH_PIXELS = 50_000_000


def batch_pixels(tasks) -> int:
    """The pixels ``tasks`` render (a path-traced frame counts ``spp`` times; a
    frame of the scene's own size counts as the default size)."""
    from .pathtrace.options import DEFAULT_SPP

    total = 0
    for task in tasks:
        w, h = task.get("size") or DEFAULT_SIZE
        total += w * h * (int(task.get("spp") or DEFAULT_SPP) if task.get("method") == "pathtrace" else 1)
    return total


def llvmpipe_threads(workers: int) -> int:
    """The ``LP_NUM_THREADS`` a pool of ``workers`` gives each worker where the
    environment sets none: the cores shared out, at least 1 (see benchmarks/BATCH.md)."""
    return max(1, cores() // max(1, workers))


def render_many(jobs, executor: cf.Executor | None = None, *, workers: int | None = None, overwrite: bool = False,
                base_dir=None, progress=None, on_result: Callable | None = None,
                max_in_flight: int | None = None, sandbox: bool = False, asset_roots=(),
                budgets=None) -> BatchResult:
    """Render ``jobs`` (dicts as described in this module, ``(label, dict)`` pairs,
    or the path of a JSON Lines jobs file, whose folder relative paths are then
    taken from) and return a :class:`BatchResult`, in job order.

    ``executor``: any :class:`concurrent.futures.Executor`; the frames are submitted
    to it as :func:`run_task` calls (a ``dask.distributed.Client``'s
    ``get_executor()`` runs them on a cluster, whose workers keep their renderers
    between tasks). Without one, ``workers`` processes (default: one per core)
    started with the ``spawn`` method render them, each with one OpenGL context
    kept for the whole batch and ``LP_NUM_THREADS`` set to its share of the cores
    (unless set already); ``workers=1`` renders in this process. A worker process
    that dies (a driver crash) fails the frame it was rendering and is replaced.

    ``overwrite`` renders frames whose files are already complete. ``progress``:
    ``None``/``False`` (none), ``True``/``"auto"`` (a bar on a terminal, log lines
    otherwise), ``"bar"``, ``"log"``, an object with ``update(n)``, ``write(text)``
    and ``close()``, or a function of ``(total, initial)`` making one.
    ``on_result(FrameResult)`` is called, in this thread, as each frame finishes.

    ``sandbox=True`` (``--sandbox``) takes scene files only (a ``module:function``
    factory runs code: each such job fails) and confines every file each scene
    names to the scene's folder and ``asset_roots``; with ``base_dir`` (a jobs
    file's folder) the scene files must lie inside it (or ``asset_roots``) and the
    outputs inside it. ``budgets`` (:class:`~renderer.scene.budgets.Budgets`) bound
    each scene, image and job (``max_frames``). Without a sandbox a jobs file is code:
    its factories are imported and called.
    """
    from .progress import make_progress

    if isinstance(jobs, (str, os.PathLike)):
        base_dir = Path(jobs).parent if base_dir is None else base_dir
        jobs = read_jobs(jobs)
    start = time.perf_counter()
    if budgets is not None and not isinstance(budgets, Budgets):
        raise ArgumentError(f"budgets must be a renderer.Budgets or None, got {type(budgets).__name__}")
    box = None
    if sandbox:
        box = Sandbox(tuple(os.path.abspath(os.fsdecode(os.fspath(r))) for r in asset_roots),
                      None if base_dir is None else os.path.abspath(os.fsdecode(os.fspath(base_dir))))
    p = plan(list(jobs), base_dir=base_dir, overwrite=overwrite, sandbox=box, budgets=budgets)
    results: dict[tuple[int, int], FrameResult] = {}
    own_pool = executor is None
    if own_pool:
        n = workers if workers is not None else default_workers(p.tasks)
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ArgumentError(f"workers must be a whole number >= 1, got {n!r}")
        n = max(1, min(n, len(p.tasks)))
    else:
        n = workers or "executor"
    # Durability once a batch (see SYNC_ENV): the files are written whole (a temporary
    # file renamed into place) without an fsync each, and synced all at once at the end.
    # Only for this machine's processes: an executor's workers may be other machines.
    sync = "batch" if own_pool and os.environ.get(SYNC_ENV, "batch").strip().lower() != "file" else "file"
    for task in p.tasks:
        task["sync"] = sync
    bar = make_progress(progress, total=len(p.order), initial=sum(r.status == "skipped" for r in p.finished))

    def finish(r: FrameResult) -> None:
        results[(r.job, r.frame)] = r
        if r.status != "skipped":
            bar.update(1)
        if on_result is not None:
            on_result(r)

    try:
        for r in p.finished:
            finish(r)
        if p.tasks:
            if own_pool and n == 1:
                pipe = PipelinedExecutor()
                try:
                    _run_on(pipe, p.tasks, finish, 1 + WRITE_AHEAD)
                finally:
                    pipe.shutdown(wait=True)  # the frames rendered are written whole
                    _STATE.close()  # this thread's renderers were the run's own
            elif own_pool:
                _run_on_pool(p.tasks, finish, n, max_in_flight or 2 * n)
            else:
                _run_on(executor, p.tasks, finish, max_in_flight or 256)
    finally:
        bar.close()
        if sync == "batch":  # interrupted too: what was written is made durable
            from ..io.files import sync_files

            sync_files(f for r in results.values() if r.status == "done" and r.files for f in r.files.values())
    ordered = [results[k] for k in p.order if k in results]
    return BatchResult(ordered, time.perf_counter() - start, n)


#: The environment variable that says how a batch run by :func:`render_many`'s own
#: workers makes its files durable: ``batch`` (the default: each file is written to
#: a temporary file and renamed into place without an ``fsync``, and every file and
#: folder written is synced once at the end of the batch, so a crash mid-batch can
#: leave a frame's file empty or truncated, which the resume check renders again) or
#: ``file`` (an ``fsync`` of each file before it is renamed into place, as an
#: executor's workers always do).
SYNC_ENV = "RENDERER_FSYNC"


def _failed(task, error: str) -> FrameResult:
    return FrameResult(task["index"], task["frame"], "failed", task["label"], error=error, of=task.get("of", 1))


def _run_on(executor, tasks, finish, window: int) -> None:
    """Submit ``tasks`` to ``executor``, at most ``window`` at a time."""
    queue = deque(tasks)
    running: dict[cf.Future, dict] = {}
    try:
        while queue or running:
            while queue and len(running) < window:
                task = queue.popleft()
                running[executor.submit(run_task, task)] = task
            done, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
            for f in done:
                task = running.pop(f)
                exc = f.exception()
                finish(f.result() if exc is None else _failed(task, f"{type(exc).__name__}: {exc}"))
    except BaseException:
        for f in running:
            f.cancel()
        raise


def _run_on_pool(tasks, finish, workers: int, window: int) -> None:
    """A spawn process pool of ``workers``; a frame in flight when a worker dies is
    retried alone, and fails if its worker dies again."""
    import multiprocessing
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")

    def new_pool():
        return cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_init,
                                      initargs=(llvmpipe_threads(workers),))

    pool = new_pool()
    queue = deque(tasks)
    suspects: deque = deque()
    running: dict[cf.Future, dict] = {}
    try:
        while queue or suspects or running:
            if suspects:  # after a crash, one frame at a time until the culprit is found
                if not running:
                    task = suspects.popleft()
                    running[pool.submit(run_task, task)] = task
            else:
                while queue and len(running) < window:
                    task = queue.popleft()
                    running[pool.submit(run_task, task)] = task
            done, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
            broken = False
            for f in done:
                task = running.pop(f)
                exc = f.exception()
                if isinstance(exc, BrokenProcessPool):
                    broken = True
                    if task.get("_alone"):
                        finish(_failed(task, "the worker process died while rendering this frame "
                                             "(a crash in the OpenGL driver or the scene factory?)"))
                    else:
                        suspects.append({**task, "_alone": True})
                elif exc is not None:
                    finish(_failed(task, f"{type(exc).__name__}: {exc}"))
                else:
                    finish(f.result())
            if broken:
                for f, task in running.items():  # all of them died with the pool
                    suspects.append({**task, "_alone": True})
                running.clear()
                pool.shutdown(wait=False, cancel_futures=True)
                pool = new_pool()
                try:  # can a worker start at all? (not if it dies importing the caller's script)
                    pool.submit(_ping).result()
                except BrokenProcessPool:
                    for task in [*suspects, *queue]:
                        finish(_failed(task, "the worker processes die as they start (a script that calls "
                                             "render_many needs `if __name__ == '__main__':`, as spawned "
                                             "workers import it again)"))
                    suspects.clear(), queue.clear()
    except BaseException:
        # Interrupted: start nothing new, let the frames being rendered finish (their
        # files are written whole), then stop; a second interrupt stops the workers
        # at once (each removes its partial file as it goes).
        try:
            pool.shutdown(wait=True, cancel_futures=True)
        except BaseException:
            _terminate(pool)
            raise
        raise
    else:
        pool.shutdown(wait=True)


def _ping() -> bool:
    return True


def _terminate(pool) -> None:
    for proc in list(getattr(pool, "_processes", {}).values()):
        try:
            proc.terminate()
        except Exception:
            pass
    pool.shutdown(wait=False, cancel_futures=True)


# -------------------------------------------------------------------------------------
# Dask


class DaskUnavailableError(RendererError):
    """``--scheduler`` without Dask installed."""


def connect_scheduler(address: str, timeout: float = 30.0):
    """A ``dask.distributed.Client`` connected to the scheduler at ``address``
    (imported only here: Dask is the optional extra ``cse167-renderer[dask]``).
    ``address`` must be ``tcp://HOST:PORT`` (a name, an IPv4 address or a
    bracketed IPv6 one, and a port 1-65535), checked before anything connects."""
    check_scheduler_address(address)
    try:
        from distributed import Client
    except ImportError:
        raise DaskUnavailableError("a Dask scheduler needs dask.distributed: pip install 'cse167-renderer[dask]'") \
            from None
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise RendererError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None


_ADDRESS = re.compile(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252}[A-Za-z0-9])?):([0-9]{1,5})")


def check_scheduler_address(address) -> str:
    """``address`` if it is ``tcp://HOST:PORT``, else :class:`ArgumentError`."""
    import ipaddress

    m = _ADDRESS.fullmatch(address) if isinstance(address, str) else None
    ok = m is not None and 1 <= int(m.group(2)) <= 65535
    if ok and m.group(1).startswith("["):
        try:
            ipaddress.IPv6Address(m.group(1)[1:-1])
        except ValueError:
            ok = False
    if not ok:
        raise ArgumentError(f"--scheduler must be a Dask scheduler's address tcp://HOST:PORT (e.g. "
                            f"tcp://127.0.0.1:8786), got {_short(address)}")
    return address
