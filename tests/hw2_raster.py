"""An independent reading of the course's HW2 teapot scenes, for tests: its own
parser, the course's own mesh (``teapot.obj``, re-centred as the skeleton's
``initTeapot`` does) and a numpy z-buffer rasterizer with per-pixel HW2 lighting,
written from COURSE-NOTES.md section 1 and sharing no code with ``renderer``.

Our renderer draws the teapot from the Newell patches, a different tessellation of
the same surface, so its pixels agree with this one's to within the silhouette and
the highlights, not exactly; what this gives is where the teapot must be, which way
up, and how it must be lit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Object:
    kind: str
    size: float
    matrix: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    shininess: float


@dataclass
class Hw2Scene:
    width: int = 500
    height: int = 500
    eye: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 5.0]))
    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fovy: float = 90.0
    lights: list = field(default_factory=list)  # (x, y, z, w), (r, g, b)
    objects: list = field(default_factory=list)


def _rotate(axis, degrees):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    t = math.radians(degrees)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.eye(4)
    m[:3, :3] = math.cos(t) * np.eye(3) + (1 - math.cos(t)) * np.outer(a, a) + math.sin(t) * k
    return m


def parse(text: str) -> Hw2Scene:
    s = Hw2Scene()
    stack = [np.eye(4)]
    state = dict(ambient=np.zeros(3), diffuse=np.zeros(3), specular=np.zeros(3), emission=np.zeros(3), shininess=0.0)
    for line in text.splitlines():
        if not line.strip() or line[0] == "#":
            continue
        words = line.split()
        cmd, v = words[0], [float(x) for x in words[1:]]
        top = stack[-1]
        if cmd == "size":
            s.width, s.height = int(v[0]), int(v[1])
        elif cmd == "camera":
            s.eye, s.center, s.up, s.fovy = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9]), v[9]
        elif cmd == "light":
            s.lights.append((top @ np.array(v[0:4]), np.array(v[4:7])))
        elif cmd in ("ambient", "diffuse", "specular", "emission"):
            state[cmd] = np.array(v[:3])
        elif cmd == "shininess":
            state["shininess"] = v[0]
        elif cmd in ("teapot", "cube", "sphere"):
            s.objects.append(Object(cmd, v[0], top.copy(), **{k: np.copy(x) for k, x in state.items()}))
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
    return s


def course_teapot(path):
    """teapot.obj as the course's Geometry.cpp loads it: positions re-centred on
    (0, avgY, avgZ) and scaled by 1.58, normals only normalized; faces ``v//n``
    with one index for both."""
    vs, ns, faces = [], [], []
    for line in open(path):
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            vs.append([float(x) for x in w[1:4]])
        elif w[0] == "vn":
            ns.append([float(x) for x in w[1:4]])
        elif w[0] == "f":
            faces.append([int(x.split("/")[0]) - 1 for x in w[1:4]])
    v = np.array(vs)
    avg_y = (v[:, 1].min() + v[:, 1].max()) / 2 - 0.02
    avg_z = (v[:, 2].min() + v[:, 2].max()) / 2
    v = (v - [0.0, avg_y, avg_z]) * 1.58
    n = np.array(ns)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return v, n, np.array(faces)


def look_at(eye, center, up):
    w = eye - center
    w = w / np.linalg.norm(w)
    u = np.cross(up, w)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = u, v, w
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fovy, aspect, near=0.1, far=99.0):
    f = 1 / math.tan(math.radians(fovy) / 2)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def render_teapots(scene: Hw2Scene, obj_path):
    """(covered (H, W) bool, colour (H, W, 3) floats in [0, 1]) of the scene's
    teapots, rasterized at pixel centres with a z-buffer and lit per pixel with
    the HW2 equation I = A + E + sum_i L_i (D max(N.L, 0) + S max(N.H, 0)^s),
    from eye-space positions and normals interpolated perspective-correctly."""
    w, h = scene.width, scene.height
    view = look_at(scene.eye, scene.center, scene.up)
    proj = perspective(scene.fovy, w / h)
    depth = np.full((h, w), np.inf)
    pos = np.zeros((h, w, 3))
    nrm = np.zeros((h, w, 3))
    owner = np.full((h, w), -1)
    base_v, base_n, faces = course_teapot(obj_path)
    for k, obj in enumerate(scene.objects):
        if obj.kind != "teapot":
            continue
        mv = view @ obj.matrix @ np.diag([obj.size] * 3 + [1.0])
        eye_p = base_v @ mv[:3, :3].T + mv[:3, 3]
        eye_n = base_n @ np.linalg.inv(mv[:3, :3])  # (M^-T n) as rows
        clip = np.c_[eye_p, np.ones(len(eye_p))] @ proj.T
        inv_w = 1 / clip[:, 3]
        ndc = clip[:, :3] * inv_w[:, None]
        sx = (ndc[:, 0] + 1) / 2 * w
        sy = (1 - ndc[:, 1]) / 2 * h  # image rows from the top
        for a, b, c in faces:
            x0, x1 = max(int(math.floor(min(sx[a], sx[b], sx[c]) - 0.5)), 0), min(int(math.ceil(max(sx[a], sx[b], sx[c]))), w)
            y0, y1 = max(int(math.floor(min(sy[a], sy[b], sy[c]) - 0.5)), 0), min(int(math.ceil(max(sy[a], sy[b], sy[c]))), h)
            if x0 >= x1 or y0 >= y1:
                continue
            px, py = np.meshgrid(np.arange(x0, x1) + 0.5, np.arange(y0, y1) + 0.5)
            area = (sx[b] - sx[a]) * (sy[c] - sy[a]) - (sx[c] - sx[a]) * (sy[b] - sy[a])
            if abs(area) < 1e-12:
                continue
            l0 = ((sx[b] - px) * (sy[c] - py) - (sx[c] - px) * (sy[b] - py)) / area
            l1 = ((sx[c] - px) * (sy[a] - py) - (sx[a] - px) * (sy[c] - py)) / area
            l2 = 1 - l0 - l1
            inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0)
            if not inside.any():
                continue
            z = l0 * ndc[a, 2] + l1 * ndc[b, 2] + l2 * ndc[c, 2]
            region = depth[y0:y1, x0:x1]
            win = inside & (z < region) & (z >= -1) & (z <= 1)
            if not win.any():
                continue
            region[win] = z[win]
            # perspective-correct weights
            q0, q1, q2 = l0 * inv_w[a], l1 * inv_w[b], l2 * inv_w[c]
            qs = q0 + q1 + q2
            q0, q1, q2 = q0 / qs, q1 / qs, q2 / qs
            for out, attr in ((pos, eye_p), (nrm, eye_n)):
                val = q0[..., None] * attr[a] + q1[..., None] * attr[b] + q2[..., None] * attr[c]
                out[y0:y1, x0:x1][win] = val[win]
            owner[y0:y1, x0:x1][win] = k
    covered = owner >= 0
    colour = np.zeros((h, w, 3))
    lights = [((view @ p), rgb) for p, rgb in scene.lights]  # lights: the view only, as the course's students
    for k, obj in enumerate(scene.objects):
        sel = owner == k
        if not sel.any():
            continue
        p = pos[sel]
        n = nrm[sel]
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        v = -p / np.linalg.norm(p, axis=1, keepdims=True)
        c = np.broadcast_to(obj.ambient + obj.emission, p.shape).copy()
        for lp, rgb in lights:
            if lp[3] == 0:
                l = np.broadcast_to(lp[:3] / np.linalg.norm(lp[:3]), p.shape)
            else:
                l = lp[:3] / lp[3] - p
                l /= np.linalg.norm(l, axis=1, keepdims=True)
            hv = l + v
            hv /= np.linalg.norm(hv, axis=1, keepdims=True)
            n_l = np.maximum((n * l).sum(1, keepdims=True), 0)
            n_h = np.maximum((n * hv).sum(1, keepdims=True), 0)
            c += rgb * (obj.diffuse * n_l + obj.specular * n_h ** obj.shininess)
        colour[sel] = np.clip(c, 0, 1)
    return covered, colour
