"""The benchmark workloads, each built once as a neutral description (:class:`Spec`)
and then handed to the three variants: our renderer (:func:`to_renderer_scene`), the
bare-moderngl floor (``floor.py`` reads the Spec's arrays) and pyrender
(``pyrender_runner.py``).

W1  one sphere of about 80k triangles, 2 point lights
W2  1000 separate objects (own mesh, transform, colour) of 320 triangles each, 2 point lights
W3  one sphere of 2M triangles, 2 point lights
W4  a floor (textured, mipmapped, when ``renderer.Texture`` exists) plus the W1 sphere,
    8 point lights
W5  ``renderer render scenes/teapot_room.txt``, process start to PNG on disk
W6  1000 nodes sharing one mesh of 320 triangles (own transform and colour), 2 point lights

``Obj.closed`` says whether a mesh is closed (watertight, facing out), as the
programmer who built it knows: the floor culls back faces of closed meshes, as any
careful hand-written program does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import renderer
from renderer import Camera, Material, PointLight, Scene, shapes, transforms

ROOT = Path(__file__).resolve().parent.parent
W5_SCENE = ROOT / "scenes" / "teapot_room.txt"
WORKLOADS = ("W1", "W2", "W3", "W4", "W5", "W6")
DESCRIPTIONS = {
    "W1": "one sphere, ~80k triangles",
    "W2": "1000 objects x 320 triangles",
    "W3": "one mesh, 2M triangles",
    "W4": "floor + W1 sphere, 8 point lights",
    "W5": "`renderer render` teapot_room, process start to PNG",
    "W6": "1000 nodes sharing one 320-triangle mesh",
}


@dataclass
class Obj:
    mesh: renderer.Mesh
    model: np.ndarray                      # 4x4 world matrix
    ambient: tuple = (0.2, 0.2, 0.2)
    diffuse: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.0, 0.0, 0.0)
    emission: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    texture: np.ndarray | None = None      # (H, W, 4) uint8, top row first; modulates diffuse
    closed: bool = True                    # a closed mesh seen from outside: its back faces can be culled


@dataclass
class Light:
    position: tuple                        # world xyz (point) or direction toward the light
    color: tuple = (1.0, 1.0, 1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    directional: bool = False


@dataclass
class Spec:
    name: str
    objects: list[Obj]
    lights: list[Light]
    view: np.ndarray                       # world to eye
    fovy: float = 40.0
    near: float = 0.1
    far: float = 100.0
    background: tuple = (0.1, 0.1, 0.15)
    variant: str = ""                      # e.g. "textured" / "untextured" for W4
    eye: tuple = (0.0, 0.0, 5.0)
    center: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    extra: dict = field(default_factory=dict)

    @property
    def triangles(self) -> int:
        return sum(o.mesh.element_count // 3 for o in self.objects)

    def projection(self, aspect: float) -> np.ndarray:
        return transforms.perspective(self.fovy, aspect, self.near, self.far)

    def orbit_view(self, frame: int, frames: int) -> np.ndarray:
        """The view of turntable frame ``frame`` of ``frames``: the eye circles the
        centre about the up axis."""
        eye = np.asarray(self.eye, float) - np.asarray(self.center, float)
        up = np.asarray(self.up, float)
        rot = transforms.rotate(up, 360.0 * frame / frames)[:3, :3]
        return transforms.look_at(np.asarray(self.center) + rot @ eye, self.center, self.up)


def _look(spec_kwargs, eye, center=(0, 0, 0), up=(0, 1, 0)):
    spec_kwargs.update(view=transforms.look_at(eye, center, up), eye=tuple(eye), center=tuple(center), up=tuple(up))
    return spec_kwargs


TWO_LIGHTS = [Light((3.0, 4.0, 5.0), (0.9, 0.85, 0.8), (1.0, 0.02, 0.01)),
              Light((-4.0, 1.0, 3.0), (0.3, 0.35, 0.5), (1.0, 0.0, 0.0))]


def checkerboard(size: int = 512, squares: int = 16) -> np.ndarray:
    i = (np.arange(size) * squares // size) % 2
    board = (i[:, None] ^ i[None, :]).astype(bool)
    img = np.empty((size, size, 4), np.uint8)
    img[board] = (230, 230, 220, 255)
    img[~board] = (60, 70, 90, 255)
    return img


def build(name: str) -> Spec:
    """The workload's scene (W1-W4; W5 is built from its scene file)."""
    sphere_material = dict(ambient=(0.1, 0.05, 0.05), diffuse=(0.8, 0.3, 0.2), specular=(0.9, 0.9, 0.9), shininess=60.0)
    if name == "W1":
        objs = [Obj(shapes.sphere(1.0, 200, 200), np.eye(4), **sphere_material)]
        return Spec("W1", objs, TWO_LIGHTS, **_look({}, (0.0, 0.6, 3.6)), near=1.0, far=10.0)
    if name == "W3":
        objs = [Obj(shapes.sphere(1.0, 1000, 1000), np.eye(4), **sphere_material)]
        return Spec("W3", objs, TWO_LIGHTS, **_look({}, (0.0, 0.6, 3.6)), near=1.0, far=10.0)
    if name in ("W2", "W6"):
        base = shapes.sphere(0.18, 16, 11)  # 16 * 2 * 10 = 320 triangles
        rng = np.random.default_rng(1000)
        objs = []
        for i in range(1000):
            x, y, z = i % 10, (i // 10) % 10, i // 100
            # W2: its own mesh (a separate vertex array and buffers); W6: all share one. Its own
            # transform and colour either way.
            mesh = base if name == "W6" else renderer.Mesh(base.positions, base.normals, base.texcoords,
                                                             indices=base.indices, name=f"ball{i}")
            model = transforms.translate(x - 4.5, y - 4.5, z - 4.5) @ transforms.rotate((0, 1, 0), 37.0 * i) \
                @ transforms.scale(1.0, 1.0 + 0.2 * (i % 3), 1.0)
            objs.append(Obj(mesh, model, ambient=(0.05, 0.05, 0.05), diffuse=tuple(rng.uniform(0.2, 0.9, 3)),
                            specular=(0.5, 0.5, 0.5), shininess=30.0))
        return Spec(name, objs, TWO_LIGHTS, **_look({}, (9.0, 7.0, 16.0)), near=5.0, far=40.0, fovy=45.0)
    if name == "W4":
        textured, variant = hasattr(renderer, "Texture"), "untextured (renderer.Texture not available)"
        if textured:
            try:
                texture_kwargs(checkerboard(8, 2))
                variant = "textured, mipmapped 512x512 checkerboard"
            except Exception as exc:  # the API is being added; fall back rather than fail
                textured, variant = False, f"untextured (renderer.Texture exists but: {exc})"
        floor_obj = Obj(shapes.plane(12.0, 12.0, 1), transforms.translate(0, -1.0, 0) @ transforms.rotate((1, 0, 0), -90),
                        ambient=(0.05, 0.05, 0.05), diffuse=(0.7, 0.7, 0.7), specular=(0.2, 0.2, 0.2), shininess=20.0,
                        texture=checkerboard() if textured else None, closed=False)
        objs = [floor_obj, Obj(shapes.sphere(1.0, 200, 200), np.eye(4), **sphere_material)]
        lights = []
        for k in range(8):
            a = 2 * math.pi * k / 8
            hue = np.array([0.5 + 0.5 * math.cos(a), 0.5 + 0.5 * math.cos(a + 2.1), 0.5 + 0.5 * math.cos(a + 4.2)])
            lights.append(Light((3.0 * math.cos(a), 1.5 + 0.5 * (k % 2), 3.0 * math.sin(a)), tuple(0.35 * hue),
                                (1.0, 0.05, 0.02)))
        return Spec("W4", objs, lights, **_look({}, (0.0, 2.0, 5.5), (0, -0.3, 0)), near=0.5, far=30.0,
                    variant=variant)
    if name == "W5":
        return from_scene_file(W5_SCENE)
    raise ValueError(f"unknown workload {name!r}")


def from_scene_file(path) -> Spec:
    """A Spec equivalent to what ``renderer render PATH`` draws (for the floor and
    pyrender runs of W5)."""
    from renderer.scene.framing import fit_depth_range  # preparation only, not timed

    scene = renderer.load_scene(path)
    drawables, placed, _ = scene.collect()
    objs = [Obj(d.mesh, d.world, d.material.ambient, d.material.diffuse, d.material.specular,
                d.material.emission, d.material.shininess, closed=d.mesh.closed) for d in drawables]
    lights = []
    for p in placed:
        h = p.world_homogeneous()
        directional = h[3] == 0.0
        pos = h[:3] if directional else h[:3] / h[3]
        lights.append(Light(tuple(pos), p.light.color, p.light.attenuation, directional))
    cam = scene.camera
    near, far = fit_depth_range(cam.view, drawables, cam.near, cam.far)
    return Spec("W5", objs, lights, cam.view, fovy=cam.fovy, near=near, far=far, background=scene.background,
                extra={"scene_path": str(path)})


def to_renderer_scene(spec: Spec) -> tuple[Scene, Camera]:
    """Our renderer's Scene and Camera for ``spec``, through the public API."""
    scene = Scene(background=spec.background)
    for o in spec.objects:
        kwargs = dict(ambient=o.ambient, diffuse=o.diffuse, specular=o.specular, emission=o.emission,
                      shininess=o.shininess)
        if o.texture is not None:
            kwargs.update(texture_kwargs(o.texture))
        scene.add(o.mesh, matrix=o.model, material=Material(**kwargs))
    for light in spec.lights:
        if light.directional:
            scene.add(renderer.DirectionalLight(direction=light.position, color=light.color))
        else:
            scene.add(PointLight(position=light.position, color=light.color, attenuation=light.attenuation))
    camera = Camera.perspective(fovy=spec.fovy, near=spec.near, far=spec.far).set_view(spec.view)
    return scene, camera


def texture_kwargs(image: np.ndarray) -> dict:
    """Material arguments that put ``image`` on a material, for whichever form
    ``renderer.Texture`` takes (it is being added); raises if none fits."""
    import inspect

    Texture = renderer.Texture
    tex = None
    for kwargs in ({"filter": "trilinear", "wrap": "repeat"}, {"mipmap": True}, {}):
        try:
            tex = Texture(image, **kwargs)
            break
        except TypeError:
            continue
    if tex is None:
        raise RuntimeError("cannot construct renderer.Texture(image)")
    params = inspect.signature(Material).parameters
    for name in ("diffuse_texture", "texture", "diffuse_map"):
        if name in params:
            return {name: tex}
    raise RuntimeError(f"Material takes no texture argument (has {', '.join(params)})")
