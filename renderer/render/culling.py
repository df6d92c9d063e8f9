"""What need not be drawn, decided per object in numpy before any GL call:
objects wholly outside the view frustum are skipped, and the back faces of closed
meshes (:attr:`renderer.Mesh.closed`) are culled, which changes no pixel of an
opaque closed mesh seen from outside.

Both tests are conservative. An object is skipped only if all eight corners of its
bounding box lie outside the same clip plane. Back faces are culled only when the
eye, and the whole near-plane rectangle around it, lies outside the object's
bounding box (in eye space): from inside a closed mesh, or with the near plane
cutting it open, its back faces are what one sees, so it is drawn two-sided.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..scene.graph import Drawable


def object_corners(drawables: list[Drawable]) -> np.ndarray:
    """(N, 8, 4): the corners of each object's bounding box, homogeneous, in its
    own space."""
    return np.stack([d.mesh.corners() for d in drawables]) if drawables else np.zeros((0, 8, 4))


def outside_frustum(drawables: list[Drawable], model_views: np.ndarray, projection: np.ndarray,
                    corners: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool: whether each object's bounding box lies wholly outside one of
    the six clip planes (-w <= x, y, z <= w). ``corners``: :func:`object_corners`
    of the drawables, where already at hand."""
    if not drawables:
        return np.zeros(0, bool)
    if corners is None:
        corners = object_corners(drawables)
    clip = corners @ (projection @ model_views).transpose(0, 2, 1)  # (N, 8, 4) clip space
    xyz, w = clip[..., :3], clip[..., 3:]
    above = np.all(xyz > w, axis=1)  # (N, 3): every corner beyond +w on that axis
    below = np.all(xyz < -w, axis=1)
    return np.any(above | below, axis=1)


def near_reach(projection: np.ndarray) -> float:
    """How far from the eye the near-plane rectangle reaches (eye space): the
    largest distance of its corners."""
    projection = np.asarray(projection, dtype=np.float64)
    return _near_reach(projection.tobytes())


@lru_cache(maxsize=64)  # one projection a camera: the same from frame to frame
def _near_reach(projection_bytes: bytes) -> float:
    inverse = np.linalg.inv(np.frombuffer(projection_bytes, np.float64).reshape(4, 4))
    ndc = np.array([[x, y, -1.0, 1.0] for x in (-1.0, 1.0) for y in (-1.0, 1.0)])
    eye = ndc @ inverse.T
    eye = eye[:, :3] / eye[:, 3:]
    return float(np.linalg.norm(eye, axis=1).max())


NEVER, ALWAYS, OUTSIDE = 0, 1, 2  # culling_rule(): back faces kept, culled, culled when seen from outside


def culling_rule(drawable: Drawable) -> int:
    """Whether an object's back faces may be culled: ``double_sided`` decides
    where its material sets it (NEVER, ALWAYS); else a closed mesh's are when seen
    from outside (OUTSIDE), an open one's never."""
    material = drawable.material
    sided = material.double_sided if material is not None else None
    if sided is None:
        return OUTSIDE if drawable.mesh.closed else NEVER
    return NEVER if sided else ALWAYS


def cull_back_faces(drawables: list[Drawable], model_views: np.ndarray, projection: np.ndarray,
                    corners: np.ndarray | None = None, rules: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool: whether each object's back faces are culled, by its
    :func:`culling_rule`. ``corners`` (:func:`object_corners`) and ``rules`` (N,)
    of the drawables, where already at hand."""
    if rules is None:
        rules = np.array([culling_rule(d) for d in drawables], np.int8)
    out = rules == ALWAYS
    auto = np.flatnonzero(rules == OUTSIDE)
    if len(auto):
        corners = np.stack([drawables[i].mesh.corners() for i in auto]) if corners is None else corners[auto]
        eye = (corners @ model_views[auto].transpose(0, 2, 1))[..., :3]  # (M, 8, 3) eye space
        reach = near_reach(projection)
        lo, hi = eye.min(axis=1) - reach, eye.max(axis=1) + reach
        eye_inside = np.all((lo <= 0.0) & (hi >= 0.0), axis=1)
        out[auto] = ~eye_inside
    return out


def mirrored(model_views: np.ndarray) -> np.ndarray:
    """(N,) bool: whether each model-view turns the winding over (a negative
    determinant: an odd number of mirroring scales), so that front faces are
    clockwise on screen."""
    if len(model_views) == 0:
        return np.zeros(0, bool)
    return np.linalg.det(model_views[:, :3, :3]) < 0.0
