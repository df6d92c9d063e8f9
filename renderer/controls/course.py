"""The keyboard controls of the course's HW2 scene viewer, as pure numpy.

:class:`CourseControls` keeps the state the HW2 skeleton keeps in ``variables.h``
(``eye``, ``up``, ``amount``, ``transop``, ``tx``, ``ty``, ``sx``, ``sy``) and changes
it as the skeleton's ``keyboard()`` and ``specialKey()`` in ``main.cpp`` do, with
``Transform::left`` and ``Transform::up`` as the course's solutions implement them:

* arrows in **view** mode (the default) turn the eye about the origin by ``amount``
  degrees: left/right call ``left(+amount)``/``left(-amount)``, which rotate the eye
  about the up vector (counter-clockwise, right-handed, as ``glRotate``); up/down
  call ``up(+amount)``/``up(-amount)``, which rotate the eye and the up vector by
  ``-amount``/``+amount`` about ``up x eye`` (so "up" moves the eye towards the up
  vector). The up vector stays a unit vector orthogonal to the eye.
* in **translate** mode left/right change ``tx`` by ``-/+ amount * 0.01`` and up/down
  change ``ty`` by ``+/- amount * 0.01``; in **scale** mode the same for ``sx``/``sy``.
  Geometry is drawn with ``view @ translate(tx, ty, 0) @ scale(sx, sy, 1)`` in front
  of the scene's own transforms; lights are not moved by it.
* ``+``/``-`` add or subtract 1 from ``amount`` (an int, starting at 5, never
  clamped: 0 makes the arrows do nothing, a negative amount reverses them).
* ``v``/``t``/``s`` choose view, translate or scale mode.
* ``r`` resets eye, up, amount, the mode (to view), the scale (1, 1) and the
  translation (0, 0).
* ``g`` toggles ``use_glu`` (the skeleton's switch between glm's lookAt/perspective
  and the student's own; both give the same matrices, so nothing changes here).
  ``h`` (help), ``i`` (run the grader), ESC (quit) and every other key change
  nothing here; a window or a replay decides what ESC means.

Nothing here needs OpenGL. The camera the state describes is :meth:`camera`, the
object transform :meth:`object_transform`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ArgumentError
from ..math import transforms
from ..math.checks import vector
from ..scene.camera import Camera

__all__ = ["CourseControls", "MODES", "AMOUNT_INIT"]

MODES = ("view", "translate", "scale")
AMOUNT_INIT = 5  # variables.h: int amountinit = 5
STEP = 0.01  # main.cpp: tx -= amount * 0.01, ...


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if not (n > 0.0 and math.isfinite(n)):
        raise ArgumentError(f"{name} must not be zero")
    return v / n


def upvector(up, zvec) -> np.ndarray:
    """The skeleton's ``Transform::upvector``: ``up`` made orthogonal to ``zvec``
    (the viewing axis, eye - center) and of unit length."""
    x = np.cross(up, zvec)
    return _unit(np.cross(zvec, x), "up vector (parallel to the viewing direction?)")


def rotation3(degrees: float, axis) -> np.ndarray:
    """``Transform::rotate``: the 3x3 rotation by ``degrees`` about ``axis``
    (Rodrigues' formula, counter-clockwise looking down the axis, as ``glRotate``)."""
    return transforms.rotate(axis, degrees)[:3, :3]


def left(degrees: float, eye: np.ndarray, up: np.ndarray) -> np.ndarray:
    """``Transform::left``: the eye rotated by ``degrees`` about the up vector (the
    up vector itself does not change)."""
    return rotation3(degrees, up) @ eye


def up_(degrees: float, eye: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Transform::up``: eye and up rotated by ``-degrees`` about ``up x eye`` (the
    camera's right-hand axis), so a positive angle moves the eye towards ``up``."""
    axis = np.cross(up, eye)
    n = float(np.linalg.norm(axis))
    if not n > 1e-12 * float(np.linalg.norm(up)) * float(np.linalg.norm(eye)):
        return eye, up  # eye at the origin, or along up: no axis to turn about (C++ gives NaN)
    axis = axis / n
    r = rotation3(-degrees, axis)
    eye = r @ eye
    # Rebuilt from the rotated eye rather than rotated itself, so that it stays
    # exactly unit length and orthogonal to the eye however many presses follow.
    return eye, _unit(np.cross(eye, axis), "up vector")


class CourseControls:
    """The HW2 viewer's keyboard state: see the module docstring for the keys.

    ``eye`` is rotated about the origin (the skeleton's crystal-ball interface) and
    the camera looks from ``eye`` at ``center`` with ``up``; ``fovy``, ``near``,
    ``far`` and ``aspect`` are those of the camera :meth:`camera` returns.
    """

    def __init__(self, eye, up, center=(0.0, 0.0, 0.0), fovy: float = 90.0, near: float | None = 0.1,
                 far: float | None = 99.0, aspect: float | None = None):
        eye = vector(eye, "eye")
        center = vector(center, "center")
        up = vector(up, "up")
        if float(np.linalg.norm(eye - center)) == 0.0:
            raise ArgumentError("eye and center are the same point")
        # readfile.cpp: upinit = Transform::upvector(up, eye - center)
        self.eye_init = eye
        self.up_init = upvector(up, eye - center)
        self.center = center
        self.fovy = float(fovy)
        self.near = near
        self.far = far
        self.aspect = aspect
        self.use_glu = False
        self.reset()

    @classmethod
    def from_scene(cls, scene) -> "CourseControls":
        """Controls starting from the scene's own camera (its ``camera`` line).

        :class:`~renderer.Camera` keeps the view matrix and the eye, not the
        look-at point: ``center`` and ``up`` attributes are used where the camera
        has them, else the up vector is the view's own (already orthogonalized, as
        the skeleton's ``upvector``) and the look-at point the point of the line of
        sight nearest the origin (exactly the file's when the line of sight passes
        through the origin, as in every HW2 scene of the course)."""
        cam = getattr(scene, "camera", None)
        if cam is None:
            raise ArgumentError("the scene has no camera (a `camera` line) to start the controls from")
        view = np.asarray(cam.view, dtype=np.float64)
        eye = np.asarray(getattr(cam, "eye", None), dtype=np.float64).reshape(3)
        forward = -view[2, :3]
        up = getattr(cam, "up", None)
        up = view[1, :3] if up is None else up
        center = getattr(cam, "center", None)
        if center is None:
            t = float(np.dot(-eye, forward))
            center = eye + forward * (t if t > 1e-9 else 1.0)
        return cls(eye, up, center, fovy=cam.fovy, near=cam.near, far=cam.far, aspect=cam.aspect)

    # state ------------------------------------------------------------------------
    def reset(self) -> None:
        """The ``r`` key: eye, up, amount, mode, scale and translation as at the start."""
        self.eye = self.eye_init.copy()
        self.up = self.up_init.copy()
        self.amount = AMOUNT_INIT
        self.mode = "view"
        self.sx = self.sy = 1.0
        self.tx = self.ty = 0.0

    def _snapshot(self):
        return (tuple(self.eye), tuple(self.up), self.tx, self.ty, self.sx, self.sy)

    def press(self, key: str) -> bool:
        """Apply one key: ``"left"``, ``"right"``, ``"up"``, ``"down"`` (the arrows)
        or a single character (``"+"``, ``"-"``, ``"t"``, ``"s"``, ``"v"``, ``"r"``,
        ``"g"``; others are ignored). Returns True if the image would change (the
        eye, the up vector, the translation or the scale changed); a change of
        ``amount`` or ``mode`` alone returns False (:meth:`status` shows it)."""
        before = self._snapshot()
        a = self.amount
        if key in ("left", "right", "up", "down"):
            if self.mode == "view":
                if key == "left":
                    self.eye = left(a, self.eye, self.up)
                elif key == "right":
                    self.eye = left(-a, self.eye, self.up)
                elif key == "up":
                    self.eye, self.up = up_(a, self.eye, self.up)
                else:
                    self.eye, self.up = up_(-a, self.eye, self.up)
            else:
                d = a * STEP
                horizontal = {"left": -d, "right": d}.get(key, 0.0)
                vertical = {"up": d, "down": -d}.get(key, 0.0)
                if self.mode == "translate":
                    self.tx += horizontal
                    self.ty += vertical
                else:
                    self.sx += horizontal
                    self.sy += vertical
        elif key == "+":
            self.amount += 1
        elif key == "-":
            self.amount -= 1
        elif key == "v":
            self.mode = "view"
        elif key == "t":
            self.mode = "translate"
        elif key == "s":
            self.mode = "scale"
        elif key == "r":
            self.reset()
        elif key == "g":
            self.use_glu = not self.use_glu
        return self._snapshot() != before

    # what the state describes -----------------------------------------------------
    def view_matrix(self) -> np.ndarray:
        return transforms.look_at(self.eye, self.center, self.up)

    def camera(self) -> Camera:
        """A perspective camera with the scene's fovy, near and far, placed with
        ``look_at(eye, center, up)``."""
        return Camera.perspective(self.fovy, aspect=self.aspect, near=self.near, far=self.far).look_at(
            self.eye, self.center, self.up)

    def object_transform(self) -> np.ndarray:
        """``translate(tx, ty, 0) @ scale(sx, sy, 1)``: what display.cpp puts between
        the view and every object (not the lights)."""
        return transforms.translate(self.tx, self.ty, 0.0) @ transforms.scale(self.sx, self.sy, 1.0)

    def status(self) -> str:
        """A one-line summary, e.g. for a window title."""
        e, u = self.eye, self.up
        return (f"{self.mode} | amount {self.amount} | eye ({e[0]:.3g}, {e[1]:.3g}, {e[2]:.3g}) "
                f"up ({u[0]:.3g}, {u[1]:.3g}, {u[2]:.3g}) | translate ({self.tx:.3g}, {self.ty:.3g}) "
                f"scale ({self.sx:.3g}, {self.sy:.3g})")

    def __repr__(self) -> str:
        return f"<CourseControls {self.status()}>"
