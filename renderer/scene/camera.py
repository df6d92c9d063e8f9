"""Cameras: a projection plus a placement (the view matrix), as OpenGL defines them."""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentError
from ..math import transforms
from ..math.checks import choice, matrix4, number, vector

KINDS = ("perspective", "orthographic", "frustum")


class Camera:
    """A camera with a projection (``perspective``, ``orthographic`` or an explicit
    ``frustum``) and a view matrix (world to eye), placed with :meth:`look_at`.

    ``aspect=None`` takes the aspect ratio of the image being rendered;
    ``near``/``far`` of ``None`` are fitted to the scene's bounds at render time.
    """

    def __init__(self, kind: str = "perspective", *, fovy: float = 45.0, aspect: float | None = None,
                 near: float | None = 0.1, far: float | None = 100.0, xmag: float = 1.0, ymag: float = 1.0,
                 bounds: tuple | None = None, view=None):
        choice(kind, "kind", KINDS)
        self.kind = kind
        self.fovy = number(fovy, "fovy", "a number of degrees in (0, 180)")
        if kind == "perspective" and not 0.0 < self.fovy < 180.0:
            raise ArgumentError(f"fovy must be in (0, 180) degrees, got {fovy}")
        self.aspect = None if aspect is None else number(aspect, "aspect", "a positive number (width / height)")
        if self.aspect is not None and self.aspect <= 0:
            raise ArgumentError(f"aspect must be a positive number (width / height), got {aspect}")
        self.near = None if near is None else number(near, "near", "a finite number")
        self.far = None if far is None else number(far, "far", "a finite number")
        if kind != "orthographic" and self.near is not None and self.near <= 0:
            raise ArgumentError(f"near must be positive for a {kind} camera (it divides by depth), got {near}")
        if self.near is not None and self.far is not None and self.far == self.near:
            raise ArgumentError(f"near and far must differ, got near={near}, far={far}")
        if kind != "orthographic" and self.near is not None and self.far is not None and self.far < self.near:
            raise ArgumentError(f"far must be beyond near, got near={near}, far={far}")
        self.xmag = number(xmag, "xmag", "a non-zero number")
        self.ymag = number(ymag, "ymag", "a non-zero number")
        if kind == "orthographic" and (self.xmag == 0 or self.ymag == 0):
            raise ArgumentError(f"xmag and ymag must not be zero, got {xmag}, {ymag}")
        if bounds is not None:  # a frustum's (left, right, bottom, top) at its near plane
            b = vector(bounds, "bounds", 4, what="4 finite numbers (left, right, bottom, top)")
            if b[0] == b[1] or b[2] == b[3]:
                raise ArgumentError(f"bounds: left/right and bottom/top must differ, got {b.tolist()}")
            bounds = tuple(float(v) for v in b)
        self.bounds = bounds  # frustum (left, right, bottom, top) at the near plane
        self.view = np.eye(4) if view is None else matrix4(view, "view")
        self.eye = np.zeros(3)
        self.center = None  # the look-at point and up vector, when placed with look_at
        self.up = None

    # construction -------------------------------------------------------------------
    @classmethod
    def perspective(cls, fovy: float = 45.0, aspect: float | None = None, near: float | None = 0.1,
                    far: float | None = 100.0) -> "Camera":
        """Like ``gluPerspective``: ``fovy`` is the vertical field of view in degrees."""
        return cls("perspective", fovy=fovy, aspect=aspect, near=near, far=far)

    @classmethod
    def orthographic(cls, xmag: float = 1.0, ymag: float = 1.0, near: float | None = 0.1,
                     far: float | None = 100.0) -> "Camera":
        """``glOrtho(-xmag, xmag, -ymag, ymag, near, far)``."""
        return cls("orthographic", xmag=xmag, ymag=ymag, near=near, far=far)

    @classmethod
    def from_intrinsics(cls, fx: float, fy: float, cx: float, cy: float, width: int, height: int,
                        near: float = 0.1, far: float = 100.0) -> "Camera":
        """A camera that projects like an OpenCV pinhole calibration
        (``u = fx X/Z + cx``, ``v = fy Y/Z + cy``, pixel centres at integers, v down).

        The camera still looks down its -z axis with y up, as OpenGL cameras do: an
        OpenCV point (X, Y, Z) is the eye-space point (X, -Y, -Z). The frustum puts
        OpenCV pixel (u, v) at window pixel centre (u + 0.5, height - v - 0.5).
        """
        for name, v in (("fx", fx), ("fy", fy)):
            if not number(v, name, "a positive number (pixels)") > 0:
                raise ArgumentError(f"{name} must be positive, got {v}")
        cx, cy = number(cx, "cx"), number(cy, "cy")
        if number(width, "width") <= 0 or number(height, "height") <= 0:
            raise ArgumentError(f"width and height must be positive, got {width}x{height}")
        left = -(cx + 0.5) * near / fx
        right = (width - cx - 0.5) * near / fx
        top = (cy + 0.5) * near / fy
        bottom = -(height - cy - 0.5) * near / fy
        cam = cls("frustum", near=near, far=far, bounds=(left, right, bottom, top), aspect=width / height)
        return cam

    def look_at(self, eye, center, up) -> "Camera":
        """Place the camera as ``gluLookAt`` does; returns ``self``."""
        self.view = transforms.look_at(eye, center, up)
        self.eye = np.asarray(eye, dtype=np.float64).reshape(3)
        self.center = np.asarray(center, dtype=np.float64).reshape(3)
        self.up = np.asarray(up, dtype=np.float64).reshape(3)
        return self

    def set_view(self, view) -> "Camera":
        """Use an arbitrary world-to-eye matrix."""
        self.view = matrix4(view, "view")
        self.eye = np.linalg.inv(self.view)[:3, 3]
        self.center = self.up = None
        return self

    # matrices -----------------------------------------------------------------------
    def projection_matrix(self, aspect: float, near: float | None = None, far: float | None = None) -> np.ndarray:
        """The projection for an image of the given aspect ratio (width / height)."""
        n = self.near if near is None else near
        f = self.far if far is None else far
        if n is None or f is None:
            raise ArgumentError("near and far are not known: pass them or let the renderer fit them")
        a = self.aspect if self.aspect is not None else aspect
        if self.kind == "perspective":
            return transforms.perspective(self.fovy, a, n, f)
        if self.kind == "orthographic":
            return transforms.ortho(-self.xmag, self.xmag, -self.ymag, self.ymag, n, f)
        if self.bounds is None or self.near is None:
            raise ArgumentError("a frustum camera needs bounds (left, right, bottom, top) at its own near plane")
        left, right, bottom, top = self.bounds
        k = n / self.near  # the bounds are given at the camera's own near plane
        return transforms.frustum(left * k, right * k, bottom * k, top * k, n, f)

    def __repr__(self) -> str:
        if self.kind == "perspective":
            return f"<Camera perspective fovy={self.fovy} near={self.near} far={self.far}>"
        return f"<Camera {self.kind} near={self.near} far={self.far}>"
