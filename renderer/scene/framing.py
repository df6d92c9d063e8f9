"""Which camera a frame is seen through, and the near/far planes that enclose the
scene: pure numpy, shared by every renderer, the viewer and stereo. A scene with
no camera of its own, rendered without one, is framed by :meth:`Camera.fit` (and
lit by a headlight when it has no light either), as PyVista frames a plot."""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import RendererError, RendererWarning
from .camera import Camera
from .graph import Drawable, PlacedLight, Scene
from .light import DirectionalLight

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


def default_camera(drawables: list[Drawable], aspect: float | None = None) -> Camera:
    """The camera of a frame of a scene that has none and was given none:
    :meth:`Camera.fit` to the drawables' bounds from its default direction (the
    diagonal (1, 1, 1), y up, 45 degrees), near and far fitted; an empty scene is
    seen from (0, 0, 1)."""
    if not drawables:
        return Camera.perspective(near=None, far=None).look_at((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    corners = np.concatenate([(d.mesh.corners() @ d.world.T)[:, :3] for d in drawables])
    return Camera.fit(np.stack([corners.min(axis=0), corners.max(axis=0)]), aspect=aspect)


def headlight(camera: Camera) -> PlacedLight:
    """The light of a frame with a default camera and no light: a white
    directional light from the eye (a headlight), placed at the camera."""
    return PlacedLight(DirectionalLight((0.0, 0.0, 1.0), (1.0, 1.0, 1.0)), np.linalg.inv(camera.view))


def frame_view(scene: Scene, camera: Camera | None, drawables: list[Drawable], lights: list[PlacedLight],
               cameras, aspect: float | None = None,
               object_transform=None) -> tuple[Camera, float, float, list[PlacedLight]]:
    """:func:`frame_camera`, and the frame's lights: the scene's, or, where the
    camera is the :func:`default_camera` (none given, none in the scene) and the
    scene has no light, :func:`headlight`."""
    defaulted = camera is None and scene.camera is None and not cameras
    camera, near, far = frame_camera(scene, camera, drawables, cameras, object_transform, aspect)
    if defaulted and not lights:
        lights = [headlight(camera)]
    return camera, near, far, lights


def check_in_view(camera: Camera, drawables: list[Drawable], object_transform=None) -> None:
    """Warn (:class:`~renderer.errors.RendererWarning`) when every object of a
    frame is outside the view because its view matrix, set with
    :meth:`Camera.set_view`, is most likely a camera-to-world pose (the scene's
    centre is behind the camera, and in front of the pose's inverse)."""
    if not drawables or camera.center is not None:
        return
    corners = np.concatenate([(d.mesh.corners() @ d.world.T)[:, :3] for d in drawables])
    centre = np.append((corners.min(axis=0) + corners.max(axis=0)) / 2.0, 1.0)
    if object_transform is not None:
        centre = object_transform @ centre
    seen = camera.view @ centre
    as_pose = np.linalg.inv(camera.view) @ centre
    if seen[2] >= 0.0 and as_pose[2] < 0.0:
        warnings.warn("nothing is in view: the scene is behind the camera. Camera.set_view takes a world-to-eye "
                      "matrix; this one looks like a camera-to-world pose (as pyrender, Open3D and NeRF give): "
                      "use Camera.from_pose(pose) or camera.set_pose(pose)", RendererWarning, stacklevel=2)


def frame_camera(scene: Scene, camera: Camera | None, drawables: list[Drawable],
                 cameras, object_transform=None, aspect: float | None = None) -> tuple[Camera, float, float]:
    """The camera a frame is seen through (the one given, else
    :func:`scene_camera`, else :func:`default_camera` for an image of ``aspect``)
    and its near and far planes (``None`` fitted to the drawables, placed as the
    frame draws them: through ``object_transform``, where given, between the view
    and the world)."""
    if camera is None:
        if scene.camera is None and not cameras:
            camera = default_camera(drawables, aspect)
        else:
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
