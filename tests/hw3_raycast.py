"""An independent reading of a course HW3 scene, for tests: its own small parser
and a numpy ray caster, written from the course's spec (COURSE-NOTES.md section 2)
and sharing no code with ``renderer``.

It answers, per pixel, what the course's ray tracer does that a rasterizer does not:
whether the surface seen there is in shadow for any light, and whether its mirror
ray (weighted by the specular colour) hits anything. Where neither applies the
course's image is the local lighting equation alone,

    I = A + E + sum_i L_i att_i (D max(N.L, 0) + S max(N.H, 0)^s),

which :func:`local_shading` evaluates, and which a rasterizer must reproduce. Only
triangles, spheres (under any affine transform) and point and directional lights:
what the course's scenes use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

EPS = 1e-3  # the spec's shadow-ray offset, along the ray (COURSE-NOTES 2.3)


@dataclass
class Material:
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    shininess: float


@dataclass
class Hw3Scene:
    width: int = 640
    height: int = 480
    eye: np.ndarray = None
    center: np.ndarray = None
    up: np.ndarray = None
    fovy: float = 45.0
    attenuation: tuple = (1.0, 0.0, 0.0)
    lights: list = field(default_factory=list)      # (kind, xyz, rgb), kind "point" or "directional"
    triangles: list = field(default_factory=list)   # (a, b, c, material), world space
    spheres: list = field(default_factory=list)     # (matrix, centre, radius, material)
    materials: list = field(default_factory=list)   # one per primitive id: triangles first, then spheres


def _rotate(axis, degrees):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    t = math.radians(degrees)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.eye(4)
    m[:3, :3] = math.cos(t) * np.eye(3) + (1 - math.cos(t)) * np.outer(a, a) + math.sin(t) * k
    return m


def parse(text: str) -> Hw3Scene:
    """The HW3 commands the course scenes use, with the spec's defaults."""
    s = Hw3Scene()
    stack = [np.eye(4)]
    state = dict(ambient=np.full(3, 0.2), diffuse=np.zeros(3), specular=np.zeros(3), emission=np.zeros(3),
                 shininess=0.0)
    vertices = []

    def material():
        return Material(state["ambient"].copy(), state["diffuse"].copy(), state["specular"].copy(),
                        state["emission"].copy(), state["shininess"])

    for line in text.splitlines():
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        cmd, v = words[0], [float(x) for x in words[1:] if _is_number(x)]
        top = stack[-1]
        if cmd == "size":
            s.width, s.height = int(v[0]), int(v[1])
        elif cmd == "camera":
            s.eye, s.center, s.up, s.fovy = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9]), v[9]
        elif cmd in ("ambient", "diffuse", "specular", "emission"):
            state[cmd] = np.array(v[:3])
        elif cmd == "shininess":
            state["shininess"] = v[0]
        elif cmd == "attenuation":
            s.attenuation = tuple(v[:3])
        elif cmd in ("point", "directional"):
            w = 1.0 if cmd == "point" else 0.0
            p = top @ np.array([*v[:3], w])
            s.lights.append((cmd, p[:3], np.array(v[3:6])))
        elif cmd == "vertex":
            vertices.append(np.array(v[:3]))
        elif cmd == "tri":
            a, b, c = (top @ np.append(vertices[int(i)], 1.0) for i in v[:3])
            s.triangles.append((a[:3], b[:3], c[:3], material()))
        elif cmd == "sphere":
            s.spheres.append((top.copy(), np.array(v[:3]), v[3], material()))
        elif cmd == "translate":
            m = np.eye(4)
            m[:3, 3] = v[:3]
            stack[-1] = top @ m
        elif cmd == "scale":
            stack[-1] = top @ np.diag([*v[:3], 1.0])
        elif cmd == "rotate":
            stack[-1] = top @ _rotate(v[:3], v[3])
        elif cmd == "pushTransform":
            stack.append(top.copy())
        elif cmd == "popTransform":
            stack.pop()
    s.materials = [t[3] for t in s.triangles] + [sp[3] for sp in s.spheres]
    return s


def _is_number(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def camera_rays(s: Hw3Scene, step: int = 1):
    """Origins and unit directions (H, W, 3) through the pixel centres (slides L10
    p.2); every ``step``-th row and column only, with step > 1."""
    w = (s.eye - s.center) / np.linalg.norm(s.eye - s.center)
    u = np.cross(s.up, w)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    ty = math.tan(math.radians(s.fovy) / 2)
    tx = ty * s.width / s.height
    j = np.arange(0, s.width, step) + 0.5
    i = np.arange(0, s.height, step) + 0.5
    alpha = tx * (j - s.width / 2) / (s.width / 2)
    beta = ty * (s.height / 2 - i) / (s.height / 2)
    d = alpha[None, :, None] * u + beta[:, None, None] * v - w
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return np.broadcast_to(s.eye, d.shape).copy(), d


def _dot(a, b):
    return a[:, 0] * b[0] + a[:, 1] * b[1] + a[:, 2] * b[2]


def intersect(s: Hw3Scene, origins: np.ndarray, dirs: np.ndarray):
    """Nearest hit of each ray (N, 3): distance t (inf for a miss), primitive id
    (-1 for a miss) and the unit surface normal there (facing the ray's origin)."""
    n = len(origins)
    best = np.full(n, np.inf)
    ident = np.full(n, -1)
    normal = np.zeros((n, 3))
    ox, oy, oz = origins.T
    dx, dy, dz = dirs.T
    for k, (a, b, c, _) in enumerate(s.triangles):  # Moller-Trumbore
        e1, e2 = b - a, c - a
        px, py, pz = dy * e2[2] - dz * e2[1], dz * e2[0] - dx * e2[2], dx * e2[1] - dy * e2[0]  # d x e2
        det = px * e1[0] + py * e1[1] + pz * e1[2]
        ok = np.abs(det) > 1e-12
        inv = 1.0 / np.where(ok, det, 1.0)
        tx, ty, tz = ox - a[0], oy - a[1], oz - a[2]
        uu = (tx * px + ty * py + tz * pz) * inv
        qx, qy, qz = ty * e1[2] - tz * e1[1], tz * e1[0] - tx * e1[2], tx * e1[1] - ty * e1[0]  # tv x e1
        vv = (dx * qx + dy * qy + dz * qz) * inv
        t = (qx * e2[0] + qy * e2[1] + qz * e2[2]) * inv
        hit = ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (t > 0) & (t < best)
        best[hit], ident[hit] = t[hit], k
        face = np.cross(e1, e2)
        normal[hit] = face / np.linalg.norm(face)
    for k, (m, centre, radius, _) in enumerate(s.spheres):
        inv_m = np.linalg.inv(m)
        o = origins @ inv_m[:3, :3].T + inv_m[:3, 3] - centre
        d = dirs @ inv_m[:3, :3].T
        qa = (d * d).sum(1)
        qb = 2 * (o * d).sum(1)
        qc = (o * o).sum(1) - radius * radius
        disc = qb * qb - 4 * qa * qc
        root = np.sqrt(np.maximum(disc, 0))
        t0, t1 = (-qb - root) / (2 * qa), (-qb + root) / (2 * qa)
        t = np.where(t0 > 0, t0, t1)
        hit = (disc >= 0) & (t > 0) & (t < best)
        best[hit], ident[hit] = t[hit], len(s.triangles) + k
        local = o[hit] + t[hit, None] * d[hit]
        nrm = local @ inv_m[:3, :3]  # (M^-T n) as a row vector: n M^-1
        normal[hit] = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    facing = (normal * dirs).sum(1) > 0
    normal[facing] *= -1
    return best, ident, normal


@dataclass
class Analysis:
    """Per pixel (of the ``step``-subsampled grid), from the course's ray tracer's
    rules with one mirror bounce:

    * ``ident``: the primitive seen (-1: none);
    * ``local``: the local lighting equation with every light visible, which is what
      a rasterizer draws;
    * ``shadowed``: the part of ``local`` that comes from lights the point does not
      see (the ray tracer leaves it out);
    * ``mirror``: the specular colour times what the mirror ray sees (itself lit
      only by the lights it sees);
    * ``modelled``: the model is the whole of the course's value: something is hit,
      the mirror ray ends on a surface that does not reflect (or on nothing) and
      nothing is clamped. There the course's image is
      ``local - shadowed + mirror``;
    * ``specular``: the surface reflects (its specular colour is not 0).
    """
    ident: np.ndarray
    local: np.ndarray
    shadowed: np.ndarray
    mirror: np.ndarray
    modelled: np.ndarray
    specular: np.ndarray

    @property
    def traced(self) -> np.ndarray:
        """The course's ray tracer's colour, where ``modelled``."""
        return self.local - self.shadowed + self.mirror


def _unseen(s: Hw3Scene, p, per_light, candidates):
    """The light that the points ``p`` (where ``candidates``) would get from the
    lights they do not see."""
    lost = np.zeros(p.shape)
    for (kind, xyz, _), contribution in zip(s.lights, per_light):
        if kind == "point":
            to_light = xyz - p
            dist = np.linalg.norm(to_light, axis=1)
            l = to_light / np.maximum(dist, 1e-12)[:, None]
        else:
            l = np.broadcast_to(xyz / np.linalg.norm(xyz), p.shape)
            dist = np.full(len(p), np.inf)
        idx = np.nonzero(candidates & (contribution.max(axis=1) > 0))[0]  # only there can a shadow matter
        ts, _, _ = intersect(s, p[idx] + EPS * l[idx], l[idx])
        dark = idx[ts < dist[idx] - EPS]
        lost[dark] += contribution[dark]
    return lost


def analyse(s: Hw3Scene, step: int = 1) -> Analysis:
    origins, dirs = camera_rays(s, step)
    shape = dirs.shape[:2]
    o, d = origins.reshape(-1, 3), dirs.reshape(-1, 3)
    t, ident, normal = intersect(s, o, d)
    hit = ident >= 0
    p = o + np.where(hit, t, 0)[:, None] * d
    local, per_light = local_shading(s, p, normal, -d, ident)
    shadowed = _unseen(s, p, per_light, hit)
    specular = np.array([m.specular for m in s.materials] + [np.zeros(3)])[ident]
    reflective = specular.max(axis=1) > 0
    modelled = hit.copy()
    mirror = np.zeros(p.shape)
    idx = np.nonzero(hit & reflective)[0]
    r = d[idx] - 2 * (d[idx] * normal[idx]).sum(1, keepdims=True) * normal[idx]
    q0 = p[idx] + EPS * r  # offset along the ray, as the course's tracer does
    tr, ir, nr = intersect(s, q0, r)
    bounce = ir >= 0
    again = bounce & (np.array([m.specular.max() > 0 for m in s.materials] + [False])[ir])
    modelled[idx[again]] = False  # a second bounce: beyond this model
    keep = bounce & ~again
    q = q0[keep] + tr[keep, None] * r[keep]
    seen, seen_per_light = local_shading(s, q, nr[keep], -r[keep], ir[keep])
    seen = np.clip(seen - _unseen(s, q, seen_per_light, np.ones(len(q), bool)), 0, 1)
    mirror[idx[keep]] = specular[idx[keep]] * seen
    traced = local - shadowed + mirror
    modelled &= (local.max(axis=1) <= 1) & (traced.max(axis=1) <= 1)  # no clamping on either side
    return Analysis(ident.reshape(shape), local.reshape(*shape, 3), shadowed.reshape(*shape, 3),
                    mirror.reshape(*shape, 3), modelled.reshape(shape), reflective.reshape(shape))


def local_shading(s: Hw3Scene, p, normal, to_eye, ident):
    """The lighting equation with every light visible, no mirror term (0 where
    nothing is hit), and each light's share of it."""
    out = np.zeros(p.shape)
    per_light = [np.zeros(p.shape) for _ in s.lights]
    kc, kl, kq = s.attenuation
    for k, m in enumerate(s.materials):
        sel = ident == k
        if not sel.any():
            continue
        n, v, q = normal[sel], to_eye[sel], p[sel]
        c = np.broadcast_to(m.ambient + m.emission, q.shape).copy()
        for i, (kind, xyz, rgb) in enumerate(s.lights):
            if kind == "point":
                to_light = xyz - q
                dist = np.linalg.norm(to_light, axis=1, keepdims=True)
                l = to_light / dist
                att = 1.0 / (kc + kl * dist + kq * dist * dist)
            else:
                l = np.broadcast_to(xyz / np.linalg.norm(xyz), q.shape)
                att = 1.0
            h = l + v
            h /= np.linalg.norm(h, axis=1, keepdims=True)
            n_l = np.maximum((n * l).sum(1, keepdims=True), 0)
            n_h = np.maximum((n * h).sum(1, keepdims=True), 0)
            term = att * rgb * (m.diffuse * n_l + m.specular * n_h ** m.shininess)
            per_light[i][sel] = term
            c += term
        out[sel] = c
    return out, per_light
