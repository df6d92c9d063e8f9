"""``transforms.json``, the camera file NeRF, instant-ngp and nerfstudio train from:
written from our cameras, and read back into them.

The layout (the original NeRF's, with the fields instant-ngp and nerfstudio add)::

    {"camera_model": "OPENCV", "fl_x": ..., "fl_y": ..., "cx": ..., "cy": ..., "w": 640, "h": 480,
     "k1": 0, "k2": 0, "p1": 0, "p2": 0, "camera_angle_x": ..., "camera_angle_y": ...,
     "aabb_scale": 1, "scale": ..., "offset": [...],
     "frames": [{"file_path": "images/0000.png", "transform_matrix": [[...4x4...]],
                 "depth_file_path": "depth/0000.png"}, ...]}

- ``transform_matrix`` is camera-to-world, in OpenGL's camera axes (x right, y up,
  looking down -z): exactly ``inverse(camera.view)`` for our cameras, whose eye
  space is OpenGL's.
- ``fl_x``, ``fl_y`` are focal lengths in pixels; ``cx``, ``cy`` the principal point
  in pixels from the image's top-left *corner* (a centred one is ``w / 2``,
  ``h / 2``), as instant-ngp and nerfstudio cast rays through pixel centres at
  ``+0.5``; OpenCV's calibrations (and :meth:`Camera.from_intrinsics`) put pixel
  centres at integers, half a pixel less. ``camera_angle_x`` is the horizontal
  field of view in radians (the original NeRF's only intrinsic).
- Intrinsics that differ between frames (a zoom) are written in each frame.
- Depth images (16-bit PNG, depth along the viewing axis times ``depth_scale``, 0
  where nothing was drawn) are named by ``depth_file_path`` (nerfstudio) and
  ``depth_path`` (instant-ngp), scaled back to scene units by
  ``depth_unit_scale_factor`` (nerfstudio) and ``integer_depth_scale`` (instant-ngp),
  both ``1 / depth_scale``.
- ``scale`` and ``offset`` (instant-ngp's, which maps ``position * scale + offset``
  into its unit cube) put the scene's bounding sphere in the middle of that cube;
  nerfstudio ignores them and normalises the poses itself.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, RendererError
from ..scene.camera import Camera

INTRINSICS = ("fl_x", "fl_y", "cx", "cy", "w", "h")


def intrinsics(camera: Camera, width: int, height: int, near: float = 1.0, far: float = 100.0) -> dict:
    """``fl_x``, ``fl_y``, ``cx``, ``cy`` (top-left-corner pixel coordinates), ``w``,
    ``h`` of a perspective or frustum camera rendering a ``width`` x ``height``
    image (read off its projection matrix, which any near/far gives alike)."""
    if camera.kind == "orthographic":
        raise ArgumentError("transforms.json holds pinhole cameras; an orthographic camera has no focal length")
    if camera.kind == "frustum" and camera.near is not None:
        near = camera.near
    p = camera.projection_matrix(width / height, near, far)
    return {"fl_x": float(p[0, 0] * width / 2.0), "fl_y": float(p[1, 1] * height / 2.0),
            "cx": float((1.0 - p[0, 2]) * width / 2.0), "cy": float((1.0 + p[1, 2]) * height / 2.0),
            "w": int(width), "h": int(height)}


def _angles(k: dict) -> dict:
    return {"camera_angle_x": 2.0 * math.atan(k["w"] / (2.0 * k["fl_x"])),
            "camera_angle_y": 2.0 * math.atan(k["h"] / (2.0 * k["fl_y"]))}


def transforms_dict(cameras, files, width: int, height: int, depth_files=None, depth_scale: float | None = None,
                    bounds=None) -> dict:
    """The ``transforms.json`` content for ``cameras`` and their image ``files``
    (paths as they should appear, relative to the file's folder)."""
    cameras, files = list(cameras), [str(f) for f in files]
    if len(cameras) != len(files):
        raise ArgumentError(f"{len(cameras)} cameras but {len(files)} image files")
    if depth_files is not None:
        depth_files = [str(f) for f in depth_files]
        if len(depth_files) != len(cameras):
            raise ArgumentError(f"{len(cameras)} cameras but {len(depth_files)} depth files")
    ks = [intrinsics(c, width, height) for c in cameras]
    shared = ks[0] if ks and all(_close(k, ks[0]) for k in ks) else None
    out: dict = {"camera_model": "OPENCV"}
    if shared is not None:
        out.update(shared)
        out.update(_angles(shared))
    else:
        out.update(w=int(width), h=int(height))
    out.update(k1=0.0, k2=0.0, p1=0.0, p2=0.0)
    if bounds is not None:
        b = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        center = (b[0] + b[1]) / 2.0
        radius = max(float(np.linalg.norm(b[1] - b[0])) / 2.0, 1e-9)
        scale = 0.5 / radius
        out.update(aabb_scale=1, scale=scale, offset=(0.5 - scale * center).tolist())
    if depth_files is not None:
        if depth_scale is None:
            raise ArgumentError("depth files need their depth_scale")
        out.update(depth_unit_scale_factor=1.0 / depth_scale, integer_depth_scale=1.0 / depth_scale)
    frames = []
    for i, (cam, f, k) in enumerate(zip(cameras, files, ks)):
        frame: dict = {"file_path": f, "transform_matrix": np.linalg.inv(cam.view).tolist()}
        if shared is None:
            frame.update(k)
            frame.update(_angles(k))
        if depth_files is not None:
            frame.update(depth_file_path=depth_files[i], depth_path=depth_files[i])
        frames.append(frame)
    out["frames"] = frames
    return out


def _close(a: dict, b: dict) -> bool:
    return all(abs(a[k] - b[k]) <= 1e-9 * max(1.0, abs(b[k])) for k in INTRINSICS)


def write_transforms(path, cameras, files, width: int, height: int, depth_files=None,
                     depth_scale: float | None = None, bounds=None) -> Path:
    """Write ``transforms.json`` (see :func:`transforms_dict`) atomically."""
    from ..io.files import atomic_write

    path = Path(path)
    text = json.dumps(transforms_dict(cameras, files, width, height, depth_files, depth_scale, bounds), indent=2)
    data = (text + "\n").encode("utf-8")
    atomic_write(path, lambda f: f.write(data), "transforms.json")
    return path


@dataclass
class NerfFrame:
    """One frame of a ``transforms.json``: our camera, its image and depth files
    (as written in the file, relative to its folder) and the image size."""

    camera: Camera
    file_path: str
    width: int
    height: int
    depth_file_path: str | None = None


def read_transforms(path, near: float = 0.1, far: float | None = None, max_bytes: int | None = None) -> list[NerfFrame]:
    """The frames of a ``transforms.json`` as our cameras: a
    :meth:`Camera.from_intrinsics` frustum (the half-pixel shift undone) placed by
    ``inverse(transform_matrix)``. ``near`` is the frustum's own near plane; ``far``
    of ``None`` is fitted to the scene when rendering. Files with only
    ``camera_angle_x`` (the original NeRF's) take a centred principal point and
    square pixels; ``w``/``h`` are then needed, or the size of the first image.

    The file is read as every file a scene names is (a regular file of at most
    ``max_bytes``, default the ``max_scene_bytes`` budget); an image it names (for
    its size, from its header only) must lie in the file's own folder tree, so a
    ``transforms.json`` cannot make this open ``/etc/passwd``. Any problem is one
    :class:`~renderer.errors.RendererError` naming the file and the frame."""
    from ..errors import FileAccessError
    from ..io.files import ReadPolicy, open_file, read_bytes
    from ..scene.budgets import DEFAULT_BUDGETS, raise_hint

    path = Path(path)
    limit = DEFAULT_BUDGETS.max_scene_bytes if max_bytes is None else max_bytes
    try:
        meta = json.loads(read_bytes(path, "transforms.json", limit, hint=raise_hint("max_scene_bytes")).decode("utf-8"))
    except FileAccessError as exc:
        raise RendererError(str(exc)) from None
    except RecursionError:
        raise RendererError(f"cannot read {path}: its JSON nests too deeply") from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise RendererError(f"cannot read {path}: {str(exc)[:200]}") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("frames"), list):
        raise RendererError(f"{path}: not a transforms.json (no frames list)")
    folder = ReadPolicy.confined([path.parent])
    out = []
    for i, frame in enumerate(meta["frames"]):
        try:
            if not isinstance(frame, dict):
                raise ValueError(f"a frame must be an object, got {type(frame).__name__}")
            k = {**meta, **frame}
            c2w = np.array(frame["transform_matrix"], dtype=np.float64)
            file_path = str(frame["file_path"])
            if c2w.shape != (4, 4) or not np.all(np.isfinite(c2w)):
                raise ValueError(f"transform_matrix must be 4x4 finite numbers, got shape {c2w.shape}")
            w, h = k.get("w"), k.get("h")
            if w is None or h is None:
                from PIL import Image

                try:
                    with open_file(path.parent / file_path, "image", policy=folder) as f, Image.open(f) as im:
                        w, h = im.size
                except FileAccessError as exc:
                    raise ValueError(str(exc)) from None
                except (OSError, SyntaxError) as exc:
                    raise ValueError(f"cannot read the size of {file_path}: {exc}") from None
            w, h = int(w), int(h)
            if "fl_x" in k:
                fx = float(k["fl_x"])
                fy = float(k.get("fl_y", fx))
            elif "camera_angle_x" in k:
                fx = w / (2.0 * math.tan(float(k["camera_angle_x"]) / 2.0))
                fy = h / (2.0 * math.tan(float(k["camera_angle_y"]) / 2.0)) if "camera_angle_y" in k else fx
            else:
                raise RendererError(f"{path}: frame {i} has no intrinsics (fl_x or camera_angle_x)")
            cx, cy = float(k.get("cx", w / 2.0)), float(k.get("cy", h / 2.0))
            cam = Camera.from_intrinsics(fx, fy, cx - 0.5, cy - 0.5, w, h, near=near,
                                         far=100.0 if far is None else far)
            cam.far = far
            cam.set_view(np.linalg.inv(c2w))
        except RendererError as exc:
            message = str(exc)
            raise RendererError(message if message.startswith(str(path)) else f"{path}: frame {i}: {message}") \
                from None
        except KeyError as exc:
            raise RendererError(f"{path}: frame {i}: no {exc}") from None
        except (TypeError, ValueError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
            raise RendererError(f"{path}: frame {i}: {exc}") from None
        depth = frame.get("depth_file_path", frame.get("depth_path"))
        out.append(NerfFrame(cam, file_path, w, h, None if depth is None else str(depth)))
    return out
