"""Stereo: two eyes with parallel axes and off-axis (asymmetric) frusta.

A :class:`StereoCamera` splits one camera (the "cyclopean" eye) into a left and a
right eye, each moved by half the interocular distance along the camera's x axis.
The eyes look in the same direction (no toe-in, so no vertical parallax); each
eye's frustum is shifted sideways so that the two frusta share their cross-section
at the convergence distance: the plane that plays the part of the screen. A point
on that plane appears at the same pixel in both images; a point at eye-space depth
``z`` is displaced between the images (right minus left, in pixels, positive =
behind the screen) by

    d(z) = f_px * interocular * (1/convergence - 1/z)

where ``f_px`` is the focal length in pixels (``(width/2) * P[0][0]`` of the
projection; ``(height/2) / tan(fovy/2)`` for a perspective camera). See
:meth:`StereoCamera.disparity`.

:func:`side_by_side` and :func:`anaglyph` compose the two images (pure numpy);
:func:`render_stereo` renders both eyes with an :class:`~renderer.OffscreenRenderer`.
"""

from __future__ import annotations

import math

import numpy as np

from ..math import transforms
from ..scene.camera import Camera
from ..errors import ArgumentError
from ..scene.framing import scene_camera

MODES = ("side-by-side", "anaglyph")
DEFAULT_IOD_RATIO = 30.0  # interocular = convergence / 30 unless given


class EyeCamera(Camera):
    """One eye of a :class:`StereoCamera`: the base camera's view moved by
    ``offset`` along its x axis, and its frustum shifted by ``-offset * near /
    convergence`` so that it meets the other eye's at the convergence plane.

    It is a ``"frustum"`` camera whose bounds follow the image's aspect ratio and the
    near plane of each frame (``near``/``far`` of ``None`` are fitted to the scene
    as for any camera)."""

    def __init__(self, base: Camera, offset: float, convergence: float):
        if base.kind not in ("perspective", "frustum"):
            raise ArgumentError(f"stereo needs a perspective or frustum camera, not {base.kind!r}")
        super().__init__("frustum", aspect=base.aspect, near=base.near, far=base.far,
                         fovy=base.fovy if base.kind == "perspective" else 45.0)
        self.base = base
        self.offset = float(offset)
        self.convergence = float(convergence)
        self.set_view(transforms.translate(-self.offset, 0.0, 0.0) @ base.view)
        if base.near is not None and (base.aspect is not None or base.kind == "frustum"):
            self.bounds = self.frustum_bounds(base.aspect or 1.0, base.near)

    def frustum_bounds(self, aspect: float, near: float) -> tuple[float, float, float, float]:
        """``(left, right, bottom, top)`` at distance ``near`` for an image of the
        given aspect ratio (the base camera's own aspect, if it has one, wins)."""
        base = self.base
        if base.kind == "perspective":
            a = base.aspect if base.aspect is not None else aspect
            top = near * math.tan(math.radians(base.fovy) / 2.0)
            left, right, bottom = -top * a, top * a, -top
        else:
            k = near / base.near
            left, right, bottom, top = (v * k for v in base.bounds)
        shift = -self.offset * near / self.convergence
        return left + shift, right + shift, bottom, top

    def projection_matrix(self, aspect: float, near: float | None = None, far: float | None = None) -> np.ndarray:
        n = self.near if near is None else near
        f = self.far if far is None else far
        if n is None or f is None:
            raise ArgumentError("near and far are not known: pass them or let the renderer fit them")
        left, right, bottom, top = self.frustum_bounds(aspect, n)
        return transforms.frustum(left, right, bottom, top, n, f)

    def __repr__(self) -> str:
        return f"<EyeCamera offset={self.offset:g} convergence={self.convergence:g}>"


class StereoCamera:
    """Left and right eyes for ``camera`` (perspective or frustum).

    ``interocular`` is the distance between the eyes, ``convergence`` the eye-space
    depth of the plane of zero parallax, both in scene units. The eyes sit at
    ``-interocular/2`` (left) and ``+interocular/2`` (right) along the camera's x
    axis, with parallel viewing axes."""

    def __init__(self, camera: Camera, interocular: float, convergence: float):
        interocular, convergence = float(interocular), float(convergence)
        if not (math.isfinite(interocular) and interocular >= 0.0):
            raise ArgumentError(f"interocular distance must be finite and not negative, got {interocular}")
        if not (math.isfinite(convergence) and convergence > 0.0):
            raise ArgumentError(f"convergence distance must be positive, got {convergence}")
        if interocular > 1e6 * convergence:  # the eyes' frustum shifts would swamp their widths
            raise ArgumentError(f"interocular distance {interocular:g} is too large for the convergence distance "
                                f"{convergence:g} (at most a million times it)")
        self.camera = camera
        self.interocular = interocular
        self.convergence = convergence
        self.left = EyeCamera(camera, -interocular / 2.0, convergence)
        self.right = EyeCamera(camera, +interocular / 2.0, convergence)

    @property
    def eyes(self) -> tuple[EyeCamera, EyeCamera]:
        return self.left, self.right

    def focal_px(self, width: int, height: int) -> float:
        """Horizontal focal length in pixels of either eye for a ``width`` x ``height``
        image (the same for both, and for the base camera)."""
        near = self.camera.near if self.camera.near is not None else 1.0
        left, right, _, _ = self.left.frustum_bounds(width / height, near)
        return width * near / (right - left)

    def disparity(self, depth, width: int, height: int):
        """Predicted horizontal parallax, right image minus left image, in pixels,
        of a point at eye-space depth ``depth`` (distance along the viewing axis):
        ``f_px * interocular * (1/convergence - 1/depth)``; zero at the convergence
        distance, positive (uncrossed) behind it, negative in front."""
        z = np.asarray(depth, dtype=np.float64)
        return self.focal_px(width, height) * self.interocular * (1.0 / self.convergence - 1.0 / z)

    def __repr__(self) -> str:
        return f"<StereoCamera interocular={self.interocular:g} convergence={self.convergence:g}>"


# ------------------------------------------------------------------------------------
def _check_pair(left: np.ndarray, right: np.ndarray) -> None:
    if left.shape != right.shape:
        raise ArgumentError(f"left and right images differ in shape: {left.shape} vs {right.shape}")
    if left.ndim != 3 or left.shape[2] not in (3, 4):
        raise ArgumentError(f"expected (H, W, 3|4) images, got {left.shape}")


def side_by_side(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The left image, then the right one, in one image twice as wide (each eye at
    full size, for parallel/cross-eyed viewing or a side-by-side display)."""
    left, right = np.asarray(left), np.asarray(right)
    _check_pair(left, right)
    return np.concatenate([left, right], axis=1)


def anaglyph(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """A red-cyan anaglyph: red from the left image, green and blue from the right
    (alpha, if any, is the larger of the two)."""
    left, right = np.asarray(left), np.asarray(right)
    _check_pair(left, right)
    out = right.copy()
    out[..., 0] = left[..., 0]
    if out.shape[2] == 4:
        out[..., 3] = np.maximum(left[..., 3], right[..., 3])
    return out


def compose(left: np.ndarray, right: np.ndarray, mode: str) -> np.ndarray:
    if mode == "side-by-side":
        return side_by_side(left, right)
    if mode == "anaglyph":
        return anaglyph(left, right)
    raise ArgumentError(f"stereo mode must be one of {', '.join(MODES)}, got {mode!r}")


# ------------------------------------------------------------------------------------
def default_convergence(scene, camera: Camera) -> float:
    """The depth of the scene's centre of interest along the viewing axis: the
    camera's look-at centre where it records one, else the centre of the scene's
    bounds (else the distance to it, if it lies behind the eye; else 1)."""
    centre = getattr(camera, "center", None)
    if centre is None:
        bounds = scene.bounds() if scene is not None else None
        if bounds is None:
            return 1.0
        centre = bounds.mean(axis=0)
    centre = np.asarray(centre, dtype=np.float64).reshape(3)
    eye = camera.view @ np.append(centre, 1.0)
    depth = -float(eye[2])
    if depth > 1e-9:
        return depth
    dist = float(np.linalg.norm(eye[:3]))
    return dist if dist > 1e-9 else 1.0


def make_stereo(scene, camera: Camera | None = None, interocular: float | None = None,
                convergence: float | None = None) -> StereoCamera:
    """A :class:`StereoCamera` with the defaults of ``renderer render --stereo``:
    convergence at the scene's centre of interest, interocular = convergence / 30."""
    if camera is None:
        camera = scene_camera(scene)
    if convergence is None:
        convergence = default_convergence(scene, camera)
    if interocular is None:
        interocular = convergence / DEFAULT_IOD_RATIO
    return StereoCamera(camera, interocular, convergence)


def render_stereo(renderer, scene, camera: Camera | None = None, mode: str = "side-by-side",
                  interocular: float | None = None, convergence: float | None = None,
                  object_transform=None, **options) -> np.ndarray:
    """Render both eyes of ``scene`` with ``renderer`` (an OffscreenRenderer, each eye
    at its full size) and compose them: ``"side-by-side"`` gives (H, 2W, 4),
    ``"anaglyph"`` (H, W, 4). ``options`` (``shading``, ``illumination``) go to
    ``renderer.render`` for both eyes."""
    if mode not in MODES:
        raise ArgumentError(f"stereo mode must be one of {', '.join(MODES)}, got {mode!r}")
    stereo = make_stereo(scene, camera, interocular, convergence)
    options = {k: v for k, v in options.items() if v is not None}
    left = renderer.render(scene, stereo.left, object_transform, **options)
    right = renderer.render(scene, stereo.right, object_transform, **options)
    return compose(left, right, mode)
