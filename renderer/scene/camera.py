"""Cameras: a projection plus a placement (the view matrix), as OpenGL defines them."""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ArgumentError, RendererWarning
from ..math import transforms
from ..math.checks import choice, matrix4, number, numbers, vector

KINDS = ("perspective", "orthographic", "frustum")

# OpenCV's camera frame (x right, y down, z forward) is OpenGL's eye frame (x right,
# y up, looking down -z) with y and z negated: the same matrix both ways.
OPENCV_FROM_GL = np.diag([1.0, -1.0, -1.0, 1.0])


class Camera:
    """A camera with a projection (``perspective``, ``orthographic`` or an explicit
    ``frustum``) and a view matrix (world to eye), placed with :meth:`look_at`.

    ``aspect=None`` takes the aspect ratio of the image being rendered;
    ``near``/``far`` of ``None`` are fitted to the scene's bounds at render time.
    ``aperture``: a thin lens's diameter in scene units (0: a pinhole), focused at
    ``focus_distance`` along the view axis (None: the distance to the ``look_at``
    centre, or 1 without one); only the path tracer draws a lens (the other methods
    refuse an aperture by name). A point at distance d then blurs to a circle of
    diameter aperture |d - focus| / d on the focus plane.
    """

    def __init__(self, kind: str = "perspective", *, fovy: float = 45.0, aspect: float | None = None,
                 near: float | None = 0.1, far: float | None = 100.0, xmag: float = 1.0, ymag: float = 1.0,
                 bounds: tuple | None = None, view=None, aperture: float = 0.0, focus_distance: float | None = None):
        choice(kind, "kind", KINDS)
        self.kind = kind
        self.aperture = number(aperture, "aperture", "a non-negative number (the lens diameter)")
        if self.aperture < 0:
            raise ArgumentError(f"aperture must be a non-negative number (the lens diameter), got {aperture}")
        if self.aperture > 0 and kind == "orthographic":
            raise ArgumentError("aperture: a thin lens needs a perspective or frustum camera, not an orthographic one")
        self.focus_distance = None if focus_distance is None else number(focus_distance, "focus_distance",
                                                                         "a positive number")
        if self.focus_distance is not None and self.focus_distance <= 0:
            raise ArgumentError(f"focus_distance must be a positive number, got {focus_distance}")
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
    def perspective(cls, fovy: float | None = None, aspect: float | None = None, near: float | None = 0.1,
                    far: float | None = 100.0, *, yfov: float | None = None, aperture: float = 0.0,
                    focus_distance: float | None = None) -> "Camera":
        """Like ``gluPerspective``: ``fovy`` is the vertical field of view in
        **degrees** (default 45); or ``yfov`` in radians, as pyrender's and glTF's
        cameras give it. A ``fovy`` of at most pi (3.14...) degrees looks like
        radians and warns (:class:`~renderer.errors.RendererWarning`)."""
        return cls("perspective", fovy=field_of_view(fovy, yfov), aspect=aspect, near=near, far=far,
                   aperture=aperture, focus_distance=focus_distance)

    @property
    def focal_distance(self) -> float:
        """Where the lens focuses, along the view axis: ``focus_distance``, else the
        ``look_at`` centre's distance along it, else 1."""
        if self.focus_distance is not None:
            return self.focus_distance
        if self.center is not None:
            depth = -(self.view[:3, :3] @ self.center + self.view[:3, 3])[2]
            if depth > 0:
                return float(depth)
        return 1.0

    @classmethod
    def from_pose(cls, pose, convention: str = "opengl", *, fovy: float | None = None, yfov: float | None = None,
                  aspect: float | None = None, near: float | None = 0.1, far: float | None = 100.0) -> "Camera":
        """A perspective camera (:meth:`perspective`'s ``fovy`` in degrees or ``yfov``
        in radians) placed by a camera-to-world ``pose`` (4x4), as pyrender, Open3D,
        NeRF's ``transforms.json`` and :meth:`camera_to_world` give it: its columns
        are the camera's x, y, z axes and its position in world space, in the
        axes of ``convention``: ``"opengl"`` (x right, y up, looking down -z:
        pyrender, NeRF) or ``"opencv"`` (x right, y down, looking down +z: Open3D's
        extrinsics inverted, COLMAP). The view matrix (world to eye, what
        :meth:`set_view` takes) is its inverse."""
        return cls.perspective(fovy, aspect, near, far, yfov=yfov).set_pose(pose, convention)

    def set_pose(self, pose, convention: str = "opengl") -> "Camera":
        """Place the camera by a camera-to-world ``pose`` (see :meth:`from_pose`);
        returns ``self``. The inverse of :meth:`camera_to_world`."""
        choice(convention, "convention", ("opengl", "opencv"))
        m = matrix4(pose, "pose")
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
            raise ArgumentError(f"pose must be a rigid 4x4 transform with last row [0, 0, 0, 1], got {m[3].tolist()}")
        if abs(np.linalg.det(m[:3, :3])) < 1e-12:
            raise ArgumentError("pose: its 3x3 rotation part is singular (the camera's axes are not independent)")
        to_world = m @ OPENCV_FROM_GL if convention == "opencv" else m
        return self.set_view(np.linalg.inv(to_world))

    @classmethod
    def fit(cls, scene, direction=(1.0, 1.0, 1.0), *, up=(0.0, 1.0, 0.0), fovy: float | None = None,
            yfov: float | None = None, aspect: float | None = None, near: float | None = None,
            far: float | None = None) -> "Camera":
        """A perspective camera that frames ``scene`` (a :class:`~renderer.Scene`, or
        its (2, 3) bounds): it looks at the centre of the bounds from ``direction``
        (the way from the centre toward the eye; default the diagonal (1, 1, 1),
        PyVista's isometric view) with ``up`` as its up (default +y, OpenGL's and
        glTF's), far enough that the bounding sphere fills the smaller of the two
        fields of view (``aspect`` = width / height, None: 1). ``near`` and ``far``
        of None are fitted to the scene at every frame. This is the camera that
        :meth:`OffscreenRenderer.render` uses for a scene without a camera."""
        fov = field_of_view(fovy, yfov)
        bounds = scene.bounds() if hasattr(scene, "bounds") else scene
        if bounds is None:
            raise ArgumentError("Camera.fit: the scene has no geometry to frame")
        b = np.asarray(numbers(bounds, "bounds", "a (2, 3) array of minimum and maximum corners"))
        if b.size != 6 or not np.all(np.isfinite(b)):
            raise ArgumentError(f"Camera.fit: bounds must be 2 finite corners (2, 3), got {b.size} numbers")
        lo, hi = b.reshape(2, 3)
        d = vector(direction, "direction")
        if np.linalg.norm(d) == 0.0:
            raise ArgumentError("direction must not be the zero vector (it points from the centre to the eye)")
        d = d / np.linalg.norm(d)
        u = vector(up, "up")
        if np.linalg.norm(np.cross(d, u)) < 1e-6 * max(np.linalg.norm(u), 1e-300):  # up along the view: any other
            u = np.array([0.0, 0.0, -1.0]) if abs(d[1]) > 0.5 else np.array([0.0, 1.0, 0.0])
        a = 1.0 if aspect is None else number(aspect, "aspect", "a positive number (width / height)")
        if a <= 0:
            raise ArgumentError(f"aspect must be a positive number (width / height), got {aspect}")
        half = math.radians(fov) / 2.0
        half = min(half, math.atan(math.tan(half) * a))  # the narrower of the vertical and horizontal fields
        centre = (lo + hi) / 2.0
        radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-9)
        distance = radius / math.sin(half)
        camera = cls("perspective", fovy=fov, aspect=aspect, near=near, far=far)
        return camera.look_at(centre + d * distance, centre, u)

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

    @classmethod
    def from_opencv(cls, K, R, t, width: int, height: int, near: float = 0.1, far: float = 100.0) -> "Camera":
        """A camera from an OpenCV calibration: intrinsics ``K`` (3x3, no skew) and
        world-to-camera extrinsics ``R`` (3x3, or a Rodrigues 3-vector as
        ``cv2.solvePnP`` returns) and ``t`` (3), so that a world point X is seen at
        ``K (R X + t)`` (pixel centres at integers, v down). The image is
        ``width`` x ``height`` pixels; :meth:`intrinsics` and :meth:`extrinsics` give
        ``K``, ``R`` and ``t`` back."""
        k = np.array(numbers(K, "K", "a 3x3 matrix of numbers"))
        if k.size != 9 or not np.all(np.isfinite(k)):
            raise ArgumentError(f"K must be a finite 3x3 matrix, got {k.size} numbers")
        k = k.reshape(3, 3)
        if k[0, 1] != 0.0:
            raise ArgumentError(f"K[0, 1] (skew) must be 0: skewed pixels have no OpenGL frustum, got {k[0, 1]}")
        if k[1, 0] != 0.0 or k[2, 0] != 0.0 or k[2, 1] != 0.0 or k[2, 2] != 1.0:
            raise ArgumentError(f"K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got {k.tolist()}")
        rotation = _rotation(R)
        translation = vector(t, "t", 3)
        cam = cls.from_intrinsics(k[0, 0], k[1, 1], k[0, 2], k[1, 2], width, height, near=near, far=far)
        world_to_cv = np.eye(4)
        world_to_cv[:3, :3] = rotation
        world_to_cv[:3, 3] = translation
        return cam.set_view(OPENCV_FROM_GL @ world_to_cv)

    def intrinsics(self, width: int, height: int) -> np.ndarray:
        """The OpenCV intrinsic matrix ``K`` (3x3 float64) of this camera on a
        ``width`` x ``height`` image: ``u = fx X/Z + cx``, ``v = fy Y/Z + cy`` in
        OpenCV's camera frame, pixel centres at integers, v down. Exact for every
        perspective and frustum camera (read off the projection matrix); an
        orthographic camera has none."""
        width, height = _image_size(width, height)
        if self.kind == "orthographic":
            raise ArgumentError("an orthographic camera has no pinhole intrinsics K")
        near = self.near if self.near is not None else 1.0
        far = self.far if self.far is not None else near * 10.0
        p = self.projection_matrix(width / height, near, far)
        # x_ndc = P00 X/Z - P02 (X, Z in OpenCV's frame), u = (x_ndc + 1) W/2 - 1/2;
        # y_ndc = -P11 Y/Z - P12, v = (1 - y_ndc) H/2 - 1/2.
        fx, fy = p[0, 0] * width / 2.0, p[1, 1] * height / 2.0
        cx = (1.0 - p[0, 2]) * width / 2.0 - 0.5
        cy = (1.0 + p[1, 2]) * height / 2.0 - 0.5
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])

    def extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        """OpenCV's world-to-camera ``(R, t)`` (3x3 and 3-vector): a world point X is
        at ``R X + t`` in the camera frame (x right, y down, z forward)."""
        m = OPENCV_FROM_GL @ self.view
        return m[:3, :3].copy(), m[:3, 3].copy()

    def camera_to_world(self, convention: str = "opencv") -> np.ndarray:
        """The 4x4 camera-to-world pose (the inverse of the view matrix), with the
        camera axes of ``"opencv"`` (x right, y down, z forward) or ``"opengl"``
        (x right, y up, z backward)."""
        choice(convention, "convention", ("opencv", "opengl"))
        to_world = np.linalg.inv(self.view)
        return to_world @ OPENCV_FROM_GL if convention == "opencv" else to_world

    # records (the JSON sidecar of a rendered image) ----------------------------------
    def record(self, width: int, height: int, near: float | None = None, far: float | None = None) -> dict:
        """This camera on a ``width`` x ``height`` image as plain data (numpy arrays
        and numbers), the content of a camera JSON sidecar: ``K`` (None for an
        orthographic camera), the 4x4 camera-to-world poses in OpenCV (x right, y
        down, z forward) and OpenGL (x right, y up, z backward) axes, OpenCV's
        world-to-camera ``[R | t]``, the OpenGL projection, ``near``/``far`` (those
        given, for a camera whose own are fitted to the scene), the size, and the
        camera's own parameters so that :meth:`from_record` rebuilds it exactly."""
        width, height = _image_size(width, height)
        near = self.near if near is None else number(near, "near")
        far = self.far if far is None else number(far, "far")
        if near is None or far is None:
            raise ArgumentError("near and far are not known: pass the ones the frame was rendered with")
        own = {"kind": self.kind, "aspect": self.aspect, "own_near": self.near, "own_far": self.far,
               "aperture": self.aperture, "focus_distance": self.focus_distance}
        if self.kind == "perspective":
            own["fovy"] = self.fovy
        elif self.kind == "orthographic":
            own.update(xmag=self.xmag, ymag=self.ymag)
        else:
            own["bounds"] = list(self.bounds) if self.bounds is not None else None
        world_to_cv = OPENCV_FROM_GL @ self.view
        return {
            "width": width, "height": height,
            "K": None if self.kind == "orthographic" else self.intrinsics(width, height),
            "near": near, "far": far,
            "camera_to_world_opencv": self.camera_to_world("opencv"),
            "camera_to_world_opengl": self.camera_to_world("opengl"),
            "world_to_camera_opencv": world_to_cv,
            "projection_opengl": self.projection_matrix(width / height, near, far),
            "camera": own,
            "conventions": {
                "opencv": "camera x right, y down, z forward; pixel (u, v) centres at integers, v down; "
                          "K (R X + t) projects a world point X",
                "opengl": "camera x right, y up, looking down -z; projection_opengl maps eye space to clip space",
            },
        }

    @classmethod
    def from_record(cls, data: dict) -> "Camera":
        """The camera of a :meth:`record` (or of its JSON): rebuilt from the camera's
        own parameters when the record has them, else from ``K``, the OpenCV pose,
        the size and ``near``/``far`` as a pinhole camera (:meth:`from_opencv`)."""
        if not isinstance(data, dict):
            raise ArgumentError(f"a camera record must be a dict, got {type(data).__name__}")
        try:
            if "world_to_camera_opencv" in data:
                view = OPENCV_FROM_GL @ matrix4(data["world_to_camera_opencv"], "world_to_camera_opencv")
            else:
                view = np.linalg.inv(matrix4(data["camera_to_world_opengl"], "camera_to_world_opengl"))
            own = data.get("camera")
            if isinstance(own, dict):
                kind = own["kind"]
                cam = cls(kind, fovy=own.get("fovy", 45.0), aspect=own.get("aspect"), near=own.get("own_near"),
                          far=own.get("own_far"), xmag=own.get("xmag", 1.0), ymag=own.get("ymag", 1.0),
                          bounds=own.get("bounds"), aperture=own.get("aperture", 0.0),
                          focus_distance=own.get("focus_distance"))
                return cam.set_view(view)
            k = data["K"]
            if k is None:
                raise ArgumentError("a camera record without K needs its 'camera' parameters")
            width, height = data["width"], data["height"]
            cam = cls.from_opencv(k, np.eye(3), np.zeros(3), width, height, near=data["near"], far=data["far"])
            return cam.set_view(view)
        except KeyError as exc:
            raise ArgumentError(f"a camera record needs {exc.args[0]!r}") from None

    @classmethod
    def load_json(cls, path) -> "Camera":
        """The camera of a JSON sidecar written by ``renderer render --outputs`` (or
        :func:`renderer.io.sidecar.save_json` of a :meth:`record`)."""
        from ..io.sidecar import load_json

        return cls.from_record(load_json(path))

    def look_at(self, eye, center, up) -> "Camera":
        """Place the camera as ``gluLookAt`` does; returns ``self``."""
        self.view = transforms.look_at(eye, center, up)
        self.eye = np.asarray(eye, dtype=np.float64).reshape(3)
        self.center = np.asarray(center, dtype=np.float64).reshape(3)
        self.up = np.asarray(up, dtype=np.float64).reshape(3)
        return self

    def set_view(self, view) -> "Camera":
        """Use an arbitrary world-to-eye matrix."""
        view = matrix4(view, "view")
        try:
            inverse = np.linalg.inv(view)
        except np.linalg.LinAlgError:
            inverse = None
        if inverse is None or not np.all(np.isfinite(inverse)):
            raise ArgumentError("view must be an invertible world-to-eye matrix (this one is singular)")
        self.view = view
        self.eye = inverse[:3, 3]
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


DEFAULT_FOVY = 45.0


def field_of_view(fovy, yfov) -> float:
    """A vertical field of view in degrees from ``fovy`` (degrees) or ``yfov``
    (radians), not both; ``fovy`` of at most pi warns that it looks like radians."""
    if yfov is not None:
        if fovy is not None:
            raise ArgumentError("give fovy (degrees) or yfov (radians), not both")
        y = number(yfov, "yfov", "a number of radians in (0, pi)")
        if not 0.0 < y < math.pi:
            raise ArgumentError(f"yfov must be in (0, pi) radians, got {yfov}")
        return math.degrees(y)
    if fovy is None:
        return DEFAULT_FOVY
    f = number(fovy, "fovy", "a number of degrees in (0, 180)")
    if 0.0 < f <= math.pi:
        warnings.warn(f"fovy={f:g} is in degrees and looks like radians ({f:g} rad = {math.degrees(f):.4g} degrees): "
                      f"pass fovy={math.degrees(f):.4g}, or yfov={f:g} for radians", RendererWarning, stacklevel=3)
    return f


def _image_size(width, height) -> tuple[int, int]:
    w, h = number(width, "width"), number(height, "height")
    if w <= 0 or h <= 0 or w != int(w) or h != int(h):
        raise ArgumentError(f"width and height must be positive whole numbers of pixels, got {width}x{height}")
    return int(w), int(h)


def _rotation(R) -> np.ndarray:
    """A 3x3 rotation from a matrix or a Rodrigues vector (axis * angle in radians)."""
    r = numbers(R, "R", "a 3x3 rotation matrix or a Rodrigues 3-vector")
    if not np.all(np.isfinite(r)):
        raise ArgumentError("R must be finite")
    if r.size == 3:
        angle = float(np.linalg.norm(r))
        if angle == 0.0:
            return np.eye(3)
        k = r / angle
        cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross
    if r.size != 9:
        raise ArgumentError(f"R must be a 3x3 rotation matrix or a Rodrigues 3-vector, got {r.size} numbers")
    m = r.reshape(3, 3)
    if not np.allclose(m @ m.T, np.eye(3), atol=1e-6) or np.linalg.det(m) <= 0:
        raise ArgumentError("R must be a rotation matrix (orthonormal, determinant +1)")
    return m
