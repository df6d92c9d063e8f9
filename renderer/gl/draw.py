"""Drawing a frame into whatever framebuffer is bound: the one piece of rendering
code shared by every target (offscreen images, depth, the window). What is drawn
and with which program is said by a pass (:mod:`renderer.render.passes`): this
module only executes it."""

from __future__ import annotations

import moderngl
import numpy as np

from ..math import transforms
from ..scene.light import MAX_LIGHTS, SpotLight
from ..scene.pbr_material import PbrMaterial
from .context import collect_garbage, gl_info
from .gpu_mesh import GpuMesh
from .gpu_texture import GpuTexture
from .programs import ProgramLibrary
from .resource_cache import ResourceCache

_F4 = np.float32
NO_SPOT = -2.0  # cos(cutoff) below -1: no cone
LIGHTS_BINDING = 0  # the uniform-buffer binding point of the Lights block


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
        self._variants: dict = {}  # variant key -> program
        self._background_vaos: dict = {}  # program -> the attribute-less vertex array of draw_background
        self.draw_calls = 0  # in the last draw()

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
        ctx.cull_face = "back"
        ctx.front_face = "ccw"
        self.draw_calls = 0
        drawables = frame.drawables
        if not drawables:
            return
        lights, normals, materials = render_pass.uses_lights, render_pass.uses_normals, render_pass.uses_materials
        model_views, normal_matrices = _matrices(frame.model_views, normals=normals)
        projection = _bytes(frame.projection.T)
        any_spot = False
        if lights:
            any_spot, block = light_block(frame.view, frame.lights)
            if self._light_buffer is None:
                self._light_buffer = ctx.buffer(reserve=len(block))
            self._light_buffer.write(block)
            self._light_buffer.bind_to_uniform_block(LIGHTS_BINDING)
        ready: dict[int, _Uniforms] = {}  # programs given this frame's uniforms
        last_material = None
        last_program = None
        culling, clockwise, blending = False, False, False
        blended = getattr(frame, "blended", None)
        environment = getattr(frame, "environment", None) if materials else None
        if environment is not None:
            self.textures.get(environment.texture).use(ENVIRONMENT_UNIT)
        fbo = ctx.fbo
        ctx.wireframe = render_pass.wireframe
        try:
            for i, d in enumerate(drawables):
                blend = materials and blended is not None and bool(blended[i])
                if blend != blending:
                    _blending(ctx, fbo, blend)
                    blending = blend
                cull, cw = bool(frame.cull_back[i]), bool(frame.mirrored[i])
                if cull != culling:
                    (ctx.enable if cull else ctx.disable)(moderngl.CULL_FACE)
                    culling = cull
                if cw != clockwise:
                    ctx.front_face = "cw" if cw else "ccw"
                    clockwise = cw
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
                    if environment is not None:
                        _environment_uniforms(u, frame.view, environment)
                u.write("model_view", model_views[i])
                if normal_matrices is not None:
                    u.write("normal_matrix", normal_matrices[i])
                if materials and (m is not last_material or prog is not last_program):
                    if isinstance(m, PbrMaterial):
                        self._use_pbr(u, m, variant.maps)
                    else:
                        for name, data in self._material_bytes(m):
                            u.write(name, data)
                        if variant.texture != "none":
                            self.textures.get(m.texture).use(0)
                            u.set("material_texture", 0)
                    last_material, last_program = m, prog
                gpu.draw(prog)
                self.draw_calls += 1
        finally:
            if blending:
                _blending(ctx, fbo, False)
            ctx.wireframe = False
            ctx.disable(moderngl.CULL_FACE)
            ctx.front_face = "ccw"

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

    def _use_pbr(self, u: "_Uniforms", m: PbrMaterial, maps) -> None:
        """A PbrMaterial's uniforms (shaders/include/pbr.glsl) and its maps on
        texture units 0-4, in the order of PbrMaterial.TEXTURES."""
        key = m.key()
        cached = self._material_cache.get(id(m))
        if cached is None or cached[0] != key or cached[1] is not m:
            data = np.zeros((9, 4), _F4)
            data[0] = m.base_color
            data[1] = (*m.emissive, m.metallic)
            data[2] = (*m.ambient, m.roughness)
            data[3, :3] = (m.normal_scale, m.occlusion_strength, m.alpha_cutoff)
            flat_sets, flat_mirror = data[4:6].reshape(-1), data[6:9].reshape(-1)
            for k, slot in enumerate(m.TEXTURES):
                t = getattr(m, slot)
                if t is not None:
                    flat_sets[k] = t.texcoord
                    flat_mirror[2 * k:2 * k + 2] = (t.texture.wrap_s == "mirrored-repeat",
                                                    t.texture.wrap_t == "mirrored-repeat")
            if len(self._material_cache) > 4096:
                self._material_cache.clear()
            cached = self._material_cache[id(m)] = (key, m, [("pbr_data", data.tobytes())])
        for name, data in cached[2]:
            u.write_vec4s(name, data)
        for unit, slot in enumerate(m.TEXTURES):
            if slot in maps:
                self.textures.get(getattr(m, slot).texture).use(unit)
                u.set(_PBR_SAMPLERS[slot], unit)

    def draw_background(self, frame, variant) -> None:
        """The frame's environment image behind everything, in the direction of
        each pixel (a triangle over the viewport; no depth test, no depth write)."""
        environment = frame.environment
        prog = self.program(variant)
        u = self._uniforms(prog)
        rotation = np.array(frame.view, dtype=np.float64)
        rotation[:3, 3] = 0.0
        u.write("clip_to_direction", _bytes(np.linalg.inv(frame.projection @ rotation).T))
        u.write("environment_intensity", _bytes(environment.intensity))
        self.textures.get(environment.image).use(0)
        u.set("background_map", 0)
        vao = self._background_vaos.get(prog.glo)
        if vao is None:
            vao = self._background_vaos[prog.glo] = self.ctx.vertex_array(prog, [])
        self.ctx.disable(moderngl.DEPTH_TEST)
        try:
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            self.ctx.enable(moderngl.DEPTH_TEST)

    def release(self) -> None:
        for vao in self._background_vaos.values():
            vao.release()
        self._background_vaos.clear()
        self.meshes.release()
        self.textures.release()
        self.programs.release()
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

    def write_vec4s(self, name: str, data: bytes) -> None:
        """A vec4 array, as far as the program keeps it (the compiler may drop
        the unused tail)."""
        member = self._get(name)
        if member is not None:
            member.write(data[:16 * member.array_length])

    def set(self, name: str, value: int) -> None:
        member = self._get(name)
        if member is not None:
            member.value = value

    def bind_block(self, name: str, binding: int) -> None:
        member = self._get(name)
        if member is not None and member.binding != binding:
            member.binding = binding


_PBR_SAMPLERS = {slot: slot.replace("_texture", "_map") for slot in PbrMaterial.TEXTURES}
ENVIRONMENT_UNIT = len(PbrMaterial.TEXTURES)  # after the material's maps


def _environment_uniforms(u: "_Uniforms", view: np.ndarray, environment) -> None:
    """shaders/include/pbr.glsl's environment: the prefiltered chain, the
    irradiance coefficients, the eye-to-world rotation."""
    u.set("environment_map", ENVIRONMENT_UNIT)
    u.write("environment_sh", _bytes(environment.sh))
    u.write("environment_levels", _bytes(environment.texture.levels and len(environment.texture.levels)))
    u.write("environment_intensity", _bytes(environment.intensity))
    u.write("eye_to_world", _bytes(np.linalg.inv(np.asarray(view, np.float64)[:3, :3]).T))  # column-major


def _blending(ctx: moderngl.Context, fbo, on: bool) -> None:
    """Blending of premultiplied colour (the colour and the alpha channel both
    ONE, ONE_MINUS_SRC_ALPHA, so alpha accumulates coverage) without depth writes,
    for blended materials; or back to opaque drawing."""
    if on:
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
    else:
        ctx.disable(moderngl.BLEND)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
    if fbo is not None:
        fbo.depth_mask = not on


def _bytes(value) -> bytes:
    return np.ascontiguousarray(value, dtype=_F4).tobytes()


def _matrices(model_views: np.ndarray, normals: bool = True) -> tuple[list[bytes], list[bytes] | None]:
    """Column-major float32 bytes of every drawable's model-view and (when
    ``normals``) normal matrix (the inverse transpose of its upper 3x3), in one batch."""
    mv_t = np.ascontiguousarray(model_views.transpose(0, 2, 1), dtype=_F4)  # column-major per matrix
    if not normals:
        return [m.tobytes() for m in mv_t], None
    upper = model_views[:, :3, :3]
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
