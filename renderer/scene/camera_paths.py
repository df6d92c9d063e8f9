"""Camera paths as pure numpy: an orbit (turntable) about the scene's centre,
keyframed look-at paths with smooth (Catmull-Rom) interpolation, and seeded random
views on a sphere or hemisphere, for datasets. Also cameras as plain data
(:func:`camera_from_dict`, :func:`camera_to_dict`), the form a job file holds.

A path is a sequence of frames; ``path.camera(i, scene, aspect)`` is frame ``i``'s
:class:`~renderer.scene.camera.Camera`, and what a path leaves unsaid (centre,
radius, elevation, field of view, up axis) is fitted to the scene then:

- the **centre** is the centre of ``scene.bounds()``, the **radius** of the orbit
  the distance at which the bounds' bounding sphere fills the narrower field of
  view (times ``margin``);
- the **up** axis, the **field of view** and the starting **azimuth** are those of
  the scene's own camera where it has one (the course's scenes are z-up), else
  +y, 45 degrees and 0;
- the **elevation** of an orbit is 35 degrees for a flat scene, 25 for one as tall
  as it is wide, towards 15 for a tall one: ``15 + 20 w / (w + h)``, ``w`` the
  extent of the bounds across the up axis, ``h`` along it.

Azimuth 0 puts the camera on the side of the centre that OpenGL's default camera
looks from (+z for a y-up scene, -y for a z-up one); azimuth 90 on the +x side.
No OpenGL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError, RendererError
from ..math.checks import matrix4, number, vector
from .camera import Camera
from .graph import Scene

PATH_KINDS = ("orbit", "keyframes", "random")
DEFAULT_FOVY = 45.0
DEFAULT_MARGIN = 1.1
MAX_TURNS = 1e6  # beyond this a frame's azimuth loses its precision (and 1e308 turns overflow)


# -------------------------------------------------------------------------------------
# framing: what a path leaves unsaid, from the scene


@dataclass
class Framing:
    """The scene as a path sees it: centre and radius of its bounds, the up axis,
    the field of view, the starting azimuth, and the extents across and along up."""

    center: np.ndarray
    radius: float
    up: np.ndarray
    fovy: float
    azimuth: float
    width: float = 1.0
    height: float = 1.0

    def fit_radius(self, fovy: float, aspect: float | None, margin: float) -> float:
        """The distance from the centre at which the bounding sphere, times
        ``margin``, fits the vertical field of view and, with ``aspect``, the
        horizontal one."""
        half = math.radians(fovy) / 2.0
        if aspect is not None:
            half = min(half, math.atan(math.tan(half) * aspect))
        return margin * self.radius / math.sin(half)

    def fit_elevation(self) -> float:
        return 15.0 + 20.0 * self.width / max(self.width + self.height, 1e-12)


def basis(up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(up, a, b)``: the unit up axis and the directions of azimuth 0 (``a``) and
    90 degrees (``b``) in the plane across it."""
    u = _unit(vector(up, "up"), "up")
    ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([0.0, -1.0, 0.0])
    a = ref - np.dot(ref, u) * u
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    return u, a, b


def direction(azimuth: float, elevation: float, up) -> np.ndarray:
    """The unit vector from the centre towards a camera at ``azimuth`` and
    ``elevation`` (degrees) about ``up``."""
    u, a, b = basis(up)
    az, el = math.radians(azimuth), math.radians(elevation)
    return math.cos(el) * (math.cos(az) * a + math.sin(az) * b) + math.sin(el) * u


def framing(scene: Scene | None = None, bounds=None) -> Framing:
    """The :class:`Framing` of ``scene`` (or of ``bounds``, (2, 3), alone)."""
    if bounds is None and scene is not None:
        bounds = scene.bounds()
    if bounds is None:
        lo, hi = -np.ones(3), np.ones(3)
    else:
        b = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        lo, hi = b[0], b[1]
    center = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-6)
    up, fovy, eye = np.array([0.0, 1.0, 0.0]), DEFAULT_FOVY, None
    cam = _scene_camera(scene)
    if cam is not None:
        world = np.linalg.inv(cam.view)
        if cam.up is not None and np.linalg.norm(cam.up) > 0:
            up = cam.up / np.linalg.norm(cam.up)
        else:
            up = world[:3, 1] / np.linalg.norm(world[:3, 1])
        if cam.kind == "perspective":
            fovy = cam.fovy
        eye = world[:3, 3]
    u, a, b = basis(up)
    azimuth = 0.0
    if eye is not None:
        d = eye - center
        x, y = float(np.dot(d, a)), float(np.dot(d, b))
        if math.hypot(x, y) > 1e-9 * max(1.0, float(np.linalg.norm(d))):
            azimuth = math.degrees(math.atan2(y, x))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    height = float(np.ptp(corners @ u))
    width = max(float(np.ptp(corners @ a)), float(np.ptp(corners @ b)))
    return Framing(center=center, radius=radius, up=u, fovy=float(fovy), azimuth=azimuth, width=width,
                   height=height)


def _scene_camera(scene: Scene | None) -> Camera | None:
    if scene is None:
        return None
    from .framing import scene_camera

    try:
        return scene_camera(scene)
    except RendererError:
        return None


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ArgumentError(f"{name} must not be the zero vector")
    return v / n


def _look_at(eye, center, up, fovy, near, far) -> Camera:
    """A perspective camera at ``eye`` looking at ``center``; an ``up`` parallel to
    the line of sight is replaced by the nearest axis across it."""
    eye, center = np.asarray(eye, dtype=np.float64), np.asarray(center, dtype=np.float64)
    sight = center - eye
    n = float(np.linalg.norm(sight))
    if n < 1e-12:
        raise ArgumentError(f"eye and center must differ, got {eye.tolist()} for both")
    u = _unit(np.asarray(up, dtype=np.float64), "up")
    if abs(float(np.dot(sight / n, u))) > 0.9999:
        _, a, _ = basis(u)
        u = -a if np.dot(sight, u) < 0 else a  # looking straight down: the image's up is away from azimuth 0
    return Camera.perspective(fovy=fovy, near=near, far=far).look_at(eye, center, u)


# -------------------------------------------------------------------------------------
# paths


class CameraPath:
    """A sequence of cameras; subclasses say how frame ``i``'s camera is made."""

    kind = ""

    def __len__(self) -> int:
        raise NotImplementedError

    def camera(self, index: int, scene: Scene | None = None, aspect: float | None = None) -> Camera:
        """Frame ``index``'s camera, with what the path leaves unsaid fitted to
        ``scene`` (and to ``aspect``, width / height, for the radius)."""
        return self.cameras(scene, aspect, [index])[0]

    def cameras(self, scene: Scene | None = None, aspect: float | None = None, indices=None) -> list[Camera]:
        """The cameras of ``indices`` (default: every frame)."""
        raise NotImplementedError

    def _check_index(self, i) -> int:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= int(i) < len(self):
            raise ArgumentError(f"frame must be a whole number from 0 to {len(self) - 1}, got {i!r}")
        return int(i)

    def to_dict(self) -> dict:
        raise NotImplementedError

    @staticmethod
    def from_dict(spec: dict) -> "CameraPath":
        """A path from its plain-data form (``{"kind": "orbit", ...}``), as job files hold it."""
        return path_from_dict(spec)


def _count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ArgumentError(f"{name} must be a whole number >= 1, got {value!r}")
    return int(value)


def _opt_number(value, name: str, lo=None, hi=None, what="a finite number"):
    if value is None:
        return None
    v = number(value, name, what)
    if (lo is not None and v <= lo) or (hi is not None and v >= hi):
        raise ArgumentError(f"{name} must be {what}, got {value!r}")
    return v


def _opt_vector(value, name: str):
    return None if value is None else vector(value, name)


def _center_and_up(center, up):
    """An optional centre and an optional up vector (not the zero vector),
    checked in that order."""
    center, up = _opt_vector(center, "center"), _opt_vector(up, "up")
    if up is not None:
        _unit(up, "up")
    return center, up


def _common(fovy, radius, margin, near, far):
    return (_opt_number(fovy, "fovy", 0.0, 180.0, "a number of degrees in (0, 180)"),
            _opt_number(radius, "radius", 0.0, None, "a positive number"),
            _opt_number(margin, "margin", 0.0, None, "a positive number"),
            _opt_number(near, "near", 0.0, None, "a positive number"),
            _opt_number(far, "far", 0.0, None, "a positive number"))


def _clean(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if v is None:
            continue
        out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


class Orbit(CameraPath):
    """A turntable: ``frames`` cameras on a circle about the up axis through the
    centre, all looking at the centre, starting at ``azimuth`` degrees and turning
    ``turns`` times (frame ``frames`` would be frame 0 again, so the frames loop).

    ``elevation`` (degrees above the plane across up), ``radius``, ``center``,
    ``up`` and ``fovy`` are fitted to the scene where ``None`` (see the module's
    notes); ``near``/``far`` of ``None`` are fitted per frame by the renderer."""

    kind = "orbit"

    def __init__(self, frames: int = 36, *, elevation: float | None = None, radius: float | None = None,
                 azimuth: float | None = None, turns: float = 1.0, center=None, up=None, fovy: float | None = None,
                 margin: float = DEFAULT_MARGIN, near: float | None = None, far: float | None = None):
        self.frames = _count(frames, "frames")
        self.elevation = _opt_number(elevation, "elevation", -90.0, 90.0, "a number of degrees in (-90, 90)")
        self.azimuth = _opt_number(azimuth, "azimuth")
        self.turns = number(turns, "turns")
        if abs(self.turns) > MAX_TURNS:
            raise ArgumentError(f"turns must be a number from -{MAX_TURNS:g} to {MAX_TURNS:g}, got {turns!r}")
        self.center, self.up = _center_and_up(center, up)
        self.fovy, self.radius, self.margin, self.near, self.far = _common(fovy, radius, margin, near, far)

    def __len__(self) -> int:
        return self.frames

    def resolved(self, scene: Scene | None = None, aspect: float | None = None) -> dict:
        """Centre, up, radius, elevation, azimuth (of frame 0) and fovy, as used."""
        f = framing(scene)
        up = self.up if self.up is not None else f.up
        fovy = self.fovy if self.fovy is not None else f.fovy
        return {
            "center": self.center if self.center is not None else f.center,
            "up": up / np.linalg.norm(up),
            "fovy": fovy,
            "radius": self.radius if self.radius is not None else f.fit_radius(fovy, aspect, self.margin),
            "elevation": self.elevation if self.elevation is not None else f.fit_elevation(),
            "azimuth": self.azimuth if self.azimuth is not None else f.azimuth,
        }

    def azimuth_of(self, index: int, start: float) -> float:
        """Frame ``index``'s azimuth in degrees, given frame 0's."""
        return start + 360.0 * self.turns * index / self.frames

    def cameras(self, scene=None, aspect=None, indices=None) -> list[Camera]:
        r = self.resolved(scene, aspect)
        out = []
        for i in (range(self.frames) if indices is None else indices):
            i = self._check_index(i)
            eye = r["center"] + r["radius"] * direction(self.azimuth_of(i, r["azimuth"]), r["elevation"], r["up"])
            out.append(_look_at(eye, r["center"], r["up"], r["fovy"], self.near, self.far))
        return out

    def to_dict(self) -> dict:
        return _clean({"kind": self.kind, "frames": self.frames, "elevation": self.elevation, "radius": self.radius,
                       "azimuth": self.azimuth, "turns": self.turns, "center": self.center, "up": self.up,
                       "fovy": self.fovy, "margin": self.margin, "near": self.near, "far": self.far})


class KeyframePath(CameraPath):
    """A look-at path through keyframes, each ``{"eye": ..., "center": ..., "up":
    ..., "fovy": ...}`` (``up`` and ``fovy`` optional: the path's, else fitted to the
    scene), sampled at ``frames`` evenly spaced times, the first and last frames on
    the first and last keys (``closed=True``: the path returns to the first key,
    and frame ``frames`` would be frame 0 again).

    ``interpolation="catmull-rom"`` (default) passes through every key with a
    continuous velocity (uniform Catmull-Rom: Hermite segments with tangents
    ``(P[k+1] - P[k-1]) / 2``; an open path's ends are continued by reflection);
    ``"linear"`` joins them with straight segments. Eye, centre, up (renormalised)
    and fovy are interpolated alike."""

    kind = "keyframes"

    def __init__(self, keys, frames: int = 60, *, closed: bool = False, interpolation: str = "catmull-rom",
                 up=None, fovy: float | None = None, near: float | None = None, far: float | None = None):
        if isinstance(keys, (str, bytes, dict)) or not hasattr(keys, "__iter__"):
            raise ArgumentError(f"keys must be a list of keyframes ({{'eye': ..., 'center': ...}}), got {keys!r}")
        keys = list(keys)
        if not keys:
            raise ArgumentError("keys must hold at least one keyframe")
        self.frames = _count(frames, "frames")
        self.closed = bool(closed)
        if interpolation not in ("catmull-rom", "linear"):
            raise ArgumentError(f"interpolation must be catmull-rom or linear, got {interpolation!r}")
        self.interpolation = interpolation
        self.up = _opt_vector(up, "up")
        self.fovy, _, _, self.near, self.far = _common(fovy, None, None, near, far)
        self.keys = []
        for k, key in enumerate(keys):
            if not isinstance(key, dict):
                raise ArgumentError(f"keys[{k}] must be a dict with eye and center, got {key!r}")
            unknown = set(key) - {"eye", "center", "up", "fovy"}
            if unknown:
                raise ArgumentError(f"keys[{k}]: unknown field {sorted(unknown)[0]!r} (known: eye, center, up, fovy)")
            if "eye" not in key or "center" not in key:
                raise ArgumentError(f"keys[{k}] needs an eye and a center")
            eye, center = vector(key["eye"], f"keys[{k}].eye"), vector(key["center"], f"keys[{k}].center")
            if np.linalg.norm(eye - center) < 1e-12:
                raise ArgumentError(f"keys[{k}]: eye and center must differ")
            up_k = _opt_vector(key.get("up"), f"keys[{k}].up")
            if up_k is not None:
                _unit(up_k, f"keys[{k}].up")
            fovy_k = _opt_number(key.get("fovy"), f"keys[{k}].fovy", 0.0, 180.0, "a number of degrees in (0, 180)")
            self.keys.append({"eye": eye, "center": center, "up": up_k, "fovy": fovy_k})

    def __len__(self) -> int:
        return self.frames

    def times(self) -> np.ndarray:
        """Each frame's position along the keys: 0 at the first key, 1 at the second ..."""
        k = len(self.keys)
        if self.closed:
            return np.arange(self.frames) * (k / self.frames)
        if self.frames == 1:
            return np.zeros(1)
        return np.linspace(0.0, k - 1.0, self.frames)

    def sample(self, values: np.ndarray, t: float) -> np.ndarray:
        """``values`` (one row per key) interpolated at time ``t``."""
        k = len(values)
        if k == 1:
            return values[0].copy()
        if self.closed:
            t = t % k
            i = min(int(math.floor(t)), k - 1)

            def at(j):
                return values[j % k]
        else:
            i = min(int(math.floor(t)), k - 2)

            def at(j):
                if j < 0:
                    return 2 * values[0] - values[1]
                if j > k - 1:
                    return 2 * values[k - 1] - values[k - 2]
                return values[j]
        s = t - i
        p0, p1, p2, p3 = at(i - 1), at(i), at(i + 1), at(i + 2)
        if self.interpolation == "linear":
            return (1 - s) * p1 + s * p2
        m1, m2 = (p2 - p0) / 2.0, (p3 - p1) / 2.0
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * p1 + (s3 - 2 * s2 + s) * m1 + (-2 * s3 + 3 * s2) * p2 + (s3 - s2) * m2)

    def cameras(self, scene=None, aspect=None, indices=None) -> list[Camera]:
        need_fit = self.up is None and any(k["up"] is None for k in self.keys) or \
            self.fovy is None and any(k["fovy"] is None for k in self.keys)
        f = framing(scene) if need_fit else None
        up0 = self.up if self.up is not None else (f.up if f is not None else np.array([0.0, 1.0, 0.0]))
        fovy0 = self.fovy if self.fovy is not None else (f.fovy if f is not None else DEFAULT_FOVY)
        eyes = np.array([k["eye"] for k in self.keys])
        centers = np.array([k["center"] for k in self.keys])
        ups = np.array([k["up"] / np.linalg.norm(k["up"]) if k["up"] is not None else up0 for k in self.keys])
        fovys = np.array([[k["fovy"] if k["fovy"] is not None else fovy0] for k in self.keys])
        times = self.times()
        out = []
        for i in (range(self.frames) if indices is None else indices):
            t = times[self._check_index(i)]
            fovy = float(np.clip(self.sample(fovys, t)[0], 1e-3, 179.0))
            out.append(_look_at(self.sample(eyes, t), self.sample(centers, t), self.sample(ups, t), fovy,
                                self.near, self.far))
        return out

    def to_dict(self) -> dict:
        keys = [_clean(k) for k in self.keys]
        return _clean({"kind": self.kind, "frames": self.frames, "keys": keys, "closed": self.closed,
                       "interpolation": self.interpolation, "up": self.up, "fovy": self.fovy, "near": self.near,
                       "far": self.far})


class RandomViews(CameraPath):
    """``views`` cameras at seeded random directions from the centre, uniform over
    the sphere (``hemisphere=True``: over the half above the plane across up; or
    between ``min_elevation`` and ``max_elevation`` degrees), all at ``radius`` and
    looking at the centre. The same seed gives the same views on any machine
    (numpy's PCG64), and view ``i`` does not depend on how many views there are,
    so a dataset can be extended. Centre, up, radius and fovy are fitted to the
    scene where ``None``."""

    kind = "random"

    def __init__(self, views: int = 100, *, seed: int = 0, hemisphere: bool = False,
                 min_elevation: float | None = None, max_elevation: float | None = None, radius: float | None = None,
                 center=None, up=None, fovy: float | None = None, margin: float = DEFAULT_MARGIN,
                 near: float | None = None, far: float | None = None):
        self.views = _count(views, "views")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ArgumentError(f"seed must be a whole number >= 0, got {seed!r}")
        self.seed = int(seed)
        self.hemisphere = bool(hemisphere)
        lo_default = 0.0 if self.hemisphere else -90.0
        self.min_elevation = _opt_number(min_elevation, "min_elevation", -90.000001, 90.000001,
                                         "a number of degrees in [-90, 90]")
        self.max_elevation = _opt_number(max_elevation, "max_elevation", -90.000001, 90.000001,
                                         "a number of degrees in [-90, 90]")
        lo = self.min_elevation if self.min_elevation is not None else lo_default
        hi = self.max_elevation if self.max_elevation is not None else 90.0
        if lo >= hi:
            raise ArgumentError(f"min_elevation must be below max_elevation, got {lo} and {hi}")
        self._range = (lo, hi)
        self.center, self.up = _center_and_up(center, up)
        self.fovy, self.radius, self.margin, self.near, self.far = _common(fovy, radius, margin, near, far)

    def __len__(self) -> int:
        return self.views

    def angles(self, indices=None) -> np.ndarray:
        """(views, 2): each view's azimuth and elevation in degrees (uniform in area:
        the sine of the elevation is uniform); with ``indices``, those views' only
        (each drawn where it lies in the seeded stream, so the work is the views
        asked for, not the views declared)."""
        if indices is None:
            u = np.random.default_rng(self.seed).random((self.views, 2))
        else:
            u = np.empty((len(indices), 2))
            for row, i in enumerate(indices):
                stream = np.random.PCG64(self.seed)  # what default_rng(seed) draws from
                stream.advance(2 * self._check_index(i))  # two doubles a view, one 64-bit draw each
                u[row] = np.random.Generator(stream).random(2)
        lo, hi = (math.sin(math.radians(a)) for a in self._range)
        elevation = np.degrees(np.arcsin(np.clip(lo + (hi - lo) * u[:, 0], -1.0, 1.0)))
        return np.stack([360.0 * u[:, 1], elevation], axis=1)

    def cameras(self, scene=None, aspect=None, indices=None) -> list[Camera]:
        f = framing(scene)
        up = self.up / np.linalg.norm(self.up) if self.up is not None else f.up
        fovy = self.fovy if self.fovy is not None else f.fovy
        center = self.center if self.center is not None else f.center
        radius = self.radius if self.radius is not None else f.fit_radius(fovy, aspect, self.margin)
        wanted = list(range(self.views) if indices is None else indices)
        out = []
        for az, el in self.angles(None if indices is None else wanted):
            out.append(_look_at(center + radius * direction(az, el, up), center, up, fovy, self.near, self.far))
        return out

    def to_dict(self) -> dict:
        return _clean({"kind": self.kind, "views": self.views, "seed": self.seed, "hemisphere": self.hemisphere,
                       "min_elevation": self.min_elevation, "max_elevation": self.max_elevation,
                       "radius": self.radius, "center": self.center, "up": self.up, "fovy": self.fovy,
                       "margin": self.margin, "near": self.near, "far": self.far})


_PATHS = {"orbit": Orbit, "keyframes": KeyframePath, "random": RandomViews}


def path_from_dict(spec) -> CameraPath:
    """A :class:`CameraPath` from ``{"kind": "orbit"|"keyframes"|"random", ...}``
    (the other fields are the class's arguments)."""
    if isinstance(spec, CameraPath):
        return spec
    if not isinstance(spec, dict):
        raise ArgumentError(f"a camera path must be an object with a kind ({', '.join(PATH_KINDS)}), got {spec!r}")
    kind = spec.get("kind")
    if kind not in _PATHS:
        raise ArgumentError(f"path kind must be one of {', '.join(PATH_KINDS)}, got {kind!r}")
    args = {k: v for k, v in spec.items() if k != "kind"}
    cls = _PATHS[kind]
    import inspect

    params = inspect.signature(cls.__init__).parameters
    unknown = [k for k in args if k not in params or k == "self"]
    if unknown:
        known = ", ".join(p for p in params if p != "self")
        raise ArgumentError(f"{kind} path: unknown field {unknown[0]!r} (known: {known})")
    try:
        return cls(**args)
    except TypeError as exc:  # a missing required field
        raise ArgumentError(f"{kind} path: {exc}") from None


# -------------------------------------------------------------------------------------
# single cameras as plain data

_CAMERA_FIELDS = ("eye", "center", "up", "view", "fovy", "near", "far", "fx", "fy", "cx", "cy", "kind", "xmag", "ymag",
                  "aperture", "focus_distance")


def camera_from_dict(spec, width: int | None = None, height: int | None = None) -> Camera:
    """A camera from plain data, placed by ``eye``/``center``/``up`` (``up``
    defaults to +y) or by a 4x4 world-to-eye ``view`` (rows as nested lists), with
    a perspective ``fovy`` (default 45), OpenCV intrinsics ``fx``, ``fy``, ``cx``,
    ``cy`` (pixels; needs ``width`` and ``height``), or ``"kind": "orthographic"``
    with ``xmag``/``ymag``. ``near``/``far`` default to ``None``: fitted to the scene."""
    if isinstance(spec, Camera):
        return spec
    if not isinstance(spec, dict):
        raise ArgumentError(f"a camera must be an object (eye/center/up or view, fovy ...), got {spec!r}")
    unknown = [k for k in spec if k not in _CAMERA_FIELDS]
    if unknown:
        raise ArgumentError(f"camera: unknown field {unknown[0]!r} (known: {', '.join(_CAMERA_FIELDS)})")
    near, far = spec.get("near"), spec.get("far")
    intrinsics = [k for k in ("fx", "fy", "cx", "cy") if k in spec]
    if intrinsics:
        if len(intrinsics) != 4:
            raise ArgumentError("camera: intrinsics need all of fx, fy, cx and cy")
        if width is None or height is None:
            raise ArgumentError("camera: intrinsics need the image size")
        # A frustum is given at its own near plane: near defaults to 0.1 here; far of None is fitted.
        cam = Camera.from_intrinsics(spec["fx"], spec["fy"], spec["cx"], spec["cy"], width, height,
                                     near=0.1 if near is None else near, far=100.0 if far is None else far)
        cam.far = None if far is None else cam.far
    elif spec.get("kind", "perspective") == "orthographic":
        cam = Camera.orthographic(spec.get("xmag", 1.0), spec.get("ymag", 1.0), near, far)
    elif spec.get("kind", "perspective") == "perspective":
        cam = Camera.perspective(spec.get("fovy", DEFAULT_FOVY), None, near, far)
    else:
        raise ArgumentError(f"camera kind must be perspective or orthographic, got {spec.get('kind')!r}")
    if "aperture" in spec or "focus_distance" in spec:  # checked as Camera checks them
        lens = Camera(cam.kind, fovy=cam.fovy, aperture=spec.get("aperture", 0.0),
                      focus_distance=spec.get("focus_distance"))
        cam.aperture, cam.focus_distance = lens.aperture, lens.focus_distance
    if "view" in spec:
        if "eye" in spec or "center" in spec:
            raise ArgumentError("camera: give either view or eye/center/up, not both")
        cam.set_view(matrix4(spec["view"], "camera view"))
    elif "eye" in spec or "center" in spec:
        if "eye" not in spec or "center" not in spec:
            raise ArgumentError("camera: eye and center go together")
        eye, center = vector(spec["eye"], "camera eye"), vector(spec["center"], "camera center")
        if np.linalg.norm(eye - center) < 1e-12:
            raise ArgumentError("camera: eye and center must differ")
        up = vector(spec.get("up", (0.0, 1.0, 0.0)), "camera up")
        _unit(up, "camera up")
        cam.look_at(eye, center, up)
    else:
        raise ArgumentError("camera: place it with eye and center (and up), or with a 4x4 view")
    return cam


def camera_to_dict(camera: Camera) -> dict:
    """The plain-data form of a perspective or orthographic camera (see
    :func:`camera_from_dict`)."""
    if camera.kind == "frustum":
        raise ArgumentError("camera_to_dict: frustum cameras have no plain-data form; use intrinsics")
    d: dict = {}
    if camera.kind == "orthographic":
        d.update(kind="orthographic", xmag=camera.xmag, ymag=camera.ymag)
    else:
        d["fovy"] = camera.fovy
    if camera.center is not None:
        d.update(eye=camera.eye.tolist(), center=camera.center.tolist(), up=camera.up.tolist())
    else:
        d["view"] = camera.view.tolist()
    if camera.aperture > 0:
        d["aperture"] = camera.aperture
    if camera.focus_distance is not None:
        d["focus_distance"] = camera.focus_distance
    if camera.near is not None:
        d["near"] = camera.near
    if camera.far is not None:
        d["far"] = camera.far
    return d


__all__ = ["CameraPath", "Framing", "KeyframePath", "Orbit", "PATH_KINDS", "RandomViews", "basis",
           "camera_from_dict", "camera_to_dict", "direction", "framing", "path_from_dict"]
