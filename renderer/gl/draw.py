"""Drawing a scene into whatever framebuffer is bound: the one piece of rendering
code shared by every target (offscreen images, depth, and later the window)."""

from __future__ import annotations

import moderngl
import numpy as np

from .. import transforms
from ..camera import Camera
from ..errors import RendererError
from ..light import MAX_LIGHTS, SpotLight
from ..material import ILLUMINATIONS, SHADINGS
from ..scene import Drawable, PlacedLight, Scene
from .context import collect_garbage
from .gpu_mesh import GpuMesh
from .gpu_texture import GpuTexture
from .resource_cache import ResourceCache
from .shaders import ShaderLibrary

_F4 = np.float32
SHADING_CODES = {name: i for i, name in enumerate(SHADINGS)}  # as shaders/include/material.glsl
ILLUMINATION_CODES = {name: i for i, name in enumerate(ILLUMINATIONS)}
NO_SPOT = -2.0  # cos(cutoff) below -1: no cone


def _override(overrides, name):
    if overrides is None:
        return None
    if isinstance(overrides, dict):
        return overrides.get(name)
    return getattr(overrides, name, None)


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

    def __init__(self, ctx: moderngl.Context, limits: dict | None = None):
        self.ctx = ctx
        if limits is None:
            from .context import gl_info

            limits = gl_info(ctx)
        self.shaders = ShaderLibrary(ctx)
        self.meshes: ResourceCache[GpuMesh] = ResourceCache(lambda mesh: GpuMesh(ctx, mesh))
        self.textures: ResourceCache[GpuTexture] = ResourceCache(lambda tex: GpuTexture(ctx, tex, limits))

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
        spot = np.zeros((MAX_LIGHTS, 4), _F4)
        spot[:, 3] = NO_SPOT
        spot_exponent = np.zeros(MAX_LIGHTS, _F4)
        for i, placed in enumerate(frame.lights):
            light = placed.light
            to_eye = frame.view @ placed.world
            h = to_eye @ light.homogeneous()
            if light.homogeneous()[3] != 0.0:
                h = np.append(h[:3] / h[3], 1.0)
            else:
                h[3] = 0.0
            pos[i] = h
            col[i] = light.color
            att[i] = light.attenuation
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                # OpenGL transforms the spot direction by the model-view's upper 3x3.
                d = to_eye[:3, :3] @ np.asarray(light.direction)
                spot[i, :3] = d / np.linalg.norm(d)
                spot[i, 3] = np.cos(np.radians(light.cutoff))
                spot_exponent[i] = light.exponent
        return n, pos, col, att, spot, spot_exponent

    def _program(self, kind: str) -> moderngl.Program:
        frag = "depth.frag" if kind == "depth" else "mesh.frag"
        return self.shaders.program("mesh.vert", frag, {"MAX_LIGHTS": MAX_LIGHTS})

    def draw(self, frame: FrameSetup, kind: str = "color", overrides=None) -> None:
        """Draw every drawable of ``frame`` into the bound framebuffer (already
        cleared by the caller).

        ``overrides`` (a dict or an object with these attributes, each optional):
        ``shading`` and ``illumination`` replace every material's, ``srgb`` encodes
        the output with the sRGB transfer function."""
        ctx = self.ctx
        self.meshes.collect()
        self.textures.collect()
        collect_garbage(ctx)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        prog = self._program(kind)
        _set(prog, "projection", frame.projection.T)
        shading_override = _override(overrides, "shading")
        illumination_override = _override(overrides, "illumination")
        if shading_override is not None and shading_override not in SHADING_CODES:
            raise RendererError(f"shading must be one of {', '.join(SHADINGS)}, got {shading_override!r}")
        if illumination_override is not None and illumination_override not in ILLUMINATION_CODES:
            raise RendererError(f"illumination must be one of {', '.join(ILLUMINATIONS)}, got {illumination_override!r}")
        if kind == "color":
            n, pos, col, att, spot, spot_exponent = self._light_arrays(frame)
            _set_int(prog, "num_lights", n)
            _set(prog, "light_position", pos)
            _set(prog, "light_color", col)
            _set(prog, "light_attenuation", att)
            _set(prog, "light_spot", spot)
            _set(prog, "light_spot_exponent", spot_exponent)
            _set_int(prog, "output_srgb", int(bool(_override(overrides, "srgb"))))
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
                _set(prog, "material_roughness", m.roughness)
                _set_int(prog, "shading_mode", SHADING_CODES[shading_override or m.shading])
                _set_int(prog, "illumination", ILLUMINATION_CODES[illumination_override or m.illumination])
                _set_int(prog, "use_vertex_color", int(gpu.has_colors))
                _set(prog, "uv_scale", m.uv_scale)
                if m.texture is not None and gpu.has_texcoords:
                    tex = self.textures.get(m.texture)
                    tex.use(0)
                    _set_int(prog, "material_texture", 0)
                    _set_int(prog, "has_texture", 1)
                    _set_int(prog, "texture_mirrored", int(tex.mirrored))
                else:
                    _set_int(prog, "has_texture", 0)
            gpu.draw(prog)

    def release(self) -> None:
        self.meshes.release()
        self.textures.release()
        self.shaders.release()


def _set(prog: moderngl.Program, name: str, value) -> None:
    member = prog.get(name, None)
    if member is not None:
        member.write(np.ascontiguousarray(value, dtype=_F4).tobytes())


def _set_int(prog: moderngl.Program, name: str, value: int) -> None:
    member = prog.get(name, None)
    if member is not None:
        member.value = int(value)
