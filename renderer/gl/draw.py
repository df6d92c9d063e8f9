"""Drawing a frame into whatever framebuffer is bound: the one piece of rendering
code shared by every target (offscreen images, depth, the window). What is drawn
and with which program is said by a pass (:mod:`renderer.render.passes`): this
module only executes it."""

from __future__ import annotations

import moderngl
import numpy as np

from ..math import transforms
from ..scene.light import MAX_LIGHTS, SpotLight
from .context import collect_garbage, gl_info
from .gpu_mesh import GpuMesh
from .gpu_texture import GpuTexture
from .programs import ProgramLibrary
from .resource_cache import ResourceCache

_F4 = np.float32
NO_SPOT = -2.0  # cos(cutoff) below -1: no cone
LIGHTS_BINDING = 0  # the uniform-buffer binding point of the Lights block
SHADOWS_BINDING = 1  # ... of the Shadows block
SHADOW_UNIT = 1  # the texture unit of the shadow atlas (0: the material's texture)


def light_block(view: np.ndarray, lights) -> tuple[bool, bytes]:
    """The Lights uniform block (shaders/include/lights.glsl, std140): four arrays
    of MAX_LIGHTS vec4s, in eye space. Returns (any spot light, bytes)."""
    block = np.zeros((4, MAX_LIGHTS, 4), _F4)
    position, color, attenuation, spot = block
    attenuation[:, 0] = 1.0
    spot[:, 3] = NO_SPOT
    any_spot = False
    for i, placed in enumerate(lights):
        light = placed.light
        to_eye = view @ placed.world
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
    return any_spot, block.tobytes()


class SceneDrawer:
    """Executes passes with the programs in ``shaders/``; owns the per-context
    caches (programs, mesh buffers, textures, uniform handles)."""

    def __init__(self, ctx: moderngl.Context, limits: dict | None = None):
        self.ctx = ctx
        if limits is None:
            limits = gl_info(ctx)
        self.programs = ProgramLibrary(ctx)
        self.meshes: ResourceCache[GpuMesh] = ResourceCache(lambda mesh: GpuMesh(ctx, mesh))
        self.textures: ResourceCache[GpuTexture] = ResourceCache(lambda tex: GpuTexture(ctx, tex, limits))
        self._uniform_cache: dict[int, _Uniforms] = {}
        self._material_cache: dict[int, tuple] = {}
        self._light_buffer: moderngl.Buffer | None = None
        self._shadow_buffer: moderngl.Buffer | None = None
        self._variants: dict = {}  # variant key -> program

    def program(self, variant):
        """The program of a variant key (see :mod:`renderer.render.variants`),
        compiled with its companions on first use."""
        prog = self._variants.get(variant)
        if prog is None:
            for companion in variant.companions():
                if ProgramLibrary.key(companion.stages, companion.defines()) not in self.programs:
                    self.programs.program(companion.stages, companion.defines())
            prog = self._variants[variant] = self.programs.program(variant.stages, variant.defines())
        return prog

    def draw(self, frame, render_pass) -> None:
        """Draw every drawable of ``frame`` with ``render_pass`` into the bound
        framebuffer (already cleared by the caller)."""
        ctx = self.ctx
        self.meshes.collect()
        self.textures.collect()
        collect_garbage(ctx)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        drawables = frame.drawables
        if not drawables:
            return
        lights, normals, materials = render_pass.uses_lights, render_pass.uses_normals, render_pass.uses_materials
        model_views, normal_matrices = _matrices(frame.object_view, drawables, normals=normals)
        projection = _bytes(frame.projection.T)
        any_spot = False
        if lights:
            any_spot, block = light_block(frame.view, frame.lights)
            if self._light_buffer is None:
                self._light_buffer = ctx.buffer(reserve=len(block))
            self._light_buffer.write(block)
            self._light_buffer.bind_to_uniform_block(LIGHTS_BINDING)
        shadows = getattr(render_pass, "shadows", None)
        if shadows is not None:
            if self._shadow_buffer is None or self._shadow_buffer.size != len(shadows.block):
                if self._shadow_buffer is not None:
                    self._shadow_buffer.release()
                self._shadow_buffer = ctx.buffer(reserve=len(shadows.block))
            self._shadow_buffer.write(shadows.block)
            self._shadow_buffer.bind_to_uniform_block(SHADOWS_BINDING)
            shadows.texture.use(SHADOW_UNIT)
        ready: dict[int, _Uniforms] = {}  # programs given this frame's uniforms
        last_material = None
        last_program = None
        ctx.wireframe = render_pass.wireframe
        bias = getattr(render_pass, "depth_bias", None)
        if bias is not None:
            ctx.polygon_offset = bias
        try:
            for i, d in enumerate(drawables):
                gpu = self.meshes.get(d.mesh)
                m = d.material
                variant = render_pass.variant(m, gpu, any_spot)
                prog = self.program(variant)
                u = ready.get(prog.glo)
                if u is None:
                    u = ready[prog.glo] = self._uniforms(prog)
                    u.write("projection", projection)
                    if lights:
                        u.set("num_lights", len(frame.lights))
                        u.bind_block("Lights", LIGHTS_BINDING)
                    if shadows is not None:
                        u.bind_block("Shadows", SHADOWS_BINDING)
                        u.set("shadow_atlas", SHADOW_UNIT)
                u.write("model_view", model_views[i])
                if normal_matrices is not None:
                    u.write("normal_matrix", normal_matrices[i])
                if materials and (m is not last_material or prog is not last_program):
                    for name, data in self._material_bytes(m):
                        u.write(name, data)
                    if variant.texture != "none":
                        self.textures.get(m.texture).use(0)
                        u.set("material_texture", 0)
                    last_material, last_program = m, prog
                gpu.draw(prog)
        finally:
            ctx.wireframe = False
            if bias is not None:
                ctx.polygon_offset = (0.0, 0.0)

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
        self.programs.release()
        self._uniform_cache.clear()
        self._material_cache.clear()
        self._variants.clear()
        for buffer in (self._light_buffer, self._shadow_buffer):
            if buffer is not None:
                buffer.release()
        self._light_buffer = self._shadow_buffer = None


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
