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
LIGHTS_BINDING = 0  # the uniform-buffer binding point of the Lights block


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
        zs.append(-(d.mesh.corners() @ (view @ d.world).T)[:, 2])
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
        self._uniform_cache: dict[int, _Uniforms] = {}
        self._material_cache: dict[int, tuple] = {}
        self._light_buffer: moderngl.Buffer | None = None
        self._variants: dict[tuple, moderngl.Program] = {}

    def setup(self, scene: Scene, camera: Camera | None, aspect: float,
              object_transform: np.ndarray | None = None) -> FrameSetup:
        drawables, lights, cameras = scene.collect()
        if len(lights) > MAX_LIGHTS:
            raise RendererError(f"the scene has {len(lights)} lights; at most {MAX_LIGHTS} are supported")
        view, projection = resolve_camera(scene, camera, aspect, drawables, cameras)
        return FrameSetup(view, projection, drawables, lights, scene.background, object_transform)

    def _light_block(self, frame: FrameSetup) -> tuple[int, bool, bytes]:
        """The Lights uniform block (shaders/include/lights.glsl, std140): four
        arrays of MAX_LIGHTS vec4s, in eye space. Returns (count, any spot, bytes)."""
        block = np.zeros((4, MAX_LIGHTS, 4), _F4)
        position, color, attenuation, spot = block
        attenuation[:, 0] = 1.0
        spot[:, 3] = NO_SPOT
        any_spot = False
        for i, placed in enumerate(frame.lights):
            light = placed.light
            to_eye = frame.view @ placed.world
            h = to_eye @ light.homogeneous()
            if light.homogeneous()[3] != 0.0:
                h = np.append(h[:3] / h[3], 1.0)
            else:
                h[3] = 0.0
            position[i] = h
            color[i, :3] = light.color
            attenuation[i, :3] = light.attenuation
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                # OpenGL transforms the spot direction by the model-view's upper 3x3.
                d = to_eye[:3, :3] @ np.asarray(light.direction)
                spot[i, :3] = d / np.linalg.norm(d)
                spot[i, 3] = np.cos(np.radians(light.cutoff))
                color[i, 3] = light.exponent
                any_spot = True
        return len(frame.lights), any_spot, block.tobytes()

    def _program(self, kind: str, features: tuple = ()) -> moderngl.Program:
        """The program for a variant. ``features`` is (shading, illumination,
        texture (0 none, 1 sampled, 2 mirrored), vertex_colors, spot, srgb) for colour
        programs."""
        if kind == "depth":
            return self.shaders.program("depth.vert", "depth.frag")
        prog = self._variants.get(features)
        if prog is not None:
            return prog
        shading, illumination, textured, colors, spot, srgb = features
        defines = {
            "MAX_LIGHTS": MAX_LIGHTS, "SHADING": SHADING_CODES[shading], "ILLUMINATION": ILLUMINATION_CODES[illumination],
            "HAS_TEXTURE": int(textured), "HAS_VERTEX_COLOR": int(colors), "HAS_SPOT": int(spot), "OUTPUT_SRGB": int(srgb),
        }
        key = ("mesh.vert", "mesh.frag", tuple(sorted(defines.items())))
        if key not in self.shaders:
            # Compile the variant with and without spot-light code together, so that
            # adding or removing a spot light later never compiles a program.
            self.shaders.program("mesh.vert", "mesh.frag", {**defines, "HAS_SPOT": 1 - int(spot)})
        prog = self._variants[features] = self.shaders.program("mesh.vert", "mesh.frag", defines)
        return prog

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
        shading_override = _override(overrides, "shading")
        illumination_override = _override(overrides, "illumination")
        if shading_override is not None and shading_override not in SHADING_CODES:
            raise RendererError(f"shading must be one of {', '.join(SHADINGS)}, got {shading_override!r}")
        if illumination_override is not None and illumination_override not in ILLUMINATION_CODES:
            raise RendererError(f"illumination must be one of {', '.join(ILLUMINATIONS)}, got {illumination_override!r}")
        srgb = bool(_override(overrides, "srgb"))
        drawables = frame.drawables
        if not drawables:
            return
        model_views, normal_matrices = _matrices(frame.object_view, drawables, normals=kind == "color")
        projection = _bytes(frame.projection.T)
        num_lights = 0
        if kind == "color":
            num_lights, has_spot, block = self._light_block(frame)
            if self._light_buffer is None:
                self._light_buffer = ctx.buffer(reserve=len(block))
            self._light_buffer.write(block)
            self._light_buffer.bind_to_uniform_block(LIGHTS_BINDING)
        ready: dict[int, _Uniforms] = {}  # programs given this frame's uniforms
        last_material = None
        last_program = None
        for i, d in enumerate(drawables):
            gpu = self.meshes.get(d.mesh)
            m = d.material
            if kind == "color":
                # 0: none, 1: the sampler's wrap mode, 2: mirrored repeat (in the shader)
                textured = 0
                if m.texture is not None and gpu.has_texcoords:
                    textured = 2 if m.texture.wrap == "mirrored-repeat" else 1
                features = (shading_override or m.shading, illumination_override or m.illumination, textured,
                            gpu.has_colors, has_spot, srgb)
                prog = self._program("color", features)
            else:
                prog = self._program("depth")
            u = ready.get(prog.glo)
            if u is None:
                u = ready[prog.glo] = self._uniforms(prog)
                u.write("projection", projection)
                if kind == "color":
                    u.set("num_lights", num_lights)
                    u.bind_block("Lights", LIGHTS_BINDING)
            u.write("model_view", model_views[i])
            if normal_matrices is not None:
                u.write("normal_matrix", normal_matrices[i])
            if kind == "color" and (m is not last_material or prog is not last_program):
                for name, data in self._material_bytes(m):
                    u.write(name, data)
                if textured:
                    tex = self.textures.get(m.texture)
                    tex.use(0)
                    u.set("material_texture", 0)
                last_material, last_program = m, prog
            gpu.draw(prog)

    def _uniforms(self, prog: moderngl.Program) -> "_Uniforms":
        u = self._uniform_cache.get(prog.glo)
        if u is None or u.program is not prog:
            u = self._uniform_cache[prog.glo] = _Uniforms(prog)
        return u

    def _material_bytes(self, m) -> list:
        key = m.key()
        cached = self._material_cache.get(id(m))
        if cached is None or cached[0] != key or cached[1] is not m:
            # shaders/include/material.glsl: four vec4s, one uniform write per material
            packed = np.array([[*m.ambient, m.shininess], [*m.diffuse, m.roughness], [*m.specular, m.uv_scale[0]],
                               [*m.emission, m.uv_scale[1]]])
            data = [("material_data", _bytes(packed))]
            if len(self._material_cache) > 4096:
                self._material_cache.clear()
            cached = self._material_cache[id(m)] = (key, m, data)
        return cached[2]

    def release(self) -> None:
        self.meshes.release()
        self.textures.release()
        self.shaders.release()
        self._uniform_cache.clear()
        self._material_cache.clear()
        self._variants.clear()
        if self._light_buffer is not None:
            self._light_buffer.release()
            self._light_buffer = None


class _Uniforms:
    """A program's uniforms, looked up once; writes to uniforms the program does not
    have (optimized out, or not in this variant) are skipped."""

    def __init__(self, program: moderngl.Program):
        self.program = program
        self._members: dict = {}

    def _get(self, name: str):
        try:
            return self._members[name]
        except KeyError:
            member = self._members[name] = self.program.get(name, None)
            return member

    def write(self, name: str, data: bytes) -> None:
        member = self._get(name)
        if member is not None:
            member.write(data)

    def set(self, name: str, value: int) -> None:
        member = self._get(name)
        if member is not None:
            member.value = value

    def bind_block(self, name: str, binding: int) -> None:
        member = self._get(name)
        if member is not None and member.binding != binding:
            member.binding = binding


def _bytes(value) -> bytes:
    return np.ascontiguousarray(value, dtype=_F4).tobytes()


def _matrices(object_view: np.ndarray, drawables, normals: bool = True) -> tuple[list[bytes], list[bytes] | None]:
    """Model-view and (when ``normals``) normal matrices of every drawable,
    column-major float32 bytes, computed in one batch."""
    worlds = np.array([d.world for d in drawables])
    mv = object_view @ worlds  # (N, 4, 4)
    mv_t = np.ascontiguousarray(mv.transpose(0, 2, 1), dtype=_F4)  # column-major per matrix
    if not normals:
        return [m.tobytes() for m in mv_t], None
    upper = mv[:, :3, :3]
    try:
        normal = np.linalg.inv(upper).transpose(0, 2, 1)
    except np.linalg.LinAlgError:  # a singular one among them: take each alone
        normal = np.array([_normal_matrix(a) for a in upper])
    nm_t = np.ascontiguousarray(normal.transpose(0, 2, 1), dtype=_F4)
    return [m.tobytes() for m in mv_t], [m.tobytes() for m in nm_t]


def _normal_matrix(upper: np.ndarray) -> np.ndarray:
    try:
        return transforms.normal_matrix(upper)
    except ValueError:
        return np.linalg.pinv(upper).T
