"""Several outputs of one frame: colour, depth, distance along the ray, normals,
instance ids and classes (:class:`RenderResult`), and how ids and classes are
given to the objects of a scene.

Output names are plain strings (:data:`OUTPUTS`), the same in the Python API and
on the command line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..scene.camera import Camera

OUTPUTS = ("color", "depth", "distance", "normals", "instance", "segmentation", "radiance", "albedo")
GEOMETRY_OUTPUTS = ("depth", "distance", "normals", "instance", "segmentation")  # drawn by GeometryPass
PATH_OUTPUTS = ("radiance", "albedo")  # the path tracer's own
NORMAL_SPACES = ("camera", "world", "opencv")
BACKGROUND_ID = -1


def output_paths(image_path, names) -> dict:
    """Where :meth:`RenderResult.save` (and ``renderer render --outputs``) writes
    each output, from the colour image's path ``OUT.png``: colour at ``OUT.png``,
    every other output NAME at ``OUT.NAME.npy``, the camera at ``OUT.camera.json``."""
    out = Path(image_path)
    base = out.with_suffix("") if out.suffix else out
    paths = {n: (out if n == "color" else base.with_name(f"{base.name}.{n}.npy")) for n in names}
    paths["camera"] = base.with_name(f"{base.name}.camera.json")
    return paths


def check_outputs(outputs) -> tuple[str, ...]:
    """The output names asked for, in order, each once: a sequence of names or one
    comma-separated string (``"color,depth"``)."""
    if isinstance(outputs, str):
        names = [n.strip() for n in outputs.split(",") if n.strip()]
    else:
        try:
            names = list(outputs)
        except TypeError:
            raise ArgumentTypeError(f"outputs must be a sequence of names, got {type(outputs).__name__}") from None
    if not names:
        raise ArgumentError(f"outputs must name at least one of {', '.join(OUTPUTS)}")
    for n in names:
        if n not in OUTPUTS:
            raise ArgumentError(f"unknown output {n!r}; expected any of {', '.join(OUTPUTS)}")
    return tuple(dict.fromkeys(names))


def instance_ids(drawables) -> tuple[tuple[int, ...], dict]:
    """The instance id of every drawable, and ``{id: node}``.

    A drawable takes the ``id`` of the nearest node on its path that has one (its
    own, else an ancestor's, so one id labels a whole subtree). The others are
    numbered in traversal order: from 0 when no node has an id, else from one
    above the largest id given, so that ids never collide."""
    given = []
    for d in drawables:
        owner = next((n for n in reversed(d.path or (d.node,)) if n.id is not None), None)
        given.append(owner)
    explicit = [n.id for n in given if n is not None]
    next_id = max(explicit) + 1 if explicit else 0
    ids, nodes = [], {}
    for d, owner in zip(drawables, given):
        if owner is not None:
            ids.append(owner.id)
            nodes.setdefault(owner.id, owner)
        else:
            ids.append(next_id)
            nodes[next_id] = d.node
            next_id += 1
    return tuple(ids), nodes


def drawable_classes(drawables, classes) -> tuple[int, ...]:
    """The class of every drawable from ``classes``, a dict whose keys are nodes
    or node names and whose values are whole numbers >= 0: the nearest node on a
    drawable's path found in it (by identity, then by name) gives the class; -1
    where none is."""
    if not isinstance(classes, dict):
        raise ArgumentTypeError(f"classes must be a dict of node (or node name) -> class number, "
                                f"got {type(classes).__name__}")
    by_node, by_name = {}, {}
    for key, value in classes.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2**31 - 1:
            raise ArgumentError(f"classes: the class of {key!r} must be a whole number >= 0, got {value!r}")
        if isinstance(key, str):
            by_name[key] = int(value)
        elif hasattr(key, "children") and hasattr(key, "matrix"):
            by_node[id(key)] = int(value)
        else:
            raise ArgumentTypeError(f"classes: keys must be Nodes or node names, got {type(key).__name__}")
    out = []
    for d in drawables:
        c = BACKGROUND_ID
        for n in reversed(d.path or (d.node,)):
            if id(n) in by_node:
                c = by_node[id(n)]
                break
            if n.name is not None and n.name in by_name:
                c = by_name[n.name]
                break
        out.append(c)
    return tuple(out)


def segmentation_image(instance: np.ndarray, ids, classes) -> np.ndarray:
    """Classes per pixel from the instance image: each drawable's id maps to its
    class (all drawables sharing an id must share a class), -1 elsewhere."""
    table: dict[int, int] = {}
    for i, c in zip(ids, classes):
        if table.setdefault(i, c) != c:
            raise ArgumentError(f"objects with instance id {i} are given different classes ({table[i]} and {c})")
    out = np.full(instance.shape, BACKGROUND_ID, dtype=np.int32)
    if table:
        keys = np.array(sorted(table), dtype=np.int64)
        values = np.array([table[k] for k in keys], dtype=np.int32)
        drawn = instance >= 0
        out[drawn] = values[np.searchsorted(keys, instance[drawn])]
    return out


def normals_in(normals_eye: np.ndarray, covered: np.ndarray, space: str, view: np.ndarray) -> np.ndarray:
    """Unit eye-space (OpenGL camera) normals in ``space``: ``camera`` (as they are),
    ``opencv`` (the camera frame with y down and z forward) or ``world`` (through
    the inverse of the view's rotation); zero where nothing was drawn."""
    if space == "camera":
        return normals_eye
    if space == "opencv":
        return normals_eye * np.float32([1.0, -1.0, -1.0])
    # Normals go from world to eye by inverse(V3)^T, so back by V3^T.
    n = normals_eye.astype(np.float64) @ view[:3, :3]
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    n[~covered] = 0.0
    return n.astype(np.float32)


@dataclass
class RenderResult:
    """The outputs of one frame (each ``None`` unless asked for):

    * ``color``: (H, W, 4) uint8, top row first, as :meth:`OffscreenRenderer.render`;
    * ``depth``: (H, W) float32 eye-space depth (``-z_eye``, scene units), ``inf``
      where nothing was drawn;
    * ``distance``: (H, W) float32 distance along the ray from the eye (for an
      orthographic camera, from the image plane: the depth);
    * ``normals``: (H, W, 3) float32 unit normals in ``normal_space``, 0 where
      nothing was drawn;
    * ``instance``: (H, W) int32 instance ids, -1 for the background;
    * ``segmentation``: (H, W) int32 classes, -1 for the background and for objects
      without a class;
    * ``radiance`` (``method="pathtrace"`` only): (H, W, 3) float32 linear radiance,
      unclamped, not tone mapped: the mean of ``spp`` samples over each pixel's area
      (premultiplied by coverage over a transparent background; denoised with
      ``denoise=True``); ``color`` is made from it;
    * ``albedo`` (``method="pathtrace"`` only): (H, W, 3) float32, the first hit's base
      colour, the mean over the same samples.

    Depth, distance, normals, ids and classes are drawn single-sampled, so each pixel holds the value
    of the nearest surface at its centre, and ids and classes are exact integers.
    ``instances`` maps each id to its node; ``camera``, ``near``, ``far`` are the
    camera the frame was seen through; :meth:`camera_record` is what a JSON sidecar
    holds; ``method`` is the method that drew the frame (``raster``, ``raytrace``)."""

    width: int
    height: int
    camera: Camera
    near: float
    far: float
    outputs: tuple
    normal_space: str = "camera"
    color: np.ndarray | None = None
    depth: np.ndarray | None = None
    distance: np.ndarray | None = None
    normals: np.ndarray | None = None
    instance: np.ndarray | None = None
    segmentation: np.ndarray | None = None
    instances: dict = field(default_factory=dict)
    method: str = "raster"  # which method drew the frame
    radiance: np.ndarray | None = None
    albedo: np.ndarray | None = None
    spp: int | None = None  # samples per pixel a path-traced frame took
    seconds: float | None = None  # and the time its passes took

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.outputs:
            raise KeyError(f"{name!r} was not rendered; this result has {', '.join(self.outputs)}")
        return getattr(self, name)

    def intrinsics(self) -> np.ndarray:
        """The OpenCV ``K`` of this frame's camera and size."""
        return self.camera.intrinsics(self.width, self.height)

    def camera_record(self) -> dict:
        """The camera (:meth:`Camera.record` with the frame's near/far) and the
        instance table ``[{"id", "name", "mesh"}]``, for a JSON sidecar."""
        record = self.camera.record(self.width, self.height, self.near, self.far)
        record["instances"] = [{"id": i, "name": node.name, "mesh": getattr(node.mesh, "name", None)}
                               for i, node in sorted(self.instances.items())]
        record["normal_space"] = self.normal_space
        record["outputs"] = list(self.outputs)
        return record

    def save(self, image_path, root=None) -> dict:
        """Write every output beside ``image_path`` (see :func:`output_paths`): colour
        as PNG (RGB), depth, distance and normals as float32 ``.npy``, instance and
        segmentation as int32 ``.npy``, and the camera as JSON
        (:meth:`camera_record`), after checking every path; all of them or none
        (:func:`renderer.io.files.write_outputs`). The colour image's format follows
        its extension; every file inside the folder ``root``, where given. Returns
        ``{name: path}``."""
        from ..io.files import OutputTarget, check_output, confined_root, write_outputs
        from ..io.images import check_output_paths, image_encoder
        from ..io.sidecar import json_text, npy_bytes

        if not isinstance(image_path, (str, os.PathLike)):
            raise ArgumentTypeError(f"save() takes the colour image's path (a str or a path), "
                                    f"got {type(image_path).__name__}")
        paths = output_paths(image_path, self.outputs)
        check_output_paths(paths.values(), root)
        real_root = confined_root(root)
        items = []
        for name in self.outputs:
            if name == "color":
                target = check_output(paths[name], "colour output", root=root)
                items.append((target, image_encoder(target, self.color[:, :, :3])))
            else:
                items.append((OutputTarget(paths[name], "npy", name, real_root),
                              _writer(npy_bytes(getattr(self, name)))))
        items.append((OutputTarget(paths["camera"], "json", "camera", real_root),
                      _writer(json_text(self.camera_record()).encode("utf-8"))))
        write_outputs(items)
        return paths

    def images(self) -> dict:
        """Every output as an 8-bit picture to look at (depth and distance grey,
        near bright; normals as (n + 1) / 2; ids and classes in distinct colours)."""
        from ..io import visualize

        pictures = {}
        for name in self.outputs:
            value = getattr(self, name)
            if name == "color":
                pictures[name] = value
            elif name in ("depth", "distance"):
                pictures[name] = visualize.depth_picture(value)
            elif name == "normals":
                pictures[name] = visualize.normals_picture(value)
            elif name in PATH_OUTPUTS:
                c = np.clip(value, 0.0, 1.0)
                c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
                pictures[name] = np.round(c * 255).astype(np.uint8)
            else:
                pictures[name] = visualize.label_picture(value)
        return pictures

    def _repr_png_(self) -> bytes:
        """Jupyter shows the outputs side by side."""
        from ..io import visualize

        return visualize.png_bytes(visualize.strip(list(self.images().values())))

    def __repr__(self) -> str:
        return f"<RenderResult {self.width}x{self.height} outputs={','.join(self.outputs)}>"


def _writer(data: bytes):
    return lambda f: f.write(data)
