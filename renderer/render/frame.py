"""One frame as plain data: the matrices, the objects and the lights of a scene
seen through a camera, made once per frame and drawn by every pass of it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..scene.camera import Camera
from ..scene.framing import resolve_camera
from ..scene.graph import Drawable, PlacedLight, Scene
from ..scene.light import MAX_LIGHTS


@dataclass
class Frame:
    """``object_view`` is the model-view of geometry's world space (view @
    object_transform); lights are placed by ``view`` alone. ``object_transform``
    is kept (None: the identity) for what depends on the geometry but not on the
    camera (shadow maps)."""

    view: np.ndarray
    projection: np.ndarray
    drawables: list[Drawable]
    lights: list[PlacedLight]
    background: tuple
    object_view: np.ndarray
    object_transform: np.ndarray | None = None


def setup_frame(scene: Scene, camera: Camera | None, aspect: float, object_transform=None) -> Frame:
    """Everything about one frame that does not depend on the object drawn.

    ``object_transform`` (4x4) is applied to geometry between the view and the
    scene (model-view = view @ object_transform @ world) but not to lights, as the
    course's HW2 viewer applies its translate/scale controls."""
    if not isinstance(scene, Scene):
        raise ArgumentTypeError(f"scene must be a renderer.Scene, got {type(scene).__name__}")
    if camera is not None and not isinstance(camera, Camera):
        raise ArgumentTypeError(f"camera must be a renderer.Camera or None, got {type(camera).__name__}"
                                + (" (a view matrix goes in Camera(...).set_view(matrix))"
                                   if isinstance(camera, np.ndarray) else ""))
    if object_transform is not None:
        object_transform = np.asarray(object_transform, dtype=np.float64)
        if object_transform.shape != (4, 4) or not np.all(np.isfinite(object_transform)):
            raise ArgumentError(f"object_transform must be a finite 4x4 matrix, got shape {object_transform.shape}")
    drawables, lights, cameras = scene.collect()
    if len(lights) > MAX_LIGHTS:
        raise ArgumentError(f"the scene has {len(lights)} lights; at most {MAX_LIGHTS} are supported")
    view, projection = resolve_camera(scene, camera, aspect, drawables, cameras)
    object_view = view if object_transform is None else view @ object_transform
    return Frame(view, projection, drawables, lights, scene.background, object_view, object_transform)
