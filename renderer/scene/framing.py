"""Which camera a frame is seen through, and the near/far planes that enclose the
scene: pure numpy, shared by every renderer, the viewer and stereo."""

from __future__ import annotations

import numpy as np

from ..errors import RendererError
from .camera import Camera
from .graph import Drawable, Scene

NO_CAMERA = "nothing to look through: pass a Camera, or give the scene one (a `camera` line)"


def scene_camera(scene: Scene, cameras=None) -> Camera:
    """The camera a frame of ``scene`` is seen through when none is given: the
    scene's own (from its file), else its first camera node, placed by the node's
    world matrix (view = camera.view @ inverse(world)). ``cameras`` is the
    ``(camera, world)`` list of :meth:`Scene.collect`, if the caller has it."""
    if scene.camera is not None:
        return scene.camera
    if cameras is None:
        _, _, cameras = scene.collect()
    if not cameras:
        raise RendererError(NO_CAMERA)
    camera, world = cameras[0]
    placed = Camera(camera.kind, fovy=camera.fovy, aspect=camera.aspect, near=camera.near, far=camera.far,
                    xmag=camera.xmag, ymag=camera.ymag, bounds=camera.bounds)
    return placed.set_view(camera.view @ np.linalg.inv(world))


def resolve_camera(scene: Scene, camera: Camera | None, aspect: float, drawables: list[Drawable],
                   cameras) -> tuple[np.ndarray, np.ndarray]:
    """View and projection matrices for a frame: of the camera given, else of
    :func:`scene_camera`; ``near``/``far`` of ``None`` fitted to the drawables."""
    camera, near, far = frame_camera(scene, camera, drawables, cameras)
    return camera.view, camera.projection_matrix(aspect, near, far)


def frame_camera(scene: Scene, camera: Camera | None, drawables: list[Drawable],
                 cameras, object_transform=None) -> tuple[Camera, float, float]:
    """The camera a frame is seen through (the one given, else
    :func:`scene_camera`) and its near and far planes (``None`` fitted to the
    drawables, placed as the frame draws them: through ``object_transform``, where
    given, between the view and the world)."""
    if camera is None:
        camera = scene_camera(scene, cameras)
    near, far = camera.near, camera.far
    if near is None or far is None:
        geometry_view = camera.view if object_transform is None else camera.view @ object_transform
        near, far = fit_depth_range(geometry_view, drawables, near, far)
    return camera, near, far


def fit_depth_range(view: np.ndarray, drawables: list[Drawable], near=None, far=None) -> tuple[float, float]:
    """Near and far planes that enclose the scene's bounding boxes in eye space."""
    zs = []
    for d in drawables:
        zs.append(-(d.mesh.corners() @ (view @ d.world).T)[:, 2])
    if not zs:
        return near or 0.1, far or 100.0
    depth = np.concatenate(zs)
    far_fit = max(float(depth.max()) * 1.01, 1e-3)
    near_fit = float(depth.min()) * 0.99
    near_fit = near_fit if near_fit > far_fit * 1e-4 else far_fit * 1e-4
    return (near if near is not None else near_fit), (far if far is not None else far_fit)
