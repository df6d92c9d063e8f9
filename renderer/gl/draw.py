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
# Per-instance attributes of instanced draws (shaders/mesh.vert, depth.vert, include/material.glsl):
# (uses normals, uses materials) -> (moderngl format, attribute names)
INSTANCE_LAYOUTS = {
    (True, True): ("16f 9f 16f/i", ("instance_model_view", "instance_normal_matrix", "instance_material")),
    (True, False): ("16f 9f/i", ("instance_model_view", "instance_normal_matrix")),
    (False, True): ("16f 16f/i", ("instance_model_view", "instance_material")),
    (False, False): ("16f/i", ("instance_model_view",)),
}


def light_block(view: np.ndarray, lights) -> tuple[bool, bytes]:
    """The Lights uniform block (shaders/include/lights.glsl, std140): MAX_LIGHTS
    records of four vec4s (position, colour, attenuation, spot), in eye space.
    Returns (any spot light, bytes)."""
    block = np.zeros((MAX_LIGHTS, 4, 4), _F4)
    block[:, 2, 0] = 1.0  # attenuation kc
    block[:, 3, 3] = NO_SPOT
    any_spot = False
    for i, placed in enumerate(lights):
        light = placed.light
        to_eye = view @ placed.world
        h = to_eye @ light.homogeneous()
        if light.homogeneous()[3] != 0.0:
            h = np.append(h[:3] / h[3], 1.0)
        else:
            h[3] = 0.0
        position, color, attenuation, spot = block[i]
        position[:] = h
        color[:3] = light.color
        attenuation[:3] = light.attenuation
        if isinstance(light, SpotLight) and light.cutoff != 180.0:
            # OpenGL transforms the spot direction by the model-view's upper 3x3.
            d = to_eye[:3, :3] @ np.asarray(light.direction)
            spot[:3] = d / np.linalg.norm(d)
            spot[3] = np.cos(np.radians(light.cutoff))
            color[3] = light.exponent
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
        self.draw_calls = 0  # in the last draw()
        self.instancing = True  # draw objects sharing a mesh and a program in one call (off: one call each)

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
        framebuffer (already cleared by the caller).

        Consecutive objects that share a mesh and a program are drawn in one
        instanced call where the pass allows it (see :func:`draw_batches`)."""
        ctx = self.ctx
        self.meshes.collect()
        self.textures.collect()
        collect_garbage(ctx)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        ctx.cull_face = "back"
        ctx.front_face = "ccw"
        self.draw_calls = 0
        drawables = frame.drawables
        if not drawables:
            return
        lights, normals, materials = render_pass.uses_lights, render_pass.uses_normals, render_pass.uses_materials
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
        gpus = [self.meshes.get(d.mesh) for d in drawables]
        variants = [render_pass.variant(d.material, g, any_spot, len(frame.lights)) for d, g in zip(drawables, gpus)]
        batches = draw_batches(frame, variants, self.instancing and render_pass.instancing)
        model_views = _column_major(frame.model_views)  # (N, 16) float32
        normal_matrices = _column_major(_normal_matrices(frame.model_views)) if normals else None  # (N, 9)
        projection = _bytes(frame.projection.T)
        layout = INSTANCE_LAYOUTS[(normals, materials)]
        ready: dict[int, _Uniforms] = {}  # programs given this frame's uniforms
        last_material = None
        last_program = None
        culling, clockwise = False, False
        ctx.wireframe = render_pass.wireframe
        bias = getattr(render_pass, "depth_bias", None)
        if bias is not None:
            ctx.polygon_offset = bias
        try:
            for variant, members in batches:
                first = members[0]
                cull, cw = bool(frame.cull_back[first]), bool(frame.mirrored[first])
                if cull != culling:
                    (ctx.enable if cull else ctx.disable)(moderngl.CULL_FACE)
                    culling = cull
                if cw != clockwise:
                    ctx.front_face = "cw" if cw else "ccw"
                    clockwise = cw
                gpu, m = gpus[first], drawables[first].material
                instanced = len(members) > 1
                prog = self.program(variant.instancing() if instanced else variant)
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
                if materials and getattr(variant, "texture", "none") != "none" \
                        and (instanced or m is not last_material or prog is not last_program):
                    self.textures.get(m.texture).use(0)
                    u.set("material_texture", 0)
                if instanced:
                    columns = [model_views[members]]
                    if normals:
                        columns.append(normal_matrices[members])
                    if materials:
                        columns.append(np.stack([self._material_array(drawables[i].material) for i in members]))
                    data = np.ascontiguousarray(np.hstack(columns), dtype=_F4)
                    gpu.draw_instanced(prog, data.tobytes(), len(members), layout)
                    last_material = None
                else:
                    u.write("model_view", model_views[first].tobytes())
                    if normals:
                        u.write("normal_matrix", normal_matrices[first].tobytes())
                    if materials and (m is not last_material or prog is not last_program):
                        u.write("material_data", self._material_array(m).tobytes())
                        last_material, last_program = m, prog
                    gpu.draw(prog)
                self.draw_calls += 1
        finally:
            ctx.wireframe = False
            if bias is not None:
                ctx.polygon_offset = (0.0, 0.0)
            ctx.disable(moderngl.CULL_FACE)
            ctx.front_face = "ccw"

    def _uniforms(self, prog: moderngl.Program) -> "_Uniforms":
        u = self._uniform_cache.get(prog.glo)
        if u is None or u.program is not prog:
            u = self._uniform_cache[prog.glo] = _Uniforms(prog)
        return u

    def _material_array(self, m) -> np.ndarray:
        """The material as shaders/include/material.glsl packs it: four vec4s (16
        float32), one uniform write per material, or one mat4 per instance."""
        key = m.key()
        cached = self._material_cache.get(id(m))
        if cached is None or cached[0] != key or cached[1] is not m:
            packed = np.array([[*m.ambient, m.shininess], [*m.diffuse, m.roughness], [*m.specular, m.uv_scale[0]],
                               [*m.emission, m.uv_scale[1]]], dtype=_F4).reshape(16)
            if len(self._material_cache) > 4096:
                self._material_cache.clear()
            cached = self._material_cache[id(m)] = (key, m, packed)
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


def _column_major(matrices: np.ndarray) -> np.ndarray:
    """(N, k, k) matrices as (N, k*k) float32 rows in GL's column-major order."""
    n, k = matrices.shape[0], matrices.shape[1]
    return np.ascontiguousarray(matrices.transpose(0, 2, 1), dtype=_F4).reshape(n, k * k)


def _normal_matrices(model_views: np.ndarray) -> np.ndarray:
    """The inverse transpose of each model-view's upper 3x3, in one batch."""
    upper = model_views[:, :3, :3]
    try:
        return np.linalg.inv(upper).transpose(0, 2, 1)
    except np.linalg.LinAlgError:  # a singular one among them: take each alone
        return np.array([_normal_matrix(a) for a in upper])


def draw_batches(frame, variants: list, instancing: bool) -> list[tuple[object, list[int]]]:
    """The draw calls: ``(variant, drawable indices)`` per call, in the scene's order.

    With ``instancing``, a run of consecutive objects drawn alike (the same variant,
    texture, mesh, culling and winding) is one instanced call. Only consecutive
    ones: drawing in another order (sorted by program, or nearest first) changes
    which of two coplanar surfaces wins the depth test, and the course's scenes have
    such surfaces (it changed 430 pixels of demo.txt), so the scene's order is kept."""
    batches: list[tuple[object, list[int]]] = []
    last = None
    for i, d in enumerate(frame.drawables):
        texture = d.material.texture if getattr(variants[i], "texture", "none") != "none" else None
        key = (variants[i], id(texture), id(d.mesh), bool(frame.cull_back[i]), bool(frame.mirrored[i]))
        if instancing and key == last:
            batches[-1][1].append(i)
        else:
            batches.append((variants[i], [i]))
        last = key
    return batches


def _normal_matrix(upper: np.ndarray) -> np.ndarray:
    try:
        return transforms.normal_matrix(upper)
    except ValueError:
        return np.linalg.pinv(upper).T
