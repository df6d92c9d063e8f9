"""The viewer's orbit camera, as pure numpy: a virtual trackball (the surface under
the cursor follows it), pan and zoom about a pivot. No window and no OpenGL."""

from __future__ import annotations

import math

import numpy as np
from pyrr import matrix33, quaternion

from ..math import transforms
from ..scene.camera import Camera
from ..scene.framing import scene_camera
from ..errors import RendererError
from ..scene.graph import Scene

ZOOM_PER_STEP = 0.9  # one scroll step up brings the camera 10 % closer

def trackball_point(x: float, y: float, width: float, height: float) -> np.ndarray:
    """A window position (screen coordinates, y down) on the virtual trackball: a
    unit sphere filling the shorter side of the window, continued outside by
    Bell's hyperbolic sheet, in eye coordinates (x right, y up, z towards the
    viewer); returned as a unit vector."""
    r = min(width, height) / 2.0
    px = (x - width / 2.0) / r
    py = (height / 2.0 - y) / r
    d2 = px * px + py * py
    pz = math.sqrt(1.0 - d2) if d2 <= 0.5 else 0.5 / math.sqrt(d2)
    p = np.array([px, py, pz])
    return p / np.linalg.norm(p)


def trackball_rotation(x0, y0, x1, y1, width, height) -> np.ndarray:
    """The 3x3 eye-space rotation that turns the trackball point under (x0, y0)
    into the point under (x1, y1): the surface under the cursor follows it."""
    p0 = trackball_point(x0, y0, width, height)
    p1 = trackball_point(x1, y1, width, height)
    axis = np.cross(p0, p1)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return np.eye(3)
    angle = math.atan2(s, float(np.dot(p0, p1)))
    return quaternion_matrix(quaternion.create_from_axis_rotation(axis / s, angle))


def quaternion_matrix(q) -> np.ndarray:
    """The 3x3 rotation (column vectors, as ``transforms.rotate``) of a unit
    quaternion in pyrr's (x, y, z, w) order."""
    return np.asarray(matrix33.create_from_quaternion(q), dtype=np.float64)


class OrbitCamera:
    """A camera orbiting a pivot: view = translate(0, 0, -distance) @ rotation @
    translate(-pivot). Pure numpy; the orientation is kept as a unit quaternion
    (pyrr), so any number of drags compose without drifting from a rotation.

    Started from the scene's own camera where it has one (the same view exactly,
    pivoting about the point of its line of sight at the depth of the scene's
    centre), else looking down -z at the centre of the scene's bounds from a
    distance at which the bounding sphere fills the height of the view."""

    def __init__(self, pivot, distance: float, rotation=None, fovy: float = 45.0, near: float | None = None,
                 far: float | None = None, aspect: float | None = None, radius: float = 1.0):
        self.fovy = float(fovy)
        self.near, self.far, self.aspect = near, far, aspect
        self.radius = float(radius)
        self._home = (np.array(pivot, dtype=np.float64).reshape(3), float(distance),
                      np.eye(3) if rotation is None else np.array(rotation, dtype=np.float64).reshape(3, 3))
        self.reset()

    @classmethod
    def from_scene(cls, scene: Scene, camera: Camera | None = None) -> "OrbitCamera":
        """Started from ``camera`` (default: the scene's own, as the class says)."""
        bounds = scene.bounds()
        if bounds is None:
            centre, radius = np.zeros(3), 1.0
        else:
            centre = bounds.mean(axis=0)
            radius = max(float(np.linalg.norm(bounds[1] - bounds[0])) / 2.0, 1e-6)
        try:
            cam = camera if camera is not None else scene_camera(scene)
        except RendererError:
            cam = None
        if cam is not None:
            view = np.asarray(cam.view, dtype=np.float64)
            rot = view[:3, :3]
            eye = np.linalg.inv(view)[:3, 3]
            forward = -rot[2]
            depth = float(np.dot(centre - eye, forward))
            if depth <= radius * 1e-3:
                depth = float(np.linalg.norm(centre - eye)) or radius
            fovy = cam.fovy if cam.kind == "perspective" else 45.0
            return cls(eye + forward * depth, depth, rot, fovy, cam.near, cam.far, cam.aspect, radius)
        fovy = 45.0
        distance = radius / math.sin(math.radians(fovy) / 2.0)
        return cls(centre, distance, np.eye(3), fovy, None, None, None, radius)

    def reset(self) -> None:
        pivot, distance, rotation = self._home
        self.pivot = pivot.copy()
        self.distance = distance
        self.orientation = quaternion.create_from_matrix(rotation)

    @property
    def rotation(self) -> np.ndarray:
        """The view's 3x3 rotation (world to eye)."""
        return quaternion_matrix(self.orientation)

    def view_matrix(self) -> np.ndarray:
        r = np.eye(4)
        r[:3, :3] = self.rotation
        return transforms.translate(0.0, 0.0, -self.distance) @ r @ transforms.translate(*(-self.pivot))

    def camera(self) -> Camera:
        cam = Camera.perspective(self.fovy, aspect=self.aspect, near=self.near, far=self.far)
        return cam.set_view(self.view_matrix())

    def rotate(self, eye_rotation) -> None:
        """Turn the scene about the pivot by a 3x3 rotation given in eye space
        (applied after the current one)."""
        turn = quaternion.create_from_matrix(np.asarray(eye_rotation, dtype=np.float64)[:3, :3])
        self.orientation = quaternion.normalize(quaternion.cross(turn, self.orientation))

    def drag(self, x0, y0, x1, y1, width, height) -> None:
        """A trackball drag in a window of ``width`` x ``height`` screen units."""
        self.rotate(trackball_rotation(x0, y0, x1, y1, width, height))

    def pan(self, dx: float, dy: float, height: float) -> None:
        """Move the view so that the pivot's plane follows a cursor moved by
        (dx, dy) screen units (y down) in a window ``height`` units tall."""
        per_unit = 2.0 * self.distance * math.tan(math.radians(self.fovy) / 2.0) / height
        rotation = self.rotation
        right, up = rotation[0], rotation[1]
        self.pivot = self.pivot - dx * per_unit * right + dy * per_unit * up

    def zoom(self, steps: float) -> None:
        """Positive steps move closer (by ``ZOOM_PER_STEP`` each), negative away."""
        self.distance = max(self.distance * ZOOM_PER_STEP ** steps, self.radius * 1e-4)
