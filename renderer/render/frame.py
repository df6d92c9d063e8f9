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
from .culling import cull_back_faces, mirrored, outside_frustum


@dataclass
class Frame:
    """``object_view`` is the model-view of geometry's world space (view @
    object_transform); lights are placed by ``view`` alone. ``drawables`` are the
    objects to draw (those inside the view frustum), with, per object, its
    ``model_views`` (N, 4, 4), whether its back faces are culled (``cull_back``)
    and whether its model-view mirrors it (``mirrored``); ``skipped`` counts the
    objects outside the frustum. ``object_transform`` (None: the identity) and
    ``scene_drawables`` (every object, in the frustum or not) are kept for what
    depends on the geometry but not on the camera: shadow maps, the ray tracer."""

    view: np.ndarray
    projection: np.ndarray
    drawables: list[Drawable]
    lights: list[PlacedLight]
    background: tuple
    object_view: np.ndarray
    model_views: np.ndarray
    cull_back: np.ndarray
    mirrored: np.ndarray
    skipped: int = 0
    object_transform: np.ndarray | None = None
    scene_drawables: list[Drawable] | None = None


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
    return view_frame(view, projection, drawables, lights, scene.background, object_transform)


def view_frame(view: np.ndarray, projection: np.ndarray, drawables: list[Drawable], lights: list[PlacedLight],
               background, object_transform=None) -> Frame:
    """The frame of ``drawables`` seen through ``view`` and ``projection`` (a
    camera's, or a light's for its shadow map): those in the frustum, their
    model-views and culling."""
    object_view = view if object_transform is None else view @ object_transform
    every = drawables
    model_views = object_view @ np.array([d.world for d in drawables]) if drawables else np.zeros((0, 4, 4))
    outside = outside_frustum(drawables, model_views, projection)
    if outside.any():
        drawables = [d for d, out in zip(drawables, outside) if not out]
        model_views = model_views[~outside]
    return Frame(view, projection, drawables, lights, background, object_view, model_views,
                 cull_back_faces(drawables, model_views, projection), mirrored(model_views), int(outside.sum()),
                 object_transform, every)
