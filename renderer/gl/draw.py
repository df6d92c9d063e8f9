"""Drawing a scene into whatever framebuffer is bound: the one piece of rendering
code shared by every target (offscreen images, depth, and later the window)."""

from __future__ import annotations

import moderngl
import numpy as np

from .. import transforms
from ..camera import Camera
from ..errors import RendererError
from ..light import MAX_LIGHTS
from ..scene import Drawable, PlacedLight, Scene
from .context import collect_garbage
from .gpu_mesh import GpuMeshCache
from .shaders import ShaderLibrary

_F4 = np.float32


class FrameSetup:
    """Everything about one frame that does not depend on the object drawn."""

    def __init__(self, view: np.ndarray, projection: np.ndarray, drawables: list[Drawable],
                 lights: list[PlacedLight], background, object_transform: np.ndarray | None = None):
        self.view = view
        # Geometry's model-view is view @ object_transform @ world; lights' is view @ world.
        self.object_view = view if object_transform is None else view @ object_transform
        self.projection = projection
        self.drawables = drawables
        self.lights = lights
        self.background = background


def resolve_camera(scene: Scene, camera: Camera | None, aspect: float, drawables: list[Drawable],
                   cameras) -> tuple[np.ndarray, np.ndarray]:
    """View and projection matrices for a frame. The camera is the one given, else
    the scene's own (from its file), else the first camera node in the graph (whose
    world matrix places it: view = camera.view @ inverse(world))."""
    view = None
    if camera is None:
        camera = scene.camera
    if camera is None and cameras:
        camera, world = cameras[0]
        view = camera.view @ np.linalg.inv(world)
    if camera is None:
        raise RendererError("nothing to look through: pass a Camera, or give the scene one (a `camera` line)")
    if view is None:
        view = camera.view
    near, far = camera.near, camera.far
    if near is None or far is None:
        near, far = fit_depth_range(view, drawables, near, far)
    return view, camera.projection_matrix(aspect, near, far)


def fit_depth_range(view: np.ndarray, drawables: list[Drawable], near=None, far=None) -> tuple[float, float]:
    """Near and far planes that enclose the scene's bounding boxes in eye space."""
    zs = []
    for d in drawables:
        lo, hi = d.mesh.bounds()
        box = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        zs.append(-(box @ (view @ d.world).T)[:, 2])
    if not zs:
        return near or 0.1, far or 100.0
    depth = np.concatenate(zs)
    far_fit = max(float(depth.max()) * 1.01, 1e-3)
    near_fit = float(depth.min()) * 0.99
    near_fit = near_fit if near_fit > far_fit * 1e-4 else far_fit * 1e-4
    return (near if near is not None else near_fit), (far if far is not None else far_fit)


class SceneDrawer:
    """Draws scenes with the programs in ``shaders/``; owns the per-context caches."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.shaders = ShaderLibrary(ctx)
        self.meshes = GpuMeshCache(ctx)

    def setup(self, scene: Scene, camera: Camera | None, aspect: float,
              object_transform: np.ndarray | None = None) -> FrameSetup:
        drawables, lights, cameras = scene.collect()
        if len(lights) > MAX_LIGHTS:
            raise RendererError(f"the scene has {len(lights)} lights; at most {MAX_LIGHTS} are supported")
        view, projection = resolve_camera(scene, camera, aspect, drawables, cameras)
        return FrameSetup(view, projection, drawables, lights, scene.background, object_transform)

    def _light_arrays(self, frame: FrameSetup):
        n = len(frame.lights)
        pos = np.zeros((MAX_LIGHTS, 4), _F4)
        col = np.zeros((MAX_LIGHTS, 3), _F4)
        att = np.zeros((MAX_LIGHTS, 3), _F4)
        att[:, 0] = 1.0
        for i, placed in enumerate(frame.lights):
            h = frame.view @ placed.world_homogeneous()
            if placed.light.homogeneous()[3] != 0.0:
                h = np.append(h[:3] / h[3], 1.0)
            else:
                h[3] = 0.0
            pos[i] = h
            col[i] = placed.light.color
            att[i] = placed.light.attenuation
        return n, pos, col, att

    def _program(self, kind: str) -> moderngl.Program:
        frag = "depth.frag" if kind == "depth" else "mesh.frag"
        return self.shaders.program("mesh.vert", frag, {"MAX_LIGHTS": MAX_LIGHTS})

    def draw(self, frame: FrameSetup, kind: str = "color") -> None:
        """Draw every drawable of ``frame`` into the bound framebuffer (already
        cleared by the caller)."""
        ctx = self.ctx
        self.meshes.collect()
        collect_garbage(ctx)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        prog = self._program(kind)
        _set(prog, "projection", frame.projection.T)
        if kind == "color":
            n, pos, col, att = self._light_arrays(frame)
            _set_int(prog, "num_lights", n)
            _set(prog, "light_position", pos)
            _set(prog, "light_color", col)
            _set(prog, "light_attenuation", att)
        for d in frame.drawables:
            mv = frame.object_view @ d.world
            _set(prog, "model_view", mv.T)
            try:
                nm = transforms.normal_matrix(mv)
            except ValueError:
                nm = np.linalg.pinv(mv[:3, :3]).T
            _set(prog, "normal_matrix", nm.T)
            gpu = self.meshes.get(d.mesh)
            if kind == "color":
                m = d.material
                _set(prog, "material_ambient", m.ambient)
                _set(prog, "material_diffuse", m.diffuse)
                _set(prog, "material_specular", m.specular)
                _set(prog, "material_emission", m.emission)
                _set(prog, "material_shininess", m.shininess)
                _set_int(prog, "use_vertex_color", int(gpu.has_colors))
            gpu.draw(prog)

    def release(self) -> None:
        self.meshes.release()
        self.shaders.release()


def _set(prog: moderngl.Program, name: str, value) -> None:
    member = prog.get(name, None)
    if member is not None:
        member.write(np.ascontiguousarray(value, dtype=_F4).tobytes())


def _set_int(prog: moderngl.Program, name: str, value: int) -> None:
    member = prog.get(name, None)
    if member is not None:
        member.value = int(value)
