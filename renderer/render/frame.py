"""One frame as plain data: the matrices, the objects and the lights of a scene
seen through a camera, made once per frame and drawn by every pass of it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError
from ..scene.camera import Camera
from ..scene.framing import check_in_view, frame_view
from ..scene.graph import Drawable, PlacedLight, Scene
from ..scene.light import MAX_LIGHTS
from .culling import cull_back_faces, culling_rule, mirrored, outside_frustum
from .material_kinds import kind_of


@dataclass
class Frame:
    """``object_view`` is the model-view of geometry's world space (view @
    object_transform); lights are placed by ``view`` alone. ``drawables`` are the
    objects to draw (those inside the view frustum), with, per object, its
    ``model_views`` (N, 4, 4), whether its back faces are culled (``cull_back``)
    and whether its model-view mirrors it (``mirrored``); ``skipped`` counts the
    objects outside the frustum. Blended objects (``blended``) come after the
    opaque ones, sorted back to front by the eye-space depth of their bounding
    boxes' centres. ``object_transform`` (None: the identity) is kept for what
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
    camera: Camera | None = None  # the camera seen through, and its near/far planes
    near: float | None = None
    far: float | None = None
    scene_drawables: list | None = None  # every drawable of the scene, in traversal order, seen or not
    visible: np.ndarray | None = None  # for each of ``drawables``, its index in ``scene_drawables``
    blended: np.ndarray | None = None  # per object: blended over what is behind (None: nothing is)
    background_alpha: float = 1.0
    environment: object = None  # the scene's Environment, or None
    object_transform: np.ndarray | None = None
    maxdepth: int | None = None  # the scene's ray recursion depth (None: HW3's default)
    # What every pass of this frame shares, worked out by the first that needs it (the
    # lights' uniform block, the normal matrices): once a frame, not once a pass. Not
    # copied by dataclasses.replace, whose frame may hold other objects.
    cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)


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
    camera, near, far, lights = frame_view(scene, camera, drawables, lights, cameras, aspect, object_transform)
    view, projection = camera.view, camera.projection_matrix(aspect, near, far)
    object_view = view if object_transform is None else view @ object_transform
    model_views = object_view @ np.array([d.world for d in drawables]) if drawables else np.zeros((0, 4, 4))
    if not np.all(np.abs(model_views) <= 3.4e38):  # they are drawn as float32
        raise ArgumentError("an object's model-view matrix is beyond single precision (about 3.4e38): "
                            "a scale or translation too large to draw")
    everything = drawables
    corners, rules, flags = _object_table(drawables)
    outside = outside_frustum(drawables, model_views, projection, corners)
    visible = np.flatnonzero(~outside) if len(drawables) else np.zeros(0, np.int64)
    if len(drawables) and outside.all():
        check_in_view(camera, drawables, object_transform)  # a pose given as a view matrix?
    if outside.any():
        drawables = [d for d, out in zip(drawables, outside) if not out]
        model_views, corners, rules, flags = model_views[~outside], corners[~outside], rules[~outside], flags[~outside]
    blended = None
    order = blended_last(drawables, model_views, flags)
    if order is not None:
        drawables = [drawables[i] for i in order]
        model_views, visible, corners, rules, blended = (model_views[order], visible[order], corners[order],
                                                         rules[order], flags[order])
    return Frame(view, projection, drawables, lights, scene.background, object_view, model_views,
                 cull_back_faces(drawables, model_views, projection, corners, rules), mirrored(model_views),
                 int(outside.sum()),
                 camera, near, far, everything, visible, blended, getattr(scene, "background_alpha", 1.0),
                 getattr(scene, "environment", None), object_transform, getattr(scene, "maxdepth", None))


def light_frame(frame: Frame, view: np.ndarray, projection: np.ndarray) -> Frame:
    """Every object of ``frame``'s scene (seen by its camera or not) seen from a
    light's ``view`` and ``projection``, for its shadow map: those in the light's
    frustum, their model-views and culling; no lights, nothing blended."""
    drawables = frame.scene_drawables if frame.scene_drawables is not None else frame.drawables
    object_view = view if frame.object_transform is None else view @ frame.object_transform
    model_views = object_view @ np.array([d.world for d in drawables]) if drawables else np.zeros((0, 4, 4))
    outside = outside_frustum(drawables, model_views, projection)
    if outside.any():
        drawables = [d for d, out in zip(drawables, outside) if not out]
        model_views = model_views[~outside]
    return Frame(view, projection, drawables, [], frame.background, object_view, model_views,
                 cull_back_faces(drawables, model_views, projection), mirrored(model_views), int(outside.sum()),
                 object_transform=frame.object_transform)


def _object_table(drawables: list[Drawable]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the frame's tests read of every object, in one pass over them: its
    bounding-box corners (N, 8, 4), its :func:`culling_rule` (N,) and whether it
    is blended (N,)."""
    if not drawables:
        return np.zeros((0, 8, 4)), np.zeros(0, np.int8), np.zeros(0, bool)
    corners, rules, flags = [], [], []
    for d in drawables:
        corners.append(d.mesh.corners())
        rules.append(culling_rule(d))
        flags.append(kind_of(d.material).blends(d.material))
    return np.stack(corners), np.array(rules, np.int8), np.array(flags, bool)


def blended_last(drawables: list[Drawable], model_views: np.ndarray, flags: np.ndarray) -> np.ndarray | None:
    """The order to draw the drawables in (indices), given whether each is
    blended (``flags``): the opaque ones as they come, then the blended ones,
    farthest first (eye-space depth of the bounding box centre, ties in scene
    order); None when no object is blended (the order is then untouched)."""
    if not flags.any():
        return None
    centres = np.array([d.mesh.bounds().mean(axis=0) for d in drawables])
    depth = np.einsum("nj,nj->n", model_views[:, 2, :3], centres) + model_views[:, 2, 3]  # z_eye, < 0 in front
    opaque = np.flatnonzero(~flags)
    late = np.flatnonzero(flags)
    late = late[np.argsort(depth[late], kind="stable")]  # most negative z (farthest) first
    return np.concatenate([opaque, late])
